"""State-tracking designs with adaptive actuator-nonlinearity compensation.

Tao & Burkholder (2011), eqs. (95)-(118).  Plant ``x' = A x + B u``, ``u = N(v)``, reference
model ``x_m' = A_m x_m + B_m r`` with the matching conditions ``A + B K_1*^T = A_m``,
``B K_2* = B_m``; state error ``e_x = x - x_m``; ``P A_m + A_m^T P = -Q`` (eq. (102)).

(a) ``(A, B)`` known (eqs. (95)-(104)).  ``u_d = K_1*^T x + K_2* r`` and
``e_x' = A_m e_x + B (u - u_d)``, ``u_i - u_di = -theta~_Ni^T omega_Ni + d_Ni``.  With
``ebar = B^T P e_x`` and ``V = e_x^T P e_x + sum theta~_Ni^T Gamma_i^-1 theta~_Ni``,
``V' = -e_x^T Q e_x - 2 sum ebar_i theta~_Ni^T omega_Ni + 2 sum theta~_Ni^T Gamma_i^-1
theta_Ni'``, so the law is ``theta_Ni' = Gamma_i ebar_i omega_Ni (+ projection)``.  (The paper
writes ``-Gamma_i ebar_i omega_Ni`` with the opposite sign convention for ``theta~_N``.)

(b) ``(A, B)`` unknown, ``K_p = K_2*^-1 = L_0 D* U`` with ``L_0`` known (eqs. (105)-(118)).
``B = B_m K_2*^-1 = B_m L_0 D* U``, so ``e_x' = A_m e_x + B_m L_0 D* rho`` with the row errors
``rho_i = Theta~_i^T omega_i + (U d_N)_i`` of controller (111) = the structure (66) of
:mod:`adaptctl.mrac.structure`.  With ``ebar = (B_m L_0)^T P e_x`` and
``V = e_x^T P e_x + sum |d*_i| Theta~_i^T Gamma_i^-1 Theta~_i``, the law
``Theta_i' = -sign(d*_i) Gamma_i ebar_i omega_i`` gives ``V' = -e_x^T Q e_x`` when ``d_N = 0``.

Both are realised by :class:`StateTrackingLaw` (``ebar = G e_x``,
``Theta_i' = -s_i Gamma_i ebar_i omega_i``): design (a) is the structure without ``Theta_0`` terms,
with the ``K_1*, K_2*`` entries frozen, ``G = B^T P`` and ``s_i = 1``.  NaN for NaN: a
non-finite estimate or signal (a diverging loop) makes NaN or +-inf exactly the values with a
term in it; the regressor and ``u_d``, dense matrix products at a finite point, are then
evaluated over their nonzero coefficients, as the compiled kernel
(:mod:`adaptctl.mrac.state_tracking_kernels`) evaluates them always.
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.simulation import AdaptiveIOSystem
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.analysis.validation import checked_array, checked_state_data
from adaptctl.mrac._output_tracking_plan import (
    all_finite,
    checked_point,
    row_gains,
    structural_dot,
)
from adaptctl.mrac.decompositions import ldu
from adaptctl.mrac.ldu_design import _theta_box, check_signs
from adaptctl.mrac.parameters import StateTrackingParameters
from adaptctl.mrac.projection import ParameterBox
from adaptctl.mrac.structure import RowStructure, structured_parameters

__all__ = ["StateTrackingLaw", "state_tracking_known_controller",
           "state_tracking_adaptive_controller", "state_tracking_parameters",
           "state_reference_model", "state_tracking_matching"]


def _P_matrix(Am: np.ndarray, Q: np.ndarray | None) -> np.ndarray:
    from adaptctl.analysis import lyapunov_certificate

    return lyapunov_certificate(Am, Q).P


def _checked_P(P: np.ndarray, Am: np.ndarray) -> np.ndarray:
    """A given Lyapunov matrix: symmetric, positive definite, ``P A_m + A_m^T P < 0``."""
    P = np.asarray(P, dtype=float)
    n = Am.shape[0]
    if P.shape != (n, n) or not np.allclose(P, P.T, rtol=0, atol=1e-12 * np.abs(P).max()):
        raise ValueError(f"P must be a symmetric {n}x{n} matrix, got shape {P.shape}")
    lam_P = np.linalg.eigvalsh(P).min()
    lam_Q = np.linalg.eigvalsh(-(P @ Am + Am.T @ P)).min()
    if lam_P <= 0 or lam_Q <= 0:
        raise ValueError(f"P must satisfy P > 0 and P A_m + A_m^T P < 0; smallest eigenvalues "
                         f"{lam_P:.3g} and {lam_Q:.3g} of P and -(P A_m + A_m^T P)")
    return P


def state_tracking_matching(A: np.ndarray, B: np.ndarray, Am: np.ndarray,
                            Bm: np.ndarray, rtol: float = 1e-8) -> tuple[np.ndarray, np.ndarray]:
    """Matching gains ``K_1*, K_2*`` with ``A + B K_1*^T = A_m``, ``B K_2* = B_m``.

    Raises
    ------
    ValueError
        If the matching equations have no exact solution (``A_m - A`` or ``B_m`` not in the
        range of ``B``; relative residual above ``rtol``).

    Examples
    --------
    >>> A = np.array([[0.0, 1.0], [0.0, 0.0]]); B = np.array([[0.0], [1.0]])
    >>> K1, K2 = state_tracking_matching(A, B, np.array([[0, 1], [-1, -2.]]), 2 * B)
    >>> K1.ravel().tolist(), K2.tolist()
    ([-1.0, -2.0], [[2.0]])
    """
    A, B, Am, Bm = checked_state_data(A, B, Am, Bm)
    K1T, *_ = np.linalg.lstsq(B, Am - A, rcond=None)
    K2, *_ = np.linalg.lstsq(B, Bm, rcond=None)
    for name, lhs, rhs in (("A + B K1^T = A_m", A + B @ K1T, Am), ("B K2 = B_m", B @ K2, Bm)):
        res = np.linalg.norm(lhs - rhs) / max(1.0, np.linalg.norm(rhs))
        if res > rtol:
            raise InvalidValueError(f"state-tracking matching {name} has no solution "
                             f"(relative residual {res:.2e})")
    return K1T.T, K2


def state_reference_model(Am: np.ndarray, Bm: np.ndarray, C: np.ndarray | None = None,
                          name: str = "state_reference_model") -> control.StateSpace:
    """Reference model ``x_m' = A_m x_m + B_m r`` with outputs ``x_m[j]`` (and ``y_m = C x_m``).

    Examples
    --------
    >>> Wm = state_reference_model(-np.eye(2), np.eye(2), C=np.eye(2))
    >>> Wm.output_labels
    ['x_m[0]', 'x_m[1]', 'y_m[0]', 'y_m[1]']
    """
    Am = checked_array(Am, "Am", ndim=2)
    Am = checked_array(Am, "Am", shape=(Am.shape[0], Am.shape[0]))
    Bm = checked_array(Bm, "Bm", shape=(Am.shape[0], None))
    if C is not None:
        C = checked_array(C, "C", shape=(None, Am.shape[0]))
    n, M = Bm.shape
    Cs = np.eye(n) if C is None else np.vstack([np.eye(n), np.asarray(C, dtype=float)])
    outs = vector_names("x_m", n)
    if C is not None:
        outs += vector_names("y_m", np.asarray(C).shape[0])
    return control.ss(Am, Bm, Cs, np.zeros((Cs.shape[0], M)), name=name,
                      inputs=vector_names("r", M), outputs=outs,
                      states=vector_names("x_m", n))


class StateTrackingLaw:
    """Pure update/output functions of the state-tracking adaptive controllers."""

    def __init__(self, structure: RowStructure, G: np.ndarray, signs: np.ndarray,
                 gains: list[np.ndarray], box) -> None:
        self.s = structure
        self.M = structure.M
        self.G = np.asarray(G, dtype=float)
        self.signs = np.asarray(signs, dtype=float)
        self.gT = gains
        self.gT_cat = np.concatenate(gains)
        self.box = box
        self.n_theta = structure.total
        self.nstates = self.n_theta
        self.Wo, self.Wa, self.Wx, self.Wr, self.Wu = structure.regressor_maps()
        self.SegU = structure.segment_matrix(skip_theta_n=True)
        self.row_of = structure.row_of
        self.law_gain = self.signs[self.row_of] * self.gT_cat
        n, M, p = structure.n, structure.M, structure.p
        self.inputs, self.outputs = structure.controller_signals("ex", n, "ebar")
        self.state_names = vector_names("Theta", self.n_theta)
        self._nin = len(self.inputs)
        self._ex = slice(0, n)
        self._x = slice(n, 2 * n)
        self._r = slice(2 * n, 2 * n + M)
        self._o = slice(2 * n + M, 2 * n + M + M * p)
        self._a = slice(2 * n + M + M * p, 2 * n + 2 * M + M * p)
        self._tn_idx = structure.theta_n_index()
        # with an inverse every regressor entry is one input times +-1: a gather, the signs in
        # the matrices (u_d) and gains (the law) that use it
        self._gidx = None
        if structure.inverse:
            self._gidx, self._wsign = structure.regressor_gather(n_error=n)
            self._SegU_signed = self.SegU * self._wsign
        # projection (mrac.projection.box_projection): only entries with a finite bound can be
        # at a face (of finite estimates)
        bounded = np.flatnonzero(np.isfinite(box.lower) | np.isfinite(box.upper))
        self._faces = list(zip(bounded.tolist(), box.lower[bounded].tolist(),
                               box.upper[bounded].tolist(), strict=True))
        self._neg_law_gain = -self.law_gain

    def regressor(self, theta, u):
        """Concatenated regressor and ``u_d`` (controller (111))."""
        base = self.Wx @ u[self._x] + self.Wr @ u[self._r]
        if self.s.inverse:
            w = base + self.Wo @ u[self._o] + self.Wa @ u[self._a]
            ud = self.SegU @ (theta * w)
            if not all_finite(ud.tolist()):             # NaN for NaN (module docstring)
                w = (structural_dot(self.Wx, u[self._x]) + structural_dot(self.Wr, u[self._r])
                     + structural_dot(self.Wo, u[self._o]) + structural_dot(self.Wa, u[self._a]))
                ud = structural_dot(self.SegU, theta * w)
            return w, ud
        A = self.SegU * theta
        b = A @ base
        C = A @ self.Wu
        ud = np.zeros(self.M)
        for i in range(self.M - 1, -1, -1):
            ud[i] = b[i] + C[i, i + 1:] @ ud[i + 1:]
        w = base + self.Wu @ ud
        if not all_finite(ud.tolist() + w.tolist()):    # NaN for NaN (module docstring)
            return self._structural_regressor(theta, u)
        return w, ud

    def _structural_regressor(self, theta, u):
        """The regressor without an inverse over the nonzeros of its maps, row by row from the
        last (row ``i`` holds the ``u_d`` of the later rows), as the kernel evaluates it."""
        x, r = u[self._x], u[self._r]
        w, ud = np.zeros(self.n_theta), np.zeros(self.M)
        offsets = [*self.s.offsets, self.n_theta]
        for i in range(self.M - 1, -1, -1):
            rows = slice(offsets[i], offsets[i + 1])
            w[rows] = (structural_dot(self.Wx[rows], x) + structural_dot(self.Wr[rows], r)
                       + structural_dot(self.Wu[rows], ud))
            ud[i] = structural_dot(self.SegU[i:i + 1, rows], theta[rows] * w[rows])[0]
        return w, ud

    def _theta(self, x):
        return np.minimum(np.maximum(np.asarray(x, float), self.box.lower), self.box.upper)

    def updfcn(self, t, x, u, params=None):
        """``Theta_i' = -s_i Gamma_i ebar_i omega_i`` with box projection."""
        x, u = checked_point(x, u, self.nstates, self._nin)
        theta = self._theta(x)
        if self.s.inverse:
            w = u[self._gidx] * self._wsign
        else:
            w, _ = self.regressor(theta, u)
        ebar = np.dot(self.G, u[self._ex])
        g = self._neg_law_gain * ebar[self.row_of]
        g *= w
        # box projection at the faces, on floats
        thl, gl = theta.tolist(), g.tolist()
        for j, lo, hi in self._faces:
            p, gj = thl[j], gl[j]
            if (p <= lo and gj < 0.0) or (p >= hi and gj > 0.0):
                g[j] = 0.0
        return g

    def outfcn(self, t, x, u, params=None):
        """Outputs ``ud``, ``thetaN`` (with an inverse), ``ebar``."""
        x, u = checked_point(x, u, self.nstates, self._nin)
        theta = self._theta(x)
        ebar = np.dot(self.G, u[self._ex])
        if self.s.inverse:
            tw = theta * u[self._gidx]
            ud = np.dot(self._SegU_signed, tw)
            if not all_finite(ud.tolist()):             # NaN for NaN (module docstring)
                ud = structural_dot(self._SegU_signed, tw)
            return np.concatenate((ud, theta[self._tn_idx], ebar))
        _, ud = self.regressor(theta, u)
        return np.concatenate((ud, ebar))

    def lyapunov(self, ex: np.ndarray, xs: np.ndarray, P: np.ndarray, true: Sequence,
                 weights: np.ndarray | None = None) -> np.ndarray:
        """``V = e_x^T P e_x + sum w_i Theta~_i^T Gamma_i^-1 Theta~_i`` along a trajectory."""
        ex = np.atleast_2d(ex)
        xs = np.atleast_2d(xs)
        tt = xs - np.concatenate(true)[:, None]
        inv = np.where(self.gT_cat > 0, 1.0 / np.where(self.gT_cat > 0, self.gT_cat, 1.0), 0.0)
        w = np.ones(self.M) if weights is None else np.asarray(weights, float)
        V = np.einsum("it,ij,jt->t", ex, P, ex)
        return V + np.sum((w[self.row_of] * inv)[:, None] * tt**2, axis=0)


