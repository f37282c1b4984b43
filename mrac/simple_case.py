"""The simple case ``G(D) = W_m(D) K_p`` (Tao & Burkholder (2011), eqs. (28)-(53)).

Plant ``y = W_m(D) K_p [u]``, ``u = N(v)``, reference ``y_m = W_m(D)[r]`` and the open-loop
controller ``u_d = Theta_3 r`` with ``Theta_3* = K_p^-1``.  The tracking error is
``xi_m(D)[e] = K_p (u - K_p^-1 r) = K_p rho`` with ``rho_i = Theta~_i^T omega_i``,
``Theta_i = [theta_Ni, (Theta_3)_i]``, ``omega_i = [-omega_Ni, r]`` (no state feedback, no
``Theta_0`` terms because ``U = I`` is known).

* ``K_p = S D_s`` with ``S = S^T > 0`` unknown and ``D_s`` known (laws (43)-(45),
  :func:`simple_case_controller` with ``kind="SDs"``).  With one common filter ``h = 1/f``
  (``f`` stable of degree >= the largest row degree of ``xi_m``; ``h xi_m = W_m^-1``-filtering
  of the paper's ``w_m``), ``zeta_i = h[omega_i]``, ``chi_i = Theta_i^T zeta_i -
  h[Theta_i^T omega_i]`` and ``ebar = h[xi_m[e]] = K_p (Theta~^T zeta - chi)``, an estimate
  ``K^_p`` of ``K_p`` (a full matrix) gives the estimation error (eq. (31))
  ``eps = ebar + K^_p chi = S D_s [Theta~_i^T zeta_i]_i + K~_p chi`` (eq. (42)) and the laws

  ``Theta_i' = -gamma_i d_si eps_i zeta_i / m^2`` (43), ``K^_p' = -gamma eps chi^T / m^2``
  (44), ``m^2 = 1 + sum zeta_i^T zeta_i + sum chi_i^2`` (45).

  ``V = sum Theta~_i^T Theta~_i / gamma_i + tr(K~_p^T S^-1 K~_p) / gamma`` (46) has
  ``V' = -2 eps^T S^-1 eps / m^2 <= 0`` (47) (plus the projection, which only decreases it);
* ``K_p = D*`` diagonal (laws (49)-(51)): the LDU estimator with ``L = I`` known (``theta_L``
  frozen at 0) and ``d_i`` estimated (``kind="diagonal"``).

:func:`simple_case_plant` realises ``W_m K_p`` from an interactor.
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np

from adaptctl.analysis import Interactor
from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.validation import checked_array, checked_vector
from adaptctl.mrac._output_tracking_plan import checked_point
from adaptctl.mrac.ldu_design import _theta_box, check_signs
from adaptctl.mrac.output_tracking import OutputTrackingLaw, make_controller
from adaptctl.mrac.projection import ParameterBox
from adaptctl.mrac.structure import RowStructure

__all__ = ["simple_case_controller", "simple_case_plant", "SimpleCaseLaw"]


class SimpleCaseLaw(OutputTrackingLaw):
    """Laws (43)-(45) of the design for ``K_p = S D_s`` (module docstring).

    The evaluation plan is that of the SDU estimator with one common filter; its ``M x M``
    estimator block holds ``K^_p`` (row-major, states ``Kp[i,j]``) instead of an estimate of
    ``S^-1``.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.state_names = [s.replace("P[", "Kp[", 1) if s.startswith("P[") else s
                            for s in self.state_names]
        self._neg_gP = -self.gP

    def _estimation_error(self, vals: list, est: list) -> list:
        """``eps = ebar + K^_p chi`` (eq. (31))."""
        plan = self.plan
        chi = vals[plan.v_chi]
        M = self.M
        eps = []
        for i, p0 in enumerate(plan.P_rows):
            acc = vals[i]                                # ebar_i
            for j in range(M):
                acc += est[p0 + j] * chi[j]              # K^_p[i, j] chi_j
            eps.append(acc)
        return eps

    def _m2(self, vals: list, chi: list) -> float:
        """``m^2 = 1 + sum zeta_i^T zeta_i + sum chi_i^2`` (eq. (45))."""
        return 1.0 + sum(vals[self.plan.v_zz]) + sum(c * c for c in chi)

    def signals(self, x: np.ndarray, u: np.ndarray) -> dict:
        """As :meth:`OutputTrackingLaw.signals`, with ``Kp`` (the estimate) and ``m2`` (45)."""
        sig = super().signals(x, u)
        sig["Kp"] = sig.pop("P")
        sig["m2"] = 1.0 + float(sig["zeta"] @ sig["zeta"]) + float(sig["chi"] @ sig["chi"])
        return sig

    def updfcn(self, t, x, u, params=None):
        """Laws (43)-(44) normalised by (45), with the box projection of ``Theta``."""
        plan = self.plan
        x, u = checked_point(x, u, self.nstates, plan.nin)
        nt = self.n_theta
        buf = np.empty(plan.nbuf)
        work, est, estl, _, vals, chi, eps, _, _ = self._core(x, u, buf)
        m2 = self._m2(vals, chi)
        zeta = work[plan.w_zeta]
        out = buf[:self.nstates]
        np.divide(self._neg_law_gain * np.array(eps)[plan.row_of] * zeta, m2, out=out[:nt])
        j, g, M = nt, self._neg_gP, self.M
        for i in range(M):
            for k in range(M):
                out[j] = g * eps[i] * chi[k] / m2
                j += 1
        outl = out[:plan.nproj].tolist()
        for j, lo, hi in plan.faces:
            p, gj = estl[j], outl[j]
            if (p <= lo and gj < 0.0) or (p >= hi and gj > 0.0):
                out[j] = 0.0
        return out

    def lyapunov(self, xs: np.ndarray, Theta: list, Kp: np.ndarray,
                 Ds: np.ndarray) -> np.ndarray:
        """``V`` of eq. (46) along controller states ``xs`` (shape ``(nstates, N)``)."""
        xs = np.atleast_2d(np.asarray(xs, dtype=float).T).T
        M = self.M
        tt = xs[:self.n_theta] - np.concatenate(Theta)[:, None]
        inv = np.where(self.gT_cat > 0, 1.0 / np.where(self.gT_cat > 0, self.gT_cat, 1.0), 0.0)
        V = np.sum(inv[:, None] * tt**2, axis=0)
        if self.gP > 0:
            S_inv = np.linalg.inv(np.asarray(Kp, float) @ np.diag(1.0 / np.asarray(Ds, float)))
            Kt = xs[self.n_theta:self.n_est].T.reshape(-1, M, M) - np.asarray(Kp, float)
            V += np.einsum("tji,jk,tki->t", Kt, S_inv, Kt) / self.gP
        return V


