"""SDU-based adaptive actuator-nonlinearity compensation (Tao & Burkholder (2011), eq. (94)).

``K_p = S D_s U_s`` (eqs. (26)-(27)) with ``S = S^T > 0`` unknown, ``D_s = diag(sign(d*_i)
gamma_i)`` known and ``U_s`` unit upper triangular.  The controller is the structure (66) with
``Theta_0* = I - U_s`` (:mod:`adaptctl.mrac.structure`); the estimator (see
:mod:`adaptctl.mrac.output_tracking`)
uses one common filter ``h = 1/f``, an estimate ``P`` of the symmetric ``S^-1`` and
``eps = P ebar + D_s chi``, with ``Theta_i' = -s_i Gamma_i eps_i zeta_i / m^2`` and
``P' = -Gamma_P sym(eps ebar^T) / m^2``, continuous or discrete time (the same increments;
with ``V = 1/2 (sum Theta~_i^T Gamma_i^-1 Theta~_i + tr(P~^2)/Gamma_P)`` and ``m^2 >= zeta^T zeta
+ ebar^T ebar``, ``V(t+1) - V(t) <= -(1 - g/2) eps^T eps / m^2`` with ``g = max(max_i Gamma_i
gamma_i^2, Gamma_P)``, so ``0 < g < 2`` is required there).

The estimate ``P`` is projected onto ``lower <= lambda(P) <= upper`` (``P_bounds``) from known
bounds on the eigenvalues of ``S``: ``P = 0`` (where nothing adapts, since then ``eps = D_s chi``
vanishes with ``chi``) is not an admissible estimate, and from any admissible ``P(0)`` the law
adapts.
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np

from adaptctl.analysis import Interactor, interactor
from adaptctl.analysis.interactor import as_square_strictly_proper
from adaptctl.analysis.validation import checked_array
from adaptctl.mrac.decompositions import _gammas as checked_gammas
from adaptctl.mrac.decompositions import sdu
from adaptctl.mrac.design_checks import eigenvalue_bounds
from adaptctl.mrac.ldu_design import _theta_box, check_signs
from adaptctl.mrac.matching import output_tracking_gains
from adaptctl.mrac.output_tracking import OutputTrackingLaw, make_controller
from adaptctl.mrac.parameters import SDUParameters
from adaptctl.mrac.projection import ParameterBox
from adaptctl.mrac.structure import RowStructure, structured_parameters

__all__ = ["sdu_adaptive_controller", "sdu_parameters"]


def sdu_parameters(plant: control.StateSpace, interactor_matrix: Interactor | None = None, *,
                   theta_n: np.ndarray | None = None,
                   gammas: float | Sequence[float] | None = None) -> SDUParameters:
    """True parameters of the SDU design: ``Theta_i*`` (with ``U_s``), ``P* = S^-1``, ``D_s``.

    Parameters
    ----------
    plant : control.StateSpace
        Square, strictly proper, minimum-phase plant (continuous or discrete).
    interactor_matrix : Interactor, optional
        Default ``adaptctl.analysis.interactor(plant)``.
    theta_n : array_like (M, p), optional
        Per-channel actuator parameters ``theta*_Ni``; omit for the design without inverse.
    gammas : float or sequence, optional
        The ``gamma_i > 0`` of ``D_s`` (default 1).

    Returns
    -------
    SDUParameters

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> par = sdu_parameters(aircraft_lateral(outputs=("psi", "phi")))
    >>> bool(np.allclose(par.S @ par.Ds @ par.Us, par.Kp))
    True
    """
    plant = as_square_strictly_proper(plant)
    if theta_n is not None:
        theta_n = checked_array(theta_n, "theta_n", shape=(plant.noutputs, None))
    xi = interactor_matrix if interactor_matrix is not None else interactor(plant)
    K1, K2 = output_tracking_gains(plant, xi)
    S, Ds, Us = sdu(xi.Kp, gammas)
    M = xi.M
    p = 0 if theta_n is None else np.asarray(theta_n).shape[-1]
    st = RowStructure(M=M, n=plant.nstates, p=p, triangular=True)
    Theta = structured_parameters(st, Us, K1, K2, None if theta_n is None else
                                  np.asarray(theta_n, float).reshape(M, p))
    return SDUParameters(Theta=Theta, P=np.linalg.inv(S), S=S, Ds=Ds, Us=Us, K1=K1, K2=K2,
                         Kp=xi.Kp, structure=st)


def sdu_adaptive_controller(
    interactor_matrix: Interactor, n_states: int, signs: Sequence[float], *,
    gammas: float | Sequence[float] | None = None, n_params: int = 4, inverse: bool = True,
    initial: SDUParameters | None = None,
    theta_n0: Sequence[float] | np.ndarray | None = (1.0, 0.0, 1.0, 0.0),
    gamma_theta: float | Sequence = 1.0, gamma_P: float = 1.0,
    theta_n_bounds: tuple | None = None, common_filter: Sequence[float] | None = None,
    theta_bounds: tuple | None = None, P_bounds: tuple[float, float] | None = None,
    d0: Sequence[float] | None = None, name: str = "sdu_controller",
) -> control.NonlinearIOSystem:
    """SDU-based adaptive state-feedback output-tracking controller (eq. (94)).

    Parameters
    ----------
    interactor_matrix : analysis.Interactor
        Modified interactor (its ``dt`` selects continuous or discrete time).
    n_states : int
    signs : sequence of +1/-1
        ``sign(d*_i)`` (required).
    gammas : float or sequence, optional
        The ``gamma_i > 0`` of ``D_s`` (default 1; checked as by :func:`adaptctl.mrac.sdu`).
    n_params, inverse, theta_n0, theta_n_bounds
        As for :func:`adaptctl.mrac.ldu_adaptive_controller`.
    initial : SDUParameters, optional
        Initial estimates ``Theta`` and ``P`` (e.g. :func:`sdu_parameters` of a nominal model);
        default ``Theta = 0``, ``P = I``.
    gamma_theta, gamma_P : adaptation gains (0 freezes).
    common_filter : polynomial, optional
        Common ``f`` (default ``d_k (D + 1)^j`` of the row of largest degree; discrete time
        ``z^n``).
    theta_bounds : (lower, upper), optional
        Box of the whole concatenated ``Theta`` (overrides ``theta_n_bounds``).
    P_bounds : (lower, upper), optional
        Eigenvalue bounds ``0 < lower <= lambda(P) <= upper`` of the projection of ``P``
        (default: no projection of ``P``).
    d0 : ignored
        Accepted for symmetry with :func:`adaptctl.mrac.ldu_adaptive_controller` (the SDU law needs
        no bound on ``|d*_i|``: its gains are checked against the known ``gamma_i``).

    Returns
    -------
    control.NonlinearIOSystem
        Same signals as :func:`adaptctl.mrac.ldu_adaptive_controller`; states ``Theta[k]``,
        ``P[i,j]`` and filter states.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> c = sdu_adaptive_controller(interactor(aircraft_lateral()), 5, [1, 1])
    >>> c.output_labels[-2:]
    ['eps[0]', 'eps[1]']
    """
    xi = interactor_matrix
    M = xi.M
    sg = check_signs(signs, M)
    g = checked_gammas(gammas, M)
    Ds = sg * g
    if P_bounds is not None:
        P_bounds = eigenvalue_bounds("P_bounds", P_bounds)
    st = RowStructure(M=M, n=int(n_states), p=int(n_params) if inverse else 0, triangular=True)
    law = OutputTrackingLaw(
        xi, st, estimator="sdu", signs=sg,
        filters=None if common_filter is None else [common_filter], gamma_theta=gamma_theta,
        gamma_L=0.0, gamma_d=0.0, gamma_P=gamma_P,
        theta_bounds=_theta_box(st, theta_n_bounds, theta_bounds),
        d_bounds=ParameterBox.unbounded(M), Ds=Ds, P_bounds=P_bounds,
    )
    if law.discrete:
        g_max = max(max(float(np.max(gi)) * g[i] ** 2 for i, gi in enumerate(law.gT)), law.gP)
        if not 0 < g_max < 2:
            raise ValueError(f"discrete SDU gains must satisfy max(Gamma_i gamma_i^2, Gamma_P) "
                             f"< 2, got {g_max:.4g}")
    x0 = np.zeros(law.nstates)
    P0 = np.eye(M)
    if initial is not None:
        x0[:law.n_theta] = np.concatenate([np.asarray(t, float).ravel() for t in initial.Theta])
        P0 = np.asarray(initial.P, dtype=float)
    if not np.allclose(P0, P0.T):
        raise ValueError(f"initial P must be symmetric, got {P0.tolist()}")
    if P_bounds is not None:
        ev = np.linalg.eigvalsh(P0)
        if ev.min() < P_bounds[0] * (1 - 1e-12) or ev.max() > P_bounds[1] * (1 + 1e-12):
            raise ValueError(f"initial P has eigenvalues {ev.tolist()} outside P_bounds "
                             f"{list(P_bounds)}")
    x0[law.n_theta:law.n_est] = P0.ravel()
    if inverse and theta_n0 is not None:
        x0[st.theta_n_index()] = np.broadcast_to(np.asarray(theta_n0, float), (M, st.p)).ravel()
    law.tbox.check(x0[:law.n_theta], "initial Theta")
    return make_controller(law, x0, name)