def _make(law: StateTrackingLaw, x0: np.ndarray, name: str) -> AdaptiveIOSystem:
    law.box.check(x0, "initial Theta")
    sys = AdaptiveIOSystem(law.updfcn, law.outfcn, x0=x0, law=law, inputs=law.inputs,
                           outputs=law.outputs, states=law.state_names, name=name)
    return attach_kernel(sys, lazy_kernel("adaptctl.mrac.state_tracking_kernels",
                                          "state_tracking_kernel",
                                          law))


def state_tracking_known_controller(
    A: np.ndarray, B: np.ndarray, Am: np.ndarray, Bm: np.ndarray, *, Q: np.ndarray | None = None,
    n_params: int = 4, theta_n0: Sequence[float] | np.ndarray = (1.0, 0.0, 1.0, 0.0),
    gamma: float = 1.0, theta_n_bounds: tuple | None = None,
    name: str = "state_tracking_known_controller",
) -> control.NonlinearIOSystem:
    """State tracking with ``(A, B)`` known and an adaptive inverse (eqs. (95)-(104)).

    Parameters
    ----------
    A, B : ndarray
        Known plant matrices.
    Am, Bm : ndarray
        Reference model (must be matchable: :func:`state_tracking_matching`).
    Q : ndarray, optional
        Right-hand side of ``P A_m + A_m^T P = -Q`` (identity); ``P`` from
        :func:`adaptctl.analysis.lyapunov_certificate`.
    n_params, theta_n0, gamma, theta_n_bounds
        Inverse parameters per channel, their initial values, adaptation gain and box (the
        dead-zone default keeps slopes >= 0.05 and the break points on their sides).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ex[j]``, ``x[j]``, ``r[i]``, ``omegaN[k]``, ``aN[i]``; outputs ``ud[i]``,
        ``thetaN[k]``, ``ebar[i]``; ``sys.P`` is the Lyapunov matrix.

    Examples
    --------
    >>> A = np.array([[0.0, 1.0], [0.0, 0.0]]); B = np.array([[0.0], [1.0]])
    >>> c = state_tracking_known_controller(A, B, np.array([[0, 1], [-1, -2.]]), B)
    >>> c.output_labels
    ['ud[0]', 'thetaN[0]', 'thetaN[1]', 'thetaN[2]', 'thetaN[3]', 'ebar[0]']
    """
    A, B, Am, Bm = (np.asarray(m, dtype=float) for m in (A, B, Am, Bm))
    K1, K2 = state_tracking_matching(A, B, Am, Bm)
    n, M = B.shape
    P = _P_matrix(Am, Q)
    st = RowStructure(M=M, n=n, p=int(n_params), triangular=False)
    tn0 = np.broadcast_to(np.asarray(theta_n0, float), (M, st.p))
    Theta0 = structured_parameters(st, np.eye(M), K1, K2, tn0)
    gains = [np.concatenate([np.full(st.p, float(gamma)), np.zeros(q - st.p)]) for q in st.sizes]
    if gamma < 0:
        raise ValueError(f"gamma must be >= 0, got {gamma}")
    law = StateTrackingLaw(st, B.T @ P, np.ones(M), gains, _theta_box(st, theta_n_bounds))
    sys = _make(law, np.concatenate(Theta0), name)
    sys.P = P
    return sys


