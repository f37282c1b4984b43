"""Checks shared by the certificates: solver choice, matrix validation, stability, solver status.

Also the Stein form :func:`_stein` of the discrete Lyapunov operator used by both certificates.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import CertificateError, InvalidValueError, ShapeError
from adaptctl.analysis.validation import checked_signal

__all__ = ["check_stable"]

#: Preferred conic solver; falls back to SCS only when CLARABEL is not installed.
DEFAULT_SOLVER = "CLARABEL"


def _solver_name(solver: str | None) -> str:
    if solver is None:
        return DEFAULT_SOLVER if DEFAULT_SOLVER in cp.installed_solvers() else "SCS"
    name = str(solver).upper()
    if name not in cp.installed_solvers():
        raise InvalidValueError(
            f"solver {solver!r} is not installed; installed solvers: {cp.installed_solvers()}"
        )
    return name


def _square(A: ArrayLike, name: str = "A") -> np.ndarray:
    a = np.atleast_2d(checked_signal(A, name))
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        raise ShapeError(f"{name} must be a non-empty square matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InvalidValueError(f"{name} must be finite, got a non-finite entry")
    return a


def _eigenvalues_with_tolerance(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of ``a`` and, per eigenvalue, the rounding margin of a stability test.

    ``a`` is first balanced by LAPACK ``gebal`` (permutation and diagonal scaling, both
    exact): eigenvalues it isolates are diagonal entries of a triangular part, known exactly
    (margin 0); the others come from the balanced core block ``a[lo:hi+1, lo:hi+1]``, whose
    eigenvalues are accurate to about ``eps |core|`` (margin ``100 eps |core|_2``).  So the
    margin follows the scale of the modes it concerns: ``diag(-1e12, -1e-3)`` is stable, a
    norm-based margin ``100 eps |A|`` would call ``-1e-3`` zero.
    """
    ba, lo, hi, _, info = scipy.linalg.lapack.dgebal(a, permute=1, scale=1)
    if info != 0:  # pragma: no cover - gebal fails only for invalid arguments
        raise CertificateError(f"balancing A failed (LAPACK info {info})")
    n = a.shape[0]
    eig = np.empty(n, dtype=complex)
    tol = np.zeros(n)
    isolated = [i for i in range(n) if i < lo or i > hi]
    eig[isolated] = np.diag(ba)[isolated]
    if hi >= lo:
        core = ba[lo:hi + 1, lo:hi + 1]
        eig[lo:hi + 1] = np.linalg.eigvals(core)
        tol[lo:hi + 1] = 100 * np.finfo(float).eps * float(np.linalg.norm(core, 2))
    return eig, tol


def check_stable(A: ArrayLike, discrete: bool) -> None:
    """Raise :class:`CertificateError` unless ``A`` is Hurwitz (continuous) or Schur (discrete).

    Each eigenvalue must clear its rounding margin: zero for an eigenvalue that balancing
    isolates exactly (a diagonal entry of a triangular part), ``100 eps |core|_2`` for the
    others, where ``core`` is the balanced block they come from.  So an eigenvalue that is zero
    (or on the unit circle) up to rounding is rejected, and well separated scales are not
    confused: ``diag(-1e12, -1e-3)`` is Hurwitz.

    Examples
    --------
    >>> check_stable([[-1.0]], discrete=False)
    >>> check_stable([[-1e12, 0.0], [0.0, -1e-3]], discrete=False)
    >>> check_stable([[0.0, 1.0], [0.0, 0.0]], discrete=False)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.CertificateError: A is not Hurwitz: ... real part is 0 >= 0 ...
    """
    a = _square(A)
    eig, tol = _eigenvalues_with_tolerance(a)
    if discrete:
        bad = ~(np.abs(eig) < 1.0 - tol)
        if np.any(bad):
            rho = float(np.max(np.abs(eig[bad])))
            raise CertificateError(
                f"A is not Schur: it has an eigenvalue of modulus {rho:.6g} >= 1 (discrete "
                "time, up to rounding)"
            )
    else:
        bad = ~(eig.real < -tol)
        if np.any(bad):
            worst = float(np.max(eig.real[bad]))
            raise CertificateError(
                f"A is not Hurwitz: its largest eigenvalue real part is {worst:.6g} >= 0 "
                f"(continuous time, up to rounding)"
            )


def _check_status(problem: cp.Problem, what: str) -> None:
    if problem.status != cp.OPTIMAL:
        raise CertificateError(
            f"{what}: solver {problem.solver_stats.solver_name} returned status "
            f"{problem.status!r}; only 'optimal' is accepted as a certificate"
        )


def _stein(E, P):
    """``A'PA - P`` written with ``E = A - I`` as ``E'PE + E'P + PE``.

    Equal in exact arithmetic; for sampled systems (``A`` close to ``I``) this form avoids the
    cancellation of two terms of size ``|P|`` and keeps the small result accurate.
    """
    return E.T @ P @ E + E.T @ P + P @ E
