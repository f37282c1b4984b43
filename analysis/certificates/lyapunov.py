"""Lyapunov certificates: ``P = P' > 0`` with ``A'P + PA = -Q`` (or ``A'PA - P = -Q``) by cvxpy.

See :func:`lyapunov_certificate`; the solution is cross-checked against :func:`control.lyap` /
:func:`control.dlyap`.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.certificates._checks import (
    _check_status,
    _solver_name,
    _square,
    _stein,
    check_stable,
)
from adaptctl.analysis.errors import CertificateError, InvalidValueError, ShapeError
from adaptctl.analysis.signals import is_discrete
from adaptctl.analysis.validation import checked_signal

__all__ = ["LyapunovCertificate", "lyapunov_certificate", "lyapunov_residual"]

#: Largest accepted relative residual of a Lyapunov certificate returned by the solver.
LYAPUNOV_RTOL = 1e-6


def lyapunov_residual(A: ArrayLike, P: ArrayLike, Q: ArrayLike, dt: object = None) -> float:
    """Relative residual ``|A'P + PA + Q|_F / |Q|_F`` (discrete: ``|A'PA - P + Q|_F / |Q|_F``).

    Examples
    --------
    >>> import numpy as np
    >>> lyapunov_residual([[-1.0]], [[0.5]], [[1.0]])
    0.0
    """
    a = _square(A)
    p = checked_signal(P, "P")
    q = checked_signal(Q, "Q")
    lhs = _stein(a - np.eye(a.shape[0]), p) if is_discrete(dt) else a.T @ p + p @ a
    qnorm = max(float(np.linalg.norm(q, "fro")), np.finfo(float).tiny)
    return float(np.linalg.norm(lhs + q, "fro") / qnorm)


@dataclass(frozen=True)
class LyapunovCertificate:
    """A Lyapunov matrix for ``A`` with its evidence.

    Attributes
    ----------
    P : ndarray (n, n)
        Symmetric positive definite solution found by the conic solver.
    A, Q : ndarray (n, n)
        The data of the equation.
    dt : float or bool
        0 for continuous time (``A'P + PA = -Q``), otherwise the sampling period
        (``A'PA - P = -Q``).
    residual : float
        :func:`lyapunov_residual` of ``P``.
    reference : ndarray (n, n)
        The Bartels--Stewart solution from :func:`control.lyap` / :func:`control.dlyap`.
    discrepancy : float
        ``|P - reference|_F / |reference|_F``.
    min_eig : float
        Smallest eigenvalue of ``P`` (positive).
    solver, status : str
        The cvxpy solver used and its status (always ``"optimal"``).
    """

    P: np.ndarray
    A: np.ndarray
    Q: np.ndarray
    dt: float | bool
    residual: float
    reference: np.ndarray
    discrepancy: float
    min_eig: float
    solver: str
    status: str

    @property
    def isdiscrete(self) -> bool:
        """True for the discrete-time (Stein) equation."""
        return is_discrete(self.dt)

    def value(self, x: ArrayLike) -> np.ndarray:
        """Lyapunov function ``V = x'Px`` for a state (n,) or a trajectory (n, N)."""
        xs = np.asarray(x, dtype=float)
        return np.einsum("i...,ij,j...->...", xs, self.P, xs)


def _scaled_min_eig(p: np.ndarray) -> float:
    """Smallest eigenvalue of ``S P S`` with ``S = diag(P)^-1/2`` (``-inf`` if a diagonal
    entry is not positive): positive definiteness independent of the scale of each state."""
    d = np.diag(p)
    if not np.all(d > 0):
        return -np.inf
    s = 1.0 / np.sqrt(d)
    return float(np.min(np.linalg.eigvalsh(s[:, None] * p * s[None, :])))


def _positive_definite(p: np.ndarray) -> bool:
    """``P > 0`` beyond rounding, tested scale-aware: the diagonally scaled ``S P S`` (unit
    diagonal) has its smallest eigenvalue above ``1e-10``, so ``diag(5e-13, 500)`` passes,
    where a test relative to ``|P|`` would call it singular.

    Applied to the solver's ``P`` and to the Bartels--Stewart solution (accurate to rounding,
    so a ``P`` that is singular in exact arithmetic, unobservable ``(A, Q)``, fails there even
    when the solver's tolerance leaves a small positive entry)."""
    return _scaled_min_eig(p) > 1e-10


def lyapunov_certificate(
    A: ArrayLike | control.StateSpace,
    Q: ArrayLike | None = None,
    dt: object = None,
    solver: str | None = None,
) -> LyapunovCertificate:
    """Lyapunov matrix ``P > 0`` for a stable ``A`` as a cvxpy feasibility problem.

    Solves ``A'P + PA = -Q`` (continuous) or ``A'PA - P = -Q`` (discrete) subject to
    ``P >= 0`` with the conic solver, checks the residual and positive definiteness, and
    cross-checks against the Bartels--Stewart solution of :func:`control.lyap` (continuous) or
    :func:`control.dlyap` (discrete).  For the MRAC state-tracking designs this is
    ``P A_m + A_m' P = -Q`` of Tao & Burkholder (2011), eq. (102).

    Parameters
    ----------
    A : array_like (n, n) or control.StateSpace
        Hurwitz (continuous) or Schur (discrete) matrix; a ``StateSpace`` contributes its ``A``
        and, when ``dt`` is omitted, its ``dt``.
    Q : array_like (n, n), optional
        Symmetric positive semidefinite right-hand side; identity if omitted.  With a singular
        ``Q`` the pair ``(A, Q)`` must be observable for ``P`` to be positive definite.
    dt : None, 0, True or float, optional
        ``None``/0: continuous time; ``True`` or a positive period: discrete time.
    solver : str, optional
        cvxpy solver name (default CLARABEL).

    Returns
    -------
    LyapunovCertificate

    Raises
    ------
    CertificateError
        If ``A`` is not Hurwitz/Schur, the solver status is not optimal, the residual exceeds
        ``LYAPUNOV_RTOL`` or ``P`` is not positive definite.
    ValueError
        If ``A`` or ``Q`` is malformed (shape, symmetry, indefinite ``Q``).

    Examples
    --------
    >>> import numpy as np
    >>> cert = lyapunov_certificate(np.array([[-1.0, 1.0], [0.0, -2.0]]), np.eye(2))
    >>> bool(cert.residual < 1e-6 and cert.min_eig > 0), cert.status
    (True, 'optimal')
    >>> bool(np.allclose(cert.P, cert.reference, atol=1e-7))
    True
    """
    if isinstance(A, control.StateSpace):
        if dt is None:
            dt = A.dt
        A = A.A
    a = _square(A)
    n = a.shape[0]
    q = np.eye(n) if Q is None else _square(Q, "Q")
    if q.shape != a.shape:
        raise ShapeError(f"Q must have the shape of A {a.shape}, got shape {q.shape}")
    qscale = float(np.linalg.norm(q, 2))
    if np.linalg.norm(q - q.T, "fro") > 1e-12 * max(qscale, 1.0):
        raise InvalidValueError("Q must be symmetric, got |Q - Q'|_F = "
                         f"{np.linalg.norm(q - q.T, 'fro'):.3g}")
    q = (q + q.T) / 2
    qmin = float(np.min(np.linalg.eigvalsh(q)))
    if qscale == 0.0 or qmin < -1e-12 * qscale:
        raise InvalidValueError(
            f"Q must be positive semidefinite and nonzero, got smallest eigenvalue {qmin:.6g} "
            f"and norm {qscale:.6g}"
        )
    discrete = is_discrete(dt)
    check_stable(a, discrete)
    name = _solver_name(solver)

    # Solve with Q normalised to unit norm (better conditioned), then rescale.
    qn = q / qscale
    P = cp.Variable((n, n), symmetric=True)
    lhs = _stein(a - np.eye(n), P) if discrete else a.T @ P + P @ a
    problem = cp.Problem(cp.Minimize(0), [lhs + qn == 0, P >> 0])
    try:
        problem.solve(solver=name)
    except cp.SolverError as exc:
        raise CertificateError(f"Lyapunov certificate: solver {name} failed ({exc})") from exc
    _check_status(problem, "Lyapunov certificate")
    p = qscale * (P.value + P.value.T) / 2

    residual = lyapunov_residual(a, p, q, dt=discrete)
    if not residual <= LYAPUNOV_RTOL:
        raise CertificateError(
            f"Lyapunov certificate: relative residual {residual:.3g} of the solver's P exceeds "
            f"{LYAPUNOV_RTOL:g}"
        )
    min_eig = float(np.min(np.linalg.eigvalsh(p)))
    reference = control.dlyap(a.T, q) if discrete else control.lyap(a.T, q)
    reference = (reference + reference.T) / 2
    if not (min_eig > 0 and _positive_definite(p) and _positive_definite(reference)):
        hint = ("; with a singular Q the pair (A, Q) must be observable"
                if qmin <= 1e-12 * qscale else "")
        raise CertificateError(
            f"Lyapunov certificate: P is not positive definite (smallest eigenvalue "
            f"{min_eig:.3g}, smallest eigenvalue of diag(P)^-1/2 P diag(P)^-1/2 "
            f"{_scaled_min_eig(p):.3g}){hint}"
        )
    discrepancy = float(np.linalg.norm(p - reference, "fro") / np.linalg.norm(reference, "fro"))
    return LyapunovCertificate(
        P=p,
        A=a,
        Q=q,
        dt=(dt if discrete else 0),
        residual=residual,
        reference=reference,
        discrepancy=discrepancy,
        min_eig=min_eig,
        solver=name,
        status=problem.status,
    )