def state_tracking_parameters(A: np.ndarray, B: np.ndarray, Am: np.ndarray, Bm: np.ndarray, *,
                              theta_n: np.ndarray | None = None) -> StateTrackingParameters:
    """True parameters of design (b): ``K_1*, K_2*``, ``K_p = K_2*^-1 = L_0 D* U``, ``Theta_i*``.

    Parameters
    ----------
    A, B : ndarray
        Plant matrices (or those of a nominal model).
    Am, Bm : ndarray
        Reference model (must be matchable: :func:`state_tracking_matching`).
    theta_n : array_like (M, p), optional
        Per-channel actuator parameters ``theta*_Ni``; omit for the design without inverse.

    Returns
    -------
    StateTrackingParameters

    Examples
    --------
    >>> A = -np.eye(2); B = np.array([[1.0, 0.5], [0.0, 1.0]])
    >>> par = state_tracking_parameters(A, B, -2 * np.eye(2), B)
    >>> par.L0.tolist(), par.d.tolist()
    ([[1.0, 0.0], [0.0, 1.0]], [1.0, 1.0])
    """
    A, B, Am, Bm = checked_state_data(A, B, Am, Bm)
    if theta_n is not None:
        theta_n = checked_array(theta_n, "theta_n", shape=(B.shape[1], None))
    K1, K2 = state_tracking_matching(A, B, Am, Bm)
    Kp = np.linalg.inv(K2)
    L0, D, U = ldu(Kp)
    M = K2.shape[0]
    p = 0 if theta_n is None else np.asarray(theta_n).shape[-1]
    st = RowStructure(M=M, n=np.asarray(A).shape[0], p=p, triangular=True)
    Theta = structured_parameters(st, U, K1, K2, None if theta_n is None else
                                  np.asarray(theta_n, float).reshape(M, p))
    return StateTrackingParameters(Theta=Theta, d=np.diag(D).copy(), L0=L0, U=U, K1=K1, K2=K2,
                                   Kp=Kp, structure=st)