def simple_case_plant(interactor_matrix: Interactor, Kp: np.ndarray,
                      name: str = "simple_plant") -> control.StateSpace:
    """``G = W_m K_p`` as a ``StateSpace`` (inputs ``u[i]``, outputs ``y[i]``).

    Examples
    --------
    >>> from adaptctl.analysis import interactor
    >>> xi = interactor(control.tf([[[1], [0]], [[0], [1]]], [[[1, 1], [1]], [[1], [1, 1]]]))
    >>> G = simple_case_plant(xi, [[2.0, 1.0], [1.0, 3.0]])
    >>> bool(np.allclose(G(10j) * (10j + 1), [[2, 1], [1, 3]]))
    True
    """
    M = interactor_matrix.M
    Kp = checked_array(Kp, "Kp", shape=(M, M))
    Wm = interactor_matrix.reference_model()
    G = Wm * control.ss([], [], [], Kp, dt=Wm.dt)
    return control.ss(G.A, G.B, G.C, G.D, dt=G.dt, name=name,
                      inputs=vector_names("u", M), outputs=vector_names("y", M))


def simple_case_controller(
    interactor_matrix: Interactor, signs: Sequence[float], *, kind: str = "SDs",
    gammas: float | Sequence[float] | None = None, n_params: int = 4,
    theta3_0: np.ndarray | None = None,
    theta_n0: Sequence[float] | np.ndarray = (1.0, 0.0, 1.0, 0.0),
    gamma_theta: float | Sequence = 1.0, gamma_P: float = 1.0, gamma_d: float = 1.0,
    theta_n_bounds: tuple | None = None, common_filter: Sequence[float] | None = None,
    kp0: np.ndarray | None = None, name: str = "simple_case_controller",
) -> control.NonlinearIOSystem:
    """Adaptive ``u_d = Theta_3 r`` with adaptive inverse for ``G = W_m K_p``.

    Parameters
    ----------
    interactor_matrix : analysis.Interactor
        ``xi_m = W_m^-1`` (continuous time).
    signs : sequence of +1/-1
        ``sign(d*_i)`` (``K_p = S D_s``: the signs in ``D_s``; diagonal: of ``K_p``).
    kind : {"SDs", "diagonal"}
    gammas : float or sequence, optional
        ``gamma_i`` of ``D_s`` (``kind="SDs"``).
    theta3_0 : ndarray (M, M), optional
        Initial ``Theta_3`` (default identity).
    theta_n0, theta_n_bounds, n_params
        Adaptive inverse (as in :func:`adaptctl.mrac.ldu_adaptive_controller`).
    gamma_theta, gamma_P, gamma_d : adaptation gains.
        ``kind="SDs"``: ``gamma_i`` of law (43) and ``gamma`` of law (44) (``gamma_P``);
        ``kind="diagonal"``: laws (49)-(51).
    common_filter : polynomial, optional
        Filter ``f`` (common; default as in the SDU/LDU designs).
    kp0 : ndarray (M, M), optional
        Initial estimate ``K^_p(0)`` of ``K_p`` (``kind="SDs"``; default identity).  Any
        matrix is admissible: law (44) adapts it from anywhere.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``e``, ``r``, ``omegaN``, ``aN``; outputs ``ud``, ``thetaN``, ``eps``;
        ``sys.law`` evaluates the laws (``signals``, ``lyapunov``).

    Examples
    --------
    >>> from adaptctl.analysis import interactor
    >>> xi = interactor(control.tf([[[1], [0]], [[0], [1]]], [[[1, 1], [1]], [[1], [1, 1]]]))
    >>> simple_case_controller(xi, [1, 1]).input_labels[:4]
    ['e[0]', 'e[1]', 'r[0]', 'r[1]']
    """
    xi = interactor_matrix
    if kind not in ("SDs", "diagonal"):
        raise InvalidValueError(f"kind must be 'SDs' or 'diagonal', got {kind!r}")
    if xi.dt:
        raise InvalidValueError("the simple-case designs are implemented in continuous time")
    M = xi.M
    sg = check_signs(signs, M)
    st = RowStructure(M=M, n=0, p=int(n_params), triangular=False)
    if kind == "SDs":
        g = np.ones(M) if gammas is None else checked_vector(gammas, "gammas", M,
                                                             broadcast=True)
        if np.any(g <= 0):
            raise InvalidValueError(f"gammas must be positive, got {g.tolist()}")
        est, Ds, gP, gd = "sdu", sg * g, gamma_P, 0.0
        filters = None if common_filter is None else [common_filter]
    else:
        est, Ds, gP, gd = "ldu", None, 0.0, gamma_d
        filters = None if common_filter is None else [common_filter] * M
    dbox = ParameterBox(np.where(sg > 0, 1e-6, -np.inf), np.where(sg > 0, np.inf, -1e-6), M)
    law = (SimpleCaseLaw if kind == "SDs" else OutputTrackingLaw)(
        xi, st, estimator=est, signs=sg, filters=filters, gamma_theta=gamma_theta, gamma_L=0.0,
        gamma_d=gd, gamma_P=gP, theta_bounds=_theta_box(st, theta_n_bounds), d_bounds=dbox, Ds=Ds,
    )
    T3 = np.eye(M) if theta3_0 is None else checked_array(theta3_0, "theta3_0")
    if T3.shape != (M, M):
        raise ShapeError(f"theta3_0 must be {M}x{M}, got shape {T3.shape}")
    tn = np.broadcast_to(np.asarray(theta_n0, float), (M, st.p))
    x0 = np.zeros(law.nstates)
    x0[:law.n_theta] = np.concatenate([np.concatenate([tn[i], T3[i]]) for i in range(M)])
    if est == "sdu":
        K0 = np.eye(M) if kp0 is None else np.asarray(kp0, dtype=float)
        if K0.shape != (M, M) or not np.all(np.isfinite(K0)):
            raise InvalidValueError(f"kp0 must be a finite {M}x{M} matrix, got {np.shape(kp0)}")
        x0[law.n_theta:law.n_est] = K0.ravel()
    else:
        x0[law.n_theta:law.n_theta + M] = sg
    return make_controller(law, x0, name)
