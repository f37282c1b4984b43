"""Basic designs of Tao & Burkholder (2011), Section III, eqs. (56)-(60).

(a) ``(A, B, C)`` known, no actuator nonlinearity: the fixed state feedback
``u_d = K_1*^T x + K_2* r`` (eq. (56)) with the matching gains (57)
(:func:`adaptctl.mrac.output_tracking_gains`); :func:`nominal_controller`.

(b) ``(A, B, C)`` unknown, no nonlinearity: adaptive ``u_d = K_1(t)^T x + K_2(t) r`` (eq. (58)),
realised as the LDU design without inverse, ``adaptctl.mrac.ldu_adaptive_controller(...,
inverse=False)`` (:func:`adaptive_state_feedback`).

(c) ``(A, B, C)`` known, unknown nonlinearity: fixed ``K_1*, K_2*`` and an adaptive inverse
driven by ``e = W_m(D) K_p [-theta~_N^T omega_N] + d`` (eq. (60)),
:func:`known_plant_inverse_controller`.
Since ``K_p`` is known, ``K_p^-1 h[xi_m[e]] = -h[theta~_N^T omega_N]`` row by row; with the swapping
signal this is the SDU estimator of :mod:`adaptctl.mrac.output_tracking` with ``S D_s = K_p`` frozen
(``P = K_p^-1``, ``D_s = I``) and only the ``theta_N`` entries of the row parameters adapted.
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np

from adaptctl.analysis import Interactor
from adaptctl.analysis.errors import ShapeError
from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.validation import checked_array

__all__ = ["nominal_controller", "adaptive_state_feedback", "known_plant_inverse_controller"]


def nominal_controller(K1: np.ndarray, K2: np.ndarray, *, dt: float | None = None,
                       name: str = "nominal_controller") -> control.StateSpace:
    """Fixed state feedback ``u_d = K_1^T x + K_2 r`` (basic design (a), eq. (56)).

    Parameters
    ----------
    K1 : ndarray (n, M)
    K2 : ndarray (M, M)
    dt : float, optional
        Sampling time (discrete loops); default continuous.

    Returns
    -------
    control.StateSpace
        Static gain with inputs ``x[j]``, ``r[i]`` and outputs ``ud[i]``.

    Examples
    --------
    >>> c = nominal_controller(np.ones((3, 2)), np.eye(2))
    >>> c.input_labels, c.output_labels
    (['x[0]', 'x[1]', 'x[2]', 'r[0]', 'r[1]'], ['ud[0]', 'ud[1]'])
    """
    K1 = checked_array(K1, "K1", ndim=2)
    K2 = checked_array(K2, "K2", ndim=2)
    if K2.shape[0] != K2.shape[1] or K1.shape[1] != K2.shape[0]:
        raise ShapeError(
            f"need K1 (n, M) and K2 (M, M), got shapes {K1.shape} and {K2.shape}")
    n, M = K1.shape
    D = np.hstack([K1.T, K2])
    return control.ss([], [], [], D, dt=dt if dt else 0, name=name,
                      inputs=vector_names("x", n) + vector_names("r", M),
                      outputs=vector_names("ud", M))


def adaptive_state_feedback(interactor_matrix: Interactor, n_states: int, signs: Sequence[float],
                            **kwargs) -> control.NonlinearIOSystem:
    """Basic design (b): adaptive state feedback (eq. (58)) without actuator compensation.

    The LDU-based adaptive controller with ``inverse=False``; keyword arguments as for
    :func:`adaptctl.mrac.ldu_adaptive_controller`.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> from adaptctl.analysis import interactor
    >>> c = adaptive_state_feedback(interactor(aircraft_lateral()), 5, [1, 1])
    >>> c.output_labels
    ['ud[0]', 'ud[1]', 'eps[0]', 'eps[1]']
    """
    from adaptctl.mrac.ldu_design import ldu_adaptive_controller

    kwargs.setdefault("name", "adaptive_state_feedback")
    return ldu_adaptive_controller(interactor_matrix, n_states, signs, inverse=False, **kwargs)


def known_plant_inverse_controller(
    interactor_matrix: Interactor, K1: np.ndarray, K2: np.ndarray, *, n_params: int = 4,
    theta_n0: Sequence[float] | np.ndarray = (1.0, 0.0, 1.0, 0.0), gamma: float = 1.0,
    theta_n_bounds: tuple | None = None, common_filter: Sequence[float] | None = None,
    name: str = "known_plant_inverse_controller",
) -> control.NonlinearIOSystem:
    """Basic design (c): known ``(A, B, C)``, fixed ``K_1*, K_2*``, adaptive inverse (eq. (60)).

    Parameters
    ----------
    interactor_matrix : analysis.Interactor
        Interactor of the (known) plant; its ``Kp`` is used as known.
    K1, K2 : ndarray
        Matching gains (eq. (57)).
    n_params : int, default 4
    theta_n0 : array_like, default (1, 0, 1, 0)
        Initial inverse estimates (per channel or ``(M, p)``).
    gamma : float, default 1
        Adaptation gain of the ``theta_Ni``.
    theta_n_bounds : (lower, upper), optional
        Projection box of each ``theta_Ni`` (dead-zone default as in the LDU design).
    common_filter : polynomial, optional
        Common filter ``f`` (degree >= the largest row degree of ``xi_m``).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``e``, ``x``, ``r``, ``omegaN``, ``aN``; outputs ``ud``, ``thetaN``, ``eps``.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> from adaptctl.analysis import interactor
    >>> from adaptctl.mrac import output_tracking_gains
    >>> P = aircraft_lateral(); K1, K2 = output_tracking_gains(P)
    >>> c = known_plant_inverse_controller(interactor(P), K1, K2)
    >>> c.nstates > 0
    True
    """
    from adaptctl.mrac.ldu_design import _theta_box
    from adaptctl.mrac.output_tracking import OutputTrackingLaw, make_controller
    from adaptctl.mrac.projection import ParameterBox
    from adaptctl.mrac.structure import RowStructure, structured_parameters

    xi = interactor_matrix
    M = xi.M
    K1 = np.asarray(K1, dtype=float)
    st = RowStructure(M=M, n=K1.shape[0], p=int(n_params), triangular=False)
    tn0 = np.broadcast_to(np.asarray(theta_n0, float), (M, st.p))
    Theta0 = structured_parameters(st, np.eye(M), K1, np.asarray(K2, float), tn0)
    gains = [np.concatenate([np.full(st.p, float(gamma)), np.zeros(q - st.p)])
             for q in st.sizes]
    law = OutputTrackingLaw(
        xi, st, estimator="sdu", signs=np.ones(M),
        filters=None if common_filter is None else [common_filter],
        gamma_theta=gains, gamma_L=0.0, gamma_d=0.0, gamma_P=0.0,
        theta_bounds=_theta_box(st, theta_n_bounds), d_bounds=ParameterBox.unbounded(M),
        Ds=np.ones(M),
    )
    x0 = np.zeros(law.nstates)
    x0[:law.n_theta] = np.concatenate(Theta0)
    x0[law.n_theta:law.n_est] = np.linalg.inv(xi.Kp).ravel()
    law.tbox.check(x0[:law.n_theta], "initial Theta")
    return make_controller(law, x0, name)