def state_tracking_adaptive_controller(
    Am: np.ndarray, Bm: np.ndarray, L0: np.ndarray, signs: Sequence[float], *,
    Q: np.ndarray | None = None, n_params: int = 4, inverse: bool = True,
    initial: StateTrackingParameters | None = None,
    theta_n0: Sequence[float] | np.ndarray | None = (1.0, 0.0, 1.0, 0.0),
    gamma_theta: float | Sequence = 1.0, theta_n_bounds: tuple | None = None,
    theta_bounds: ParameterBox | None = None, P: np.ndarray | None = None,
    name: str = "state_tracking_controller",
) -> control.NonlinearIOSystem:
    """State tracking with ``(A, B)`` unknown, ``K_p = L_0 D* U``, ``L_0`` known (eqs. (105)-(118)).

    Parameters
    ----------
    Am, Bm : ndarray
        Reference model.
    L0 : ndarray (M, M)
        Known unit lower-triangular factor of ``K_p = K_2*^-1``.
    signs : sequence of +1/-1
        ``sign(d*_i)``.
    Q : ndarray, optional
        Lyapunov right-hand side (identity).
    n_params, inverse, theta_n0, theta_n_bounds
        As for :func:`adaptctl.mrac.ldu_adaptive_controller`.
    initial : StateTrackingParameters, optional
        Initial estimates ``Theta`` (e.g. :func:`state_tracking_parameters` of a nominal
        model); default zero.
    gamma_theta : float or per-row sequences
        Adaptation gains (0 freezes).
    theta_bounds : ParameterBox, optional
        Projection box of all the estimates ``Theta`` (eqs. (85)-(91) applied to (117)); it
        replaces ``theta_n_bounds``.  Default: only the ``theta_N`` entries are bounded.
    P : ndarray (n, n), optional
        A given Lyapunov matrix ``P = P^T > 0`` with ``P A_m + A_m^T P < 0`` (checked) instead of
        the solution for ``Q``; the law only needs ``Q = -(P A_m + A_m^T P) > 0``.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ex``, ``x``, ``r`` (+ ``omegaN``, ``aN``); outputs ``ud`` (+ ``thetaN``),
        ``ebar``; ``sys.P`` is the Lyapunov matrix.

    Raises
    ------
    ValueError
        ``L0`` not unit lower triangular, missing/invalid signs, unstable ``A_m``.

    Examples
    --------
    >>> c = state_tracking_adaptive_controller(-np.eye(2), np.eye(2), np.eye(2), [1, 1])
    >>> c.input_labels[:3], c.nstates
    (['ex[0]', 'ex[1]', 'x[0]'], 21)
    """
    Am, Bm, L0 = (np.asarray(m, dtype=float) for m in (Am, Bm, L0))
    n, M = Bm.shape
    sg = check_signs(signs, M)
    if L0.shape != (M, M) or not np.allclose(np.diag(L0), 1) or np.any(np.triu(L0, 1) != 0):
        raise ValueError(f"L0 must be a {M}x{M} unit lower-triangular matrix, got {L0.tolist()}")
    P = _P_matrix(Am, Q) if P is None else _checked_P(P, Am)
    st = RowStructure(M=M, n=n, p=int(n_params) if inverse else 0, triangular=True)
    gains = row_gains(gamma_theta, st.sizes, "gamma_theta")
    if theta_bounds is None:
        box = _theta_box(st, theta_n_bounds)
    elif not isinstance(theta_bounds, ParameterBox) or theta_bounds.size != st.total:
        raise ValueError(f"theta_bounds must be a ParameterBox of size {st.total}, got "
                         f"{theta_bounds!r}")
    else:
        box = theta_bounds
    law = StateTrackingLaw(st, (Bm @ L0).T @ P, sg, gains, box)
    x0 = np.zeros(st.total)
    if initial is not None:
        x0 = np.concatenate([np.asarray(t, float).ravel() for t in initial.Theta])
        if x0.size != st.total:
            raise ValueError(f"initial.Theta must have {st.total} entries in all, got {x0.size}")
    if inverse and theta_n0 is not None:
        x0[st.theta_n_index()] = np.broadcast_to(np.asarray(theta_n0, float), (M, st.p)).ravel()
    sys = _make(law, x0, name)
    sys.P = P
    return sys
