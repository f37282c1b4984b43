"""LDU-based adaptive actuator-nonlinearity compensation for MIMO output tracking.

Tao & Burkholder (2011), Section III, eqs. (54)-(93): plant ``D[x] = A x + B u``, ``u = N(v)``,
``y = C x`` with ``A, B, C`` **and** the parameters of ``N`` unknown; adaptive inverse
``v = NI(u_d)``; reference model ``y_m = W_m(D)[r]``, ``W_m = xi_m^-1`` (modified left
interactor); high-frequency gain ``K_p = L D* U`` (eq. (24)).  The controller is the structure
(66) (see :mod:`adaptctl.mrac.structure`) with the gradient laws of the LDU estimator (see
:mod:`adaptctl.mrac.output_tracking`), in continuous or discrete time.

What the controller must know (the paper's assumptions): the interactor ``xi_m`` (hence the
reference model), the signs of ``d*_i`` and, in discrete time, upper bounds ``d0_i >= |d*_i|``;
the plant must be minimum phase (checked by :func:`ldu_parameters` and
:func:`adaptctl.mrac.closed_loop`).
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np

from adaptctl.analysis import Interactor, interactor
from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.interactor import as_square_strictly_proper
from adaptctl.analysis.validation import checked_array
from adaptctl.mrac.decompositions import ldu
from adaptctl.mrac.design_checks import as_array, positive_rows
from adaptctl.mrac.least_squares import LeastSquares
from adaptctl.mrac.matching import output_tracking_gains
from adaptctl.mrac.normalisation import Normalisation
from adaptctl.mrac.output_tracking import OutputTrackingLaw, make_controller
from adaptctl.mrac.parameters import LDUParameters
from adaptctl.mrac.projection import ParameterBox
from adaptctl.mrac.structure import RowStructure, structured_parameters

__all__ = ["ldu_adaptive_controller", "ldu_parameters", "check_signs"]


def check_signs(signs, M: int) -> np.ndarray:
    """Validate the signs of ``d*_i`` (each +1 or -1).

    Examples
    --------
    >>> check_signs([1, -1], 2)
    array([ 1., -1.])
    """
    if signs is None:
        raise InvalidValueError(
            "the signs of d*_i (the diagonal of D* in K_p = L D* U) must be given: "
            "signs=[+1 or -1, ...]"
        )
    s = checked_array(signs, "signs").reshape(-1)
    if s.size != M or not np.all(np.isin(s, (-1.0, 1.0))):
        raise InvalidValueError(
            f"signs must be {M} entries each +1 or -1, got {np.asarray(signs).tolist()}"
        )
    return s


def ldu_parameters(
    plant: control.StateSpace,
    interactor_matrix: Interactor | None = None,
    *,
    theta_n: np.ndarray | None = None,
    triangular: bool = True,
) -> LDUParameters:
    """True controller parameters of the LDU design for a given plant and nonlinearity.

    Used to derive the ideal parameters for verification and, applied to a *nominal* model, to
    initialise the estimates.

    Parameters
    ----------
    plant : control.StateSpace
        Square, strictly proper, minimum-phase plant (continuous or discrete).
    interactor_matrix : Interactor, optional
        Default ``adaptctl.analysis.interactor(plant)``.
    theta_n : array_like (M, p), optional
        Per-channel actuator parameters ``theta*_Ni`` (e.g.
        ``adaptctl.blocks.DeadZone(...).theta``);
        omit for the design without inverse.
    triangular : bool, default True
        Include the ``Theta_0`` terms.

    Returns
    -------
    LDUParameters

    Raises
    ------
    ValueError
        Non-minimum-phase plant, zero leading minor of ``K_p``, bad shapes.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> par = ldu_parameters(aircraft_lateral(), theta_n=[[1, .02, 1, -.02]] * 2)
    >>> [t.size for t in par.Theta], bool(np.all(par.d > 0))
    ([16, 11], True)
    """
    plant = as_square_strictly_proper(plant)
    if theta_n is not None:
        theta_n = checked_array(theta_n, "theta_n", shape=(plant.noutputs, None))
    xi = interactor_matrix if interactor_matrix is not None else interactor(plant)
    K1, K2 = output_tracking_gains(plant, xi)
    L, D, U = ldu(xi.Kp)
    M, n = xi.M, plant.nstates
    p = 0 if theta_n is None else np.asarray(theta_n).shape[-1]
    st = RowStructure(M=M, n=n, p=p, triangular=triangular)
    Uuse = U if triangular else np.eye(M)
    Theta = structured_parameters(st, Uuse, K1, K2, None if theta_n is None else
                                  np.asarray(theta_n, dtype=float).reshape(M, p))
    Linv = np.linalg.inv(L)
    thetaL = [(Linv - np.eye(M))[i, :i].copy() for i in range(M)]
    return LDUParameters(Theta=Theta, d=np.diag(D).copy(), thetaL=thetaL, K1=K1, K2=K2, L=L,
                         D=D, U=U, Kp=xi.Kp, structure=st)


def _initial_state(law: OutputTrackingLaw, initial: LDUParameters | None, theta_n0,
                   signs) -> np.ndarray:
    s = law.s
    x0 = np.zeros(law.nstates)
    if initial is not None:
        Theta = initial.Theta
        if len(Theta) != s.M or any(np.size(t) != q for t, q in zip(Theta, s.sizes, strict=True)):
            raise ShapeError(f"initial.Theta must be {s.M} vectors of sizes {s.sizes}, got "
                             f"sizes {[int(np.size(t)) for t in Theta]}")
        x0[:law.n_theta] = np.concatenate([np.asarray(t, float).ravel() for t in Theta])
    if theta_n0 is not None and s.inverse:
        tn = np.asarray(theta_n0, dtype=float)
        tn = np.broadcast_to(tn, (s.M, s.p)) if tn.ndim == 1 else tn
        if tn.shape != (s.M, s.p):
            raise ShapeError(f"theta_n0 must have shape ({s.M}, {s.p}) or ({s.p},)")
        x0[s.theta_n_index()] = tn.ravel()
    if law.estimator == "ldu":
        d0 = signs.copy() if initial is None else np.asarray(initial.d, float)
        x0[law.n_theta:law.n_theta + s.M] = d0
        if initial is not None and law.nL:
            x0[law.plan.est_layout["thetaL"]] = np.concatenate(initial.thetaL)
        if law.ls is not None:
            x0[law.plan.est_layout["G"].start:law.n_est] = law.initial_gains()
    return x0


def ldu_adaptive_controller(
    interactor_matrix: Interactor,
    n_states: int,
    signs: Sequence[float],
    *,
    n_params: int = 4,
    inverse: bool = True,
    initial: LDUParameters | None = None,
    theta_n0: Sequence[float] | np.ndarray | None = (1.0, 0.0, 1.0, 0.0),
    gamma_theta: float | Sequence = 1.0,
    gamma_L: float = 1.0,
    gamma_d: float | Sequence[float] = 1.0,
    theta_n_bounds: tuple | None = None,
    d_bounds: tuple | None = None,
    d0: Sequence[float] | None = None,
    theta_bounds: tuple | None = None,
    filters: Sequence[Sequence[float]] | None = None,
    normalisation: Normalisation | None = None,
    least_squares: LeastSquares | None = None,
    name: str = "ldu_controller",
) -> control.NonlinearIOSystem:
    """LDU-based adaptive state-feedback output-tracking controller (eqs. (66), (75)-(93)).

    Parameters
    ----------
    interactor_matrix : analysis.Interactor
        Modified left interactor ``xi_m`` of the plant (defines ``W_m``, ``h_i``, ``H xi_m``).
        Its ``dt`` selects continuous or discrete time.
    n_states : int
        Dimension of the fed-back plant state ``x``.
    signs : sequence of +1/-1
        ``sign(d*_i)``; required (the paper's assumption).
    n_params : int, default 4
        Parameters per channel of the adaptive inverse (4 for a dead-zone).
    inverse : bool, default True
        With the adaptive inverse (inputs ``omegaN``, ``aN``; outputs ``thetaN``).  ``False``
        gives the same adaptive controller for ``v = u_d`` (basic design (b) of Section III).
    initial : LDUParameters, optional
        Initial estimates ``Theta``, ``d``, ``thetaL``, e.g. :func:`ldu_parameters` of a nominal
        model.  Default: all ``Theta_i = 0``,
        ``d_i = sign(d*_i)``, ``theta_L = 0``.
    theta_n0 : array_like, default (1, 0, 1, 0)
        Initial inverse estimates (per channel, or ``(M, p)``); overrides ``initial``'s.  The
        default is the dead-zone inverse of a dead-zone-free unit-slope actuator.
    gamma_theta, gamma_L, gamma_d : float or per-row sequences, default 1
        Adaptation gains ``Gamma_i`` (diagonal), ``Gamma_L``, ``gamma_i``; 0 freezes.
    theta_n_bounds : (lower, upper), optional
        Box for each channel's ``theta_Ni`` (length-``p`` arrays).  Default for ``p = 4``
        (dead-zone): slopes ``>= 0.05``, ``m b_r >= 0``, ``m b_l <= 0``.
    d_bounds : (lower, upper), optional
        Box for the ``d_i``; default keeps each ``d_i`` on its known sign side (``|d_i| >= 1e-6``).
    d0 : float or sequence of float, optional
        Discrete time: known bounds ``|d*_i| <= d0_i`` (each finite and positive; one number
        for all rows or one per row); required there to check ``0 < gamma_theta < 2 / d0_i``.
    theta_bounds : (lower, upper), optional
        Box of the whole concatenated ``Theta`` (arrays of its total length, inverse parameters
        included); overrides ``theta_n_bounds``.  Default: only the inverse parameters bounded.
    filters : list of polynomials, optional
        ``f_i`` (monic, stable, degree >= largest row degree of ``xi_m`` in rows ``1..i``);
        default ``d_i (D + 1)^k`` (continuous), ``D^(n_i)`` (discrete).
    normalisation : mrac.Normalisation, optional
        Weights, constants and form of ``m^2`` (:mod:`adaptctl.mrac.normalisation`); default the
        paper's eq. (88).
    least_squares : mrac.LeastSquares, optional
        Discrete time, per-row ``normalisation`` with zero ``zeta`` weights: the rows of
        ``Theta`` adapt by normalised least squares (:mod:`adaptctl.mrac.least_squares`) from
        ``G_i(0) = diag(Gamma_i)``; admissible when ``d0_i < 2 w^G_i``.
    name : str

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``e[i]``, ``x[j]``, ``r[i]`` (+ ``omegaN[k]``, ``aN[i]``); outputs ``ud[i]``
        (+ ``thetaN[k]``), ``eps[i]``; states ``Theta[k]``, ``d[i]``, ``thetaL[k]`` and the
        filter states.  ``sys.x0`` holds the initial state, ``sys.law`` the law object
        (signals, Lyapunov function).

    Raises
    ------
    ValueError
        Missing/invalid signs, unstable or too-low-degree filters, negative gains, discrete gains
        outside ``0 < gamma_L < 2``, ``0 < gamma_d < 2``, ``0 < gamma_theta < 2/d0_i`` (with a
        weighted ``normalisation``: ``gamma_L < 2 w^eta``, ``gamma_i < 2 w^chi_i``,
        ``Gamma_ik < 2 w_k / d0_i``).

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> from adaptctl.analysis import interactor
    >>> ctrl = ldu_adaptive_controller(interactor(aircraft_lateral()), 5, signs=[1, 1])
    >>> ctrl.ninputs, ctrl.noutputs, ctrl.output_labels[:2]
    (19, 12, ['ud[0]', 'ud[1]'])
    """
    xi = interactor_matrix
    M = xi.M
    sg = check_signs(signs, M)
    if int(n_states) != n_states or n_states < 0:
        raise InvalidValueError(f"n_states must be a non-negative integer, got {n_states}")
    p = int(n_params) if inverse else 0
    st = RowStructure(M=M, n=int(n_states), p=p, triangular=True)
    tbox = _theta_box(st, theta_n_bounds, theta_bounds)
    if d_bounds is None:
        lo = np.where(sg > 0, 1e-6, -np.inf)
        hi = np.where(sg > 0, np.inf, -1e-6)
        dbox = ParameterBox(lo, hi, M)
    else:
        dbox = ParameterBox(d_bounds[0], d_bounds[1], M)
    law = OutputTrackingLaw(
        xi, st, estimator="ldu", signs=sg, filters=filters, gamma_theta=gamma_theta,
        gamma_L=gamma_L, gamma_d=gamma_d, gamma_P=0.0, theta_bounds=tbox, d_bounds=dbox, Ds=None,
        normalisation=normalisation, least_squares=least_squares,
    )
    if law.discrete:
        _check_discrete_gains(law, d0)
    x0 = _initial_state(law, initial, theta_n0, sg)
    tbox.check(x0[:law.n_theta], "initial Theta")
    dbox.check(x0[law.n_theta:law.n_theta + M], "initial d")
    return make_controller(law, x0, name)


def _theta_box(st: RowStructure, theta_n_bounds, theta_bounds=None) -> ParameterBox:
    if theta_bounds is not None:
        return ParameterBox(theta_bounds[0], theta_bounds[1], st.total)
    lower = np.full(st.total, -np.inf)
    upper = np.full(st.total, np.inf)
    if st.inverse:
        if theta_n_bounds is None:
            if st.p == 4:
                lo = np.array([0.05, 0.0, 0.05, -np.inf])
                hi = np.array([np.inf, np.inf, np.inf, 0.0])
            else:
                lo, hi = np.full(st.p, -np.inf), np.full(st.p, np.inf)
        else:
            lo = np.broadcast_to(np.asarray(theta_n_bounds[0], float), (st.p,))
            hi = np.broadcast_to(np.asarray(theta_n_bounds[1], float), (st.p,))
        idx = st.theta_n_index().reshape(st.M, st.p)
        for i in range(st.M):
            lower[idx[i]] = lo
            upper[idx[i]] = hi
    return ParameterBox(lower, upper, st.total)


def _check_discrete_gains(law: OutputTrackingLaw, d0) -> None:
    """The discrete-time admissibility of the gains (:mod:`adaptctl.mrac.normalisation`)."""
    M = law.M
    if d0 is None:
        raise InvalidValueError("discrete-time design needs d0 (known bounds |d*_i| <= d0_i)")
    d0 = as_array("d0", positive_rows("d0", d0), (M,))
    nz = law.normalisation
    w_eta = nz.eta.min() if nz.eta.size else 1.0
    if law.gL < 0 or (law.gL > 0 and law.gL >= 2 * w_eta):
        raise InvalidValueError(
            f"discrete gamma_L must satisfy 0 < gamma_L < 2 w_eta = {2 * w_eta:.4g} (the "
            f"normalisation weight of etabar), got {law.gL}")
    if np.any((law.gd > 0) & (law.gd >= 2 * nz.chi)):
        raise InvalidValueError(
            f"discrete gamma_d must satisfy 0 < gamma_d < 2 w_chi = {(2 * nz.chi).tolist()} (the "
            f"normalisation weights of chi), got {law.gd.tolist()}")
    if law.ls is not None:
        bad = np.flatnonzero(d0 >= 2 * law.ls.weight)
        if bad.size:
            i = int(bad[0])
            raise InvalidValueError(
                f"least-squares row {i} needs d0_i < 2 w^G_i (w^G_i the weight of zeta^T G "
                f"zeta in m_i^2), got d0_{i} = {d0[i]:.4g} against 2 w^G_{i} = "
                f"{2 * law.ls.weight[i]:.4g}")
        return
    wz = np.split(nz.zeta, np.cumsum(law.s.sizes)[:-1])
    for i in range(M):
        bad = (law.gT[i] > 0) & (law.gT[i] * d0[i] >= 2 * wz[i])
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            raise InvalidValueError(
                f"discrete gamma_theta of row {i} must satisfy 0 < Gamma_ik < 2 w_k/d0_i "
                f"(w_k the normalisation weight of zeta_k; the paper's 2/d0_i = "
                f"{2 / d0[i]:.4g} with unit weights), got Gamma_i{k} = {law.gT[i][k]:.4g} "
                f"against 2 w_k/d0_i = {2 * wz[i][k] / d0[i]:.4g}"
            )
