"""Bounded-real lemma: certified H-infinity (L2-gain) bounds with their LMI witnesses by cvxpy.

See :func:`hinf_bound`: a Hamiltonian lower bound, a cvxpy minimisation of the bound and a
witness ``P`` whose strict LMI (:func:`brl_matrix`) is verified in floating point.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import cvxpy as cp
import numpy as np
import scipy.linalg as sl

from adaptctl.analysis.certificates._checks import _solver_name, _stein, check_stable
from adaptctl.analysis.errors import CertificateError, InvalidValueError, ShapeError
from adaptctl.analysis.signals import is_discrete
from adaptctl.analysis.validation import checked_statespace

__all__ = ["HinfBound", "hinf_bound", "brl_matrix"]

#: Relative slack added above the computed norm before the strict LMI is certified; enlarged
#: threefold (up to ``_ETA_MAX``) when floating-point verification of the witness fails.
_ETA_START = 1e-7
_ETA_MAX = 1e-3
_ETA_FACTOR = 3.0
#: Relative offset above the norm at which the Riccati equation fixing the coordinates is solved.
_RICCATI_OFFSET = 1e-2


@dataclass(frozen=True)
class HinfBound:
    """A certified H-infinity (L2-gain) bound ``|G|_inf < gamma`` with its witness.

    Attributes
    ----------
    gamma : float
        Certified bound: ``P`` satisfies the strict bounded-real LMI at ``gamma`` (verified by
        eigenvalues in floating point, see ``lmi_max_eig``).
    P : ndarray (n, n)
        Symmetric positive definite witness, in the coordinates of the given system.
    gamma_sdp : float or None
        Optimal value of the cvxpy problem "minimise gamma subject to the LMI"; ``None`` when
        that solve did not end with status optimal (see ``sdp_status``), in which case it is
        discarded and plays no part in the certificate.
    gamma_lower : float
        A lower bound on the norm, attained: ``sigma_max(G) = gamma_lower`` at ``omega_peak``.
        The true norm lies in ``[gamma_lower, gamma]``.
    omega_peak : float
        Frequency of ``gamma_lower`` in rad/s (discrete systems with ``dt=True``: rad/sample;
        ``inf`` when the peak is the feedthrough ``D``).
    lmi_max_eig : float
        Largest eigenvalue of the bounded-real LMI matrix at ``(P, gamma)`` (negative).
    p_min_eig : float
        Smallest eigenvalue of ``P`` (positive).
    normalized_margin : float
        ``-lambda_max`` of the LMI in the normalised coordinates used by the solver (state
        ``x = T xh`` with ``T`` from the bounded-real Riccati equation, outputs divided by
        ``gamma_lower``); the verification requires it to exceed ``10 dim eps |LMI|``.
    solver, status : str
        cvxpy solver and the status of the solve that produced ``P`` (always ``"optimal"``).
    sdp_status : str
        Status of the minimisation; interior-point methods can stall at the (degenerate)
        optimum, e.g. with repeated lightly damped modes, giving ``"optimal_inaccurate"``.
    form : str
        The LMI the solver saw: ``"continuous"``, ``"discrete"`` or, for sampled systems whose
        discrete LMI yields no verified witness, ``"cayley"`` (the continuous LMI of the
        bilinear image ``z = (1 + s) / (1 - s)``, whose ``P`` is then verified on the discrete
        LMI of the given data).
    witness : str
        Where ``P`` comes from: ``"sdp"`` (the margin-maximising cvxpy solve) or
        ``"riccati"`` (the solve at ``gamma`` was optimal with a positive margin but its ``P``
        missed the strict LMI by less than the solver tolerance; ``P = X / gamma`` from the
        bounded-real Riccati equation at the same ``gamma``, accurate to rounding).  Either way
        ``P`` passed the floating-point verification.
    dt : float or bool
        0 for continuous time, else the sampling period.
    """

    gamma: float
    P: np.ndarray
    gamma_sdp: float | None
    gamma_lower: float
    omega_peak: float
    lmi_max_eig: float
    p_min_eig: float
    normalized_margin: float
    solver: str
    status: str
    sdp_status: str
    form: str
    witness: str
    dt: float | bool

    @property
    def relative_gap(self) -> float:
        """``(gamma - gamma_lower) / gamma_lower``: how tightly the norm is bracketed."""
        return (self.gamma - self.gamma_lower) / self.gamma_lower

    @property
    def isdiscrete(self) -> bool:
        """True for a discrete-time system."""
        return is_discrete(self.dt)


def brl_matrix(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, P: np.ndarray, gamma: float,
    discrete: bool = False,
) -> np.ndarray:
    """The bounded-real-lemma matrix (numeric), negative definite iff ``P`` certifies ``gamma``.

    Continuous: ``[[A'P + PA, PB, C'], [B'P, -gamma I, D'], [C, D, -gamma I]]``;
    discrete: ``[[A'PA - P, A'PB, C'], [B'PA, B'PB - gamma I, D'], [C, D, -gamma I]]``.

    Examples
    --------
    >>> import numpy as np
    >>> M = brl_matrix(np.array([[-1.0]]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)),
    ...                np.array([[1.0]]), 1.5)
    >>> bool(np.max(np.linalg.eigvalsh(M)) < 0)
    True
    """
    M = np.block(_brl_blocks(A, B, C, D, P, gamma, discrete))
    return (M + M.T) / 2


def _brl_blocks(A, B, C, D, P, gamma, discrete) -> list[list]:
    """Block rows of the bounded-real-lemma matrix, for numeric or cvxpy ``P`` and ``gamma``."""
    m, p = B.shape[1], C.shape[0]
    if discrete:
        E = A - np.eye(A.shape[0])
        top = [_stein(E, P), A.T @ P @ B, C.T]
        mid = [B.T @ P @ A, B.T @ P @ B - gamma * np.eye(m), D.T]
    else:
        top = [A.T @ P + P @ A, P @ B, C.T]
        mid = [B.T @ P, -gamma * np.eye(m), D.T]
    return [top, mid, [C, D, -gamma * np.eye(p)]]


def _brl_expr(A, B, C, D, P, gamma, discrete):
    M = cp.bmat(_brl_blocks(A, B, C, D, P, gamma, discrete))
    return (M + M.T) / 2


def _frequency_response(A, B, C, D, s):
    n = A.shape[0]
    return C @ np.linalg.solve(s * np.eye(n) - A, B) + D


def _sigma_max(A, B, C, D, s) -> float:
    return float(np.linalg.svd(_frequency_response(A, B, C, D, s), compute_uv=False)[0])


def _bilinear(A, B, C, D):
    """Norm-preserving map of a Schur system to a Hurwitz one, ``z = (1 + s) / (1 - s)``."""
    n = A.shape[0]
    E = np.linalg.inv(A + np.eye(n))
    return E @ (A - np.eye(n)), np.sqrt(2) * E @ B, np.sqrt(2) * C @ E, D - C @ E @ B


def _hamiltonian_peak(A, B, C, D, discrete: bool, max_iter: int = 60):
    """Attained lower bound of the norm by the Hamiltonian two-step iteration.

    Bruinsma & Steinbuch (1990): at ``gamma`` slightly above the current lower bound, the
    imaginary-axis eigenvalues ``j w_i`` of the Hamiltonian of ``gamma`` bracket the frequency
    intervals where ``sigma_max(G(jw)) > gamma``; the largest singular value at their midpoints
    is the next lower bound.  Discrete systems go through :func:`_bilinear`.  Returns
    ``(gamma_lower, w)`` with ``w`` continuous rad/s or, for discrete, the angle in rad/sample.
    """
    Ac, Bc, Cc, Dc = _bilinear(A, B, C, D) if discrete else (A, B, C, D)
    m, p = Bc.shape[1], Cc.shape[0]

    def sigma(w: float) -> float:
        if np.isinf(w):
            return float(np.linalg.svd(Dc, compute_uv=False)[0])
        return _sigma_max(Ac, Bc, Cc, Dc, 1j * w)

    poles = np.linalg.eigvals(Ac)
    candidates = [0.0, np.inf, *np.abs(poles), *np.abs(poles.imag)]
    values = [sigma(w) for w in candidates]
    k = int(np.argmax(values))
    glb, wpk = values[k], candidates[k]
    if glb == 0.0:
        return 0.0, 0.0
    for _ in range(max_iter):
        g = glb * (1 + 2e-12)
        R = g**2 * np.eye(m) - Dc.T @ Dc
        Ri = np.linalg.inv(R)
        Ah = Ac + Bc @ Ri @ Dc.T @ Cc
        H = np.block([[Ah, Bc @ Ri @ Bc.T],
                      [-Cc.T @ (np.eye(p) + Dc @ Ri @ Dc.T) @ Cc, -Ah.T]])
        lam = np.linalg.eigvals(H)
        scale = max(1.0, float(np.linalg.norm(H, 1)))
        on_axis = lam[np.abs(lam.real) <= 1e-7 * np.maximum(scale, np.abs(lam))]
        w = np.unique(np.round(np.abs(on_axis.imag), 14))
        if w.size == 0:
            break
        trial = np.concatenate([w, (w[:-1] + w[1:]) / 2]) if w.size > 1 else w
        tv = [sigma(x) for x in trial]
        j = int(np.argmax(tv))
        if tv[j] <= glb * (1 + 1e-13):
            break
        glb, wpk = tv[j], float(trial[j])
    if discrete:
        wpk = float(np.pi) if np.isinf(wpk) else float(2 * np.arctan(wpk))
        # evaluate on the unit circle of the original system (same value up to rounding)
        glb = max(glb, _sigma_max(A, B, C, D, np.exp(1j * wpk)))
    return float(glb), float(wpk)


def _coordinates(A, B, C, D, discrete: bool) -> tuple[np.ndarray, np.ndarray]:
    """State transformation ``x = T xh`` that makes the bounded-real LMI well conditioned.

    ``(A, B, C, D)`` is normalised to norm ~1.  With ``X`` the stabilising solution of the
    bounded-real Riccati equation at ``gamma = 1 + _RICCATI_OFFSET`` (scipy, indefinite
    weight ``R = D'D - gamma^2 I``), ``T = X^(-1/2)`` maps the storage matrix near the optimum
    close to the identity.  Falls back to the diagonal ``scipy.linalg.matrix_balance`` scaling
    when the Riccati equation has no usable solution (eigenvalues of ``X`` are floored at
    ``1e-10 max eig``).
    """
    m = B.shape[1]
    g = 1.0 + _RICCATI_OFFSET
    R = D.T @ D - g**2 * np.eye(m)
    try:
        solve = sl.solve_discrete_are if discrete else sl.solve_continuous_are
        X = solve(A, B, C.T @ C, R, s=C.T @ D)
        X = (X + X.T) / 2
        lam, V = np.linalg.eigh(X)
        if not (np.all(np.isfinite(lam)) and lam[-1] > 0):
            raise np.linalg.LinAlgError("Riccati solution is not positive semidefinite")
        lam = np.maximum(lam, 1e-10 * lam[-1])
        return (V / np.sqrt(lam)) @ V.T, (V * np.sqrt(lam)) @ V.T
    except (np.linalg.LinAlgError, ValueError):
        _, (scale, _) = sl.matrix_balance(A, permute=False, separate=True)
        return np.diag(scale), np.diag(1 / scale)


def hinf_bound(sys: control.StateSpace, solver: str | None = None) -> HinfBound:
    """Certified H-infinity norm bound of a stable ``StateSpace`` by the bounded-real lemma.

    The bounded-real lemma: for stable ``A``, ``|G|_inf < gamma`` iff some ``P = P' > 0``
    makes (continuous)

    ``[[A'P + PA, PB, C'], [B'P, -gamma I, D'], [C, D, -gamma I]] < 0``

    or (discrete) ``[[A'PA - P, A'PB, C'], [B'PA, B'PB - gamma I, D'], [C, D, -gamma I]] < 0``.
    With ``V = gamma x'Px`` it gives the dissipation inequality ``dV/dt + |y|^2 - gamma^2 |w|^2
    < 0`` behind the finite-gain property of Abareghi (2015), Definition 3.1.

    Steps:

    1. refuse an unstable ``A`` (:func:`check_stable`);
    2. compute an attained lower bound ``gamma_lower`` with the Hamiltonian two-step iteration
       (Bruinsma & Steinbuch, 1990) and normalise the data with it (outputs divided by
       ``gamma_lower``, state coordinates from the bounded-real Riccati equation), so that the
       LMI is well scaled;
    3. solve "minimise gamma subject to the LMI" in cvxpy (``gamma_sdp``, ``sdp_status``);
    4. at ``gamma = max(gamma_sdp, gamma_lower) (1 + eta)``, ``eta = 1e-7``, solve the LMI
       with the largest negativity margin (status must be optimal) and verify the witness
       ``P`` by eigenvalues in floating point, both in the normalised and in the given
       coordinates.  When that solve is optimal with a positive margin but its ``P`` misses
       the strict LMI by less than the solver tolerance, the Riccati solution at the same
       ``gamma`` is verified instead (``witness="riccati"``).  If nothing verifies, ``eta``
       grows threefold, up to ``1e-3``.  A sampled system whose discrete LMI yields no
       verified witness is retried on the continuous LMI of its bilinear image
       (``form="cayley"``), the witness still being verified on the discrete LMI.

    The interior-point optimum of step 3 is only accurate to the solver tolerance and lies on
    the boundary of the open feasible set, so it is not itself a strict certificate; step 4
    makes one.  Only solves with status ``optimal`` contribute: a non-optimal step 3 is
    discarded (``gamma_sdp = None``) and the certificate starts from ``gamma_lower``; if no
    step-4 solve is optimal and verified, :class:`CertificateError` is raised.  The true norm
    lies in ``[gamma_lower, gamma]``.  In practice the bracket is ~1e-7 relative for random
    systems and for lightly damped ones (damping ratios down to 1e-4 in continuous time, 1e-3
    sampled at 100 Hz).  Near-degenerate problems beyond the interior-point precision -- poles
    within ~1e-6 of the unit circle (damping 1e-4 sampled at 100 Hz), or repeated resonances
    in several channels with damping 1e-4 (1e-3 when sampled at 100 Hz) -- are refused with
    :class:`CertificateError` rather than certified loosely.

    Parameters
    ----------
    sys : control.StateSpace
        Stable continuous or discrete system (a ``TransferFunction`` is converted).
    solver : str, optional
        cvxpy solver name (default CLARABEL).

    Returns
    -------
    HinfBound

    Raises
    ------
    CertificateError
        Unstable system, non-optimal solver status, or no verified witness.
    ValueError
        A system without states or with non-finite data.

    Examples
    --------
    >>> import control
    >>> G = control.ss(control.tf([1.0], [1.0, 0.2, 1.0]))
    >>> res = hinf_bound(G)
    >>> res.status, bool(res.gamma_lower <= res.gamma <= res.gamma_lower * (1 + 1e-5))
    ('optimal', True)
    >>> round(res.gamma, 4)
    5.0252
    """
    sys = checked_statespace(sys, "sys")
    A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    if n == 0:
        raise ShapeError("sys has no states: its H-infinity norm is sigma_max(D); "
                         "the bounded-real LMI needs at least one state")
    for name, x in zip("ABCD", (A, B, C, D), strict=True):
        if not np.all(np.isfinite(x)):
            raise InvalidValueError(f"sys.{name} must be finite, got a non-finite entry")
    discrete = is_discrete(sys.dt)
    check_stable(A, discrete)
    name = _solver_name(solver)

    glb, wpk = _hamiltonian_peak(A, B, C, D, discrete)
    if discrete and sys.dt is not True:
        wpk = wpk / float(sys.dt)
    if glb == 0.0:
        raise CertificateError("sys has zero transfer matrix: no positive gain bound to certify")

    data = (A, B, C, D)
    out = _certify(data, data, discrete, discrete, glb, name)
    form = "discrete" if discrete else "continuous"
    if isinstance(out, str) and discrete:
        # Cayley form: the bilinear image (Ac, Bc, Cc, Dc) has the same norm, and a P
        # certifying its continuous LMI is checked against the discrete LMI of the data.
        first = out
        out = _certify(_bilinear(A, B, C, D), data, False, True, glb, name)
        form = "cayley"
        if isinstance(out, str):
            out = f"discrete form: {first}; Cayley form: {out}"
    if isinstance(out, str):
        raise CertificateError(
            f"bounded-real LMI: no witness P verified in floating point within relative "
            f"slack {_ETA_MAX:g} above the Hamiltonian lower bound {glb:.8g} ({out})"
        )
    gamma, Pc, g_sdp, sdp_status, lmax, pmin, margin_h, witness = out
    return HinfBound(
        gamma=gamma, P=Pc, gamma_sdp=g_sdp, gamma_lower=glb, omega_peak=wpk, lmi_max_eig=lmax,
        p_min_eig=pmin, normalized_margin=margin_h, solver=name, status=cp.OPTIMAL,
        sdp_status=sdp_status, form=form, witness=witness, dt=(sys.dt if discrete else 0),
    )


def _riccati_witness(A, B, C, D, gamma, epsilon, discrete):
    """``P = X / gamma`` from the bounded-real Riccati equation with ``C'C`` raised by ``eps I``.

    Continuous: ``A'X + XA + C'C + eps I + (XB + C'D) R^-1 (B'X + D'C) = 0``,
    ``R = gamma^2 I - D'D`` (discrete: the corresponding Stein-Riccati equation), solved by
    scipy with the indefinite weight ``-R``.  When the stabilising solution exists, the Schur
    complement of the LMI at ``(X / gamma, gamma)`` equals ``-eps I / gamma``: a strict witness
    accurate to rounding rather than to the interior-point tolerance.  ``None`` if it fails.
    """
    n, m = B.shape
    R = D.T @ D - gamma**2 * np.eye(m)
    Q = C.T @ C + epsilon * np.eye(n)
    try:
        solve = sl.solve_discrete_are if discrete else sl.solve_continuous_are
        X = solve(A, B, Q, R, s=C.T @ D)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(X)):
        return None
    return (X + X.T) / (2 * gamma)


def _certify(solve_data, check_data, solve_discrete, check_discrete, glb, name):
    """Steps 3-4 of :func:`hinf_bound` on ``solve_data``; the witness is checked on
    ``check_data``.  Returns ``(gamma, P, gamma_sdp, sdp_status, lmax, pmin, margin, witness)``
    or, when no witness is verified, a string saying why."""
    A, B, C, D = solve_data
    n = A.shape[0]
    discrete = solve_discrete
    # Normalised data: x = T xh, outputs scaled by 1/glb (norm of the scaled system ~ 1).
    T, Ti = _coordinates(A, B, C / glb, D / glb, discrete)
    Ah, Bh, Ch, Dh = Ti @ A @ T, Ti @ B, C @ T / glb, D / glb

    P = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    problem = cp.Problem(cp.Minimize(g), [P >> 0, _brl_expr(Ah, Bh, Ch, Dh, P, g, discrete) << 0])
    try:
        problem.solve(solver=name)
        sdp_status = problem.status
    except cp.SolverError:
        sdp_status = "solver_error"
    # A non-optimal minimisation is discarded, never used as a bound: the certificate below
    # then starts from the Hamiltonian lower bound (normalised value 1).
    g_sdp = float(g.value) if sdp_status == cp.OPTIMAL else None

    def original(Phat: np.ndarray) -> np.ndarray:
        # P = glb T^-T Phat T^-1 undoes the normalisation: the LMI of (P, glb gamma_hat) is
        # glb diag(T^-T, I, I) LMI_hat diag(T^-1, I, I), a congruence.
        Pi = Ti.T @ Phat @ Ti
        return glb * (Pi + Pi.T) / 2

    # Margin weight: the state block of the LMI is naturally of the size of the slowest decay
    # rate (|A'P + PA| ~ rate |P|), far below the input/output blocks for lightly damped or
    # finely sampled systems; a uniform margin would then sit below the solver tolerance.
    eig = np.linalg.eigvals(A)
    rate = 1.0 - float(np.max(np.abs(eig))) ** 2 if discrete else -2.0 * float(np.max(eig.real))
    dim = n + B.shape[1] + C.shape[0]
    weight = np.eye(dim)
    weight[:n, :n] *= min(1.0, rate)
    eps = np.finfo(float).eps

    def verify(Ph, gc):
        # 1: normalised frame, where the data are well scaled; the eigenvalue error of a
        # symmetric matrix is below dim * eps * norm, so a larger negative margin is proof.
        Mh = brl_matrix(Ah, Bh, Ch, Dh, Ph, gc, discrete)
        margin_h = -float(np.max(np.linalg.eigvalsh(Mh)))
        ph_min = float(np.min(np.linalg.eigvalsh(Ph)))
        # 2: given coordinates, the LMI rebuilt from the user's data and P.
        Pc = original(Ph)
        M = brl_matrix(*check_data, Pc, glb * gc, check_discrete)
        lmax = float(np.max(np.linalg.eigvalsh(M)))
        pmin = float(np.min(np.linalg.eigvalsh(Pc)))
        ok = (margin_h > 10 * dim * eps * np.linalg.norm(Mh, 2)
              and ph_min > 10 * n * eps * np.linalg.norm(Ph, 2) and lmax < 0 and pmin > 0)
        why = (f"normalised LMI margin {margin_h:.3g}, largest LMI eigenvalue {lmax:.3g}, "
               f"smallest eigenvalue of P {pmin:.3g}")
        return ok, Pc, lmax, pmin, margin_h, why

    eta = _ETA_START
    base = 1.0 if g_sdp is None else max(g_sdp, 1.0)
    last = "no attempt"
    while eta <= _ETA_MAX * (1 + 1e-9):
        gc = base * (1 + eta)
        eta *= _ETA_FACTOR
        Pm = cp.Variable((n, n), symmetric=True)
        t = cp.Variable()
        lmi = _brl_expr(Ah, Bh, Ch, Dh, Pm, gc, discrete)
        margin = cp.Problem(
            cp.Maximize(t),
            [lmi << -t * weight, Pm >> t * np.eye(n), t <= 1.0],
        )
        try:
            margin.solve(solver=name)
            status = margin.status
        except cp.SolverError:
            status = "solver_error"
        if status != cp.OPTIMAL or t.value is None or not t.value > 0:
            last = f"margin problem status {status!r}, margin {t.value}"
            continue
        ok, Pc, lmax, pmin, margin_h, last = verify((Pm.value + Pm.value.T) / 2, gc)
        witness = "sdp"
        if not ok:
            # The interior-point P misses the strict LMI by less than the solver tolerance:
            # the solver's optimal margin says gc is feasible; take the Riccati witness at gc
            # with the same margin size.
            Pr = _riccati_witness(Ah, Bh, Ch, Dh, gc, float(t.value) * min(1.0, rate), discrete)
            if Pr is not None:
                ok, Pc, lmax, pmin, margin_h, why = verify(Pr, gc)
                last = f"{last}; Riccati witness: {why}"
                witness = "riccati"
        if ok:
            g_out = None if g_sdp is None else glb * g_sdp
            return float(glb * gc), Pc, g_out, sdp_status, lmax, pmin, margin_h, witness
    return f"minimisation status {sdp_status!r}; last margin solve: {last}"
