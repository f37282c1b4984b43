"""Checks shared by the certificates: solver choice, matrix validation, stability, solver status.

Also the Stein form :func:`_stein` of the discrete Lyapunov operator used by both certificates.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike

from analysis.errors import CertificateError

__all__ = ["check_stable"]

#: Preferred conic solver; falls back to SCS only when CLARABEL is not installed.
DEFAULT_SOLVER = "CLARABEL"


def _solver_name(solver: str | None) -> str:
    if solver is None:
        return DEFAULT_SOLVER if DEFAULT_SOLVER in cp.installed_solvers() else "SCS"
    name = str(solver).upper()
    if name not in cp.installed_solvers():
        raise ValueError(
            f"solver {solver!r} is not installed; installed solvers: {cp.installed_solvers()}"
        )
    return name


def _square(A: ArrayLike, name: str = "A") -> np.ndarray:
    a = np.atleast_2d(np.asarray(A, dtype=float))
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty square matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got a non-finite entry")
    return a


def _stability_tolerance(A: np.ndarray) -> float:
    return 100 * np.finfo(float).eps * max(1.0, float(np.linalg.norm(A, 2)))


def check_stable(A: ArrayLike, discrete: bool) -> None:
    """Raise :class:`CertificateError` unless ``A`` is Hurwitz (continuous) or Schur (discrete).

    Stability is decided with the margin ``100 eps max(1, |A|_2)`` so that an eigenvalue that is
    zero (or on the unit circle) up to rounding is rejected.

    Examples
    --------
    >>> check_stable([[-1.0]], discrete=False)
    >>> check_stable([[0.0, 1.0], [0.0, 0.0]], discrete=False)
    Traceback (most recent call last):
    ...
    analysis.errors.CertificateError: A is not Hurwitz: ... real part is 0 >= 0 ...
    """
    a = _square(A)
    eig = np.linalg.eigvals(a)
    tol = _stability_tolerance(a)
    if discrete:
        rho = float(np.max(np.abs(eig)))
        if not rho < 1.0 - tol:
            raise CertificateError(
                f"A is not Schur: its spectral radius is {rho:.6g} >= 1 (discrete time)"
            )
    else:
        worst = float(np.max(eig.real))
        if not worst < -tol:
            raise CertificateError(
                f"A is not Hurwitz: its largest eigenvalue real part is {worst:.6g} >= 0 "
                f"(continuous time)"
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
