"""The simple case ``G(D) = W_m(D) K_p`` (Tao & Burkholder (2011), eqs. (28)-(53)).

Plant ``y = W_m(D) K_p [u]``, ``u = N(v)``, reference ``y_m = W_m(D)[r]`` and the open-loop
controller ``u_d = Theta_3 r`` with ``Theta_3* = K_p^-1``.  The tracking error is
``xi_m(D)[e] = K_p (u - K_p^-1 r) = K_p rho`` with ``rho_i = Theta~_i^T omega_i``,
``Theta_i = [theta_Ni, (Theta_3)_i]``, ``omega_i = [-omega_Ni, r]`` (no state feedback, no
``Theta_0`` terms because ``U = I`` is known).

* ``K_p = S D_s`` (laws (43)-(45)): the SDU estimator with a common filter, ``P -> S^-1``
  (symmetric) and the known ``D_s`` (:func:`simple_case_controller` with ``kind="SDs"``);
* ``K_p = D*`` diagonal (laws (49)-(51)): the LDU estimator with ``L = I`` known (``theta_L``
  frozen at 0) and ``d_i`` estimated (``kind="diagonal"``).

:func:`simple_case_plant` realises ``W_m K_p`` from an interactor.
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np

from analysis import Interactor
from analysis.signals import vector_names
from mrac.ldu_design import _theta_box, check_signs
from mrac.output_tracking import OutputTrackingLaw, make_controller
from mrac.projection import ParameterBox
from mrac.structure import RowStructure

__all__ = ["simple_case_controller", "simple_case_plant"]


def simple_case_plant(interactor_matrix: Interactor, Kp: np.ndarray,
                      name: str = "simple_plant") -> control.StateSpace:
    """``G = W_m K_p`` as a ``StateSpace`` (inputs ``u[i]``, outputs ``y[i]``).

    Examples
    --------
    >>> from analysis import interactor
    >>> xi = interactor(control.tf([[[1], [0]], [[0], [1]]], [[[1, 1], [1]], [[1], [1, 1]]]))
    >>> G = simple_case_plant(xi, [[2.0, 1.0], [1.0, 3.0]])
    >>> bool(np.allclose(G(10j) * (10j + 1), [[2, 1], [1, 3]]))
    True
    """
    Wm = interactor_matrix.reference_model()
    Kp = np.asarray(Kp, dtype=float)
    G = Wm * control.ss([], [], [], Kp, dt=Wm.dt)
    M = Kp.shape[0]
    return control.ss(G.A, G.B, G.C, G.D, dt=G.dt, name=name,
                      inputs=vector_names("u", M), outputs=vector_names("y", M))


def simple_case_controller(
    interactor_matrix: Interactor, signs: Sequence[float], *, kind: str = "SDs",
    gammas: float | Sequence[float] | None = None, n_params: int = 4,
    theta3_0: np.ndarray | None = None,
    theta_n0: Sequence[float] | np.ndarray = (1.0, 0.0, 1.0, 0.0),
    gamma_theta: float | Sequence = 1.0, gamma_P: float = 1.0, gamma_d: float = 1.0,
    theta_n_bounds: tuple | None = None, common_filter: Sequence[float] | None = None,
    name: str = "simple_case_controller",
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
        Adaptive inverse (as in :func:`mrac.ldu_adaptive_controller`).
    gamma_theta, gamma_P, gamma_d : adaptation gains.
    common_filter : polynomial, optional
        Filter ``f`` (common; default as in the SDU/LDU designs).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``e``, ``r``, ``omegaN``, ``aN``; outputs ``ud``, ``thetaN``, ``eps``.

    Examples
    --------
    >>> from analysis import interactor
    >>> xi = interactor(control.tf([[[1], [0]], [[0], [1]]], [[[1, 1], [1]], [[1], [1, 1]]]))
    >>> simple_case_controller(xi, [1, 1]).input_labels[:4]
    ['e[0]', 'e[1]', 'r[0]', 'r[1]']
    """
    xi = interactor_matrix
    if xi.dt:
        raise ValueError("the simple-case designs are implemented in continuous time")
    M = xi.M
    sg = check_signs(signs, M)
    st = RowStructure(M=M, n=0, p=int(n_params), triangular=False)
    if kind == "SDs":
        g = np.ones(M) if gammas is None else np.broadcast_to(np.asarray(gammas, float), (M,))
        if np.any(g <= 0):
            raise ValueError(f"gammas must be positive, got {g.tolist()}")
        est, Ds, gP, gd = "sdu", sg * g, gamma_P, 0.0
        filters = None if common_filter is None else [common_filter]
    elif kind == "diagonal":
        est, Ds, gP, gd = "ldu", None, 0.0, gamma_d
        filters = None if common_filter is None else [common_filter] * M
    else:
        raise ValueError(f"kind must be 'SDs' or 'diagonal', got {kind!r}")
    dbox = ParameterBox(np.where(sg > 0, 1e-6, -np.inf), np.where(sg > 0, np.inf, -1e-6), M)
    law = OutputTrackingLaw(
        xi, st, estimator=est, signs=sg, filters=filters, gamma_theta=gamma_theta, gamma_L=0.0,
        gamma_d=gd, gamma_P=gP, theta_bounds=_theta_box(st, theta_n_bounds), d_bounds=dbox, Ds=Ds,
    )
    T3 = np.eye(M) if theta3_0 is None else np.asarray(theta3_0, dtype=float)
    if T3.shape != (M, M):
        raise ValueError(f"theta3_0 must be {M}x{M}, got shape {T3.shape}")
    tn = np.broadcast_to(np.asarray(theta_n0, float), (M, st.p))
    x0 = np.zeros(law.nstates)
    x0[:law.n_theta] = np.concatenate([np.concatenate([tn[i], T3[i]]) for i in range(M)])
    if est == "sdu":
        x0[law.n_theta:law.n_est] = np.eye(M).ravel()
    else:
        x0[law.n_theta:law.n_theta + M] = sg
    return make_controller(law, x0, name)
