"""Output-tracking MRAC designed from a nominal model only (Tao & Burkholder (2011), Section III).

:func:`design_mrac` builds the whole adaptive design -- reference model, adaptive LDU or SDU
controller (eqs. (66), (75)-(94)), adaptive actuator inverse (eqs. (7)-(9)), adaptation gains,
filters and projection bounds (eqs. (85)-(91)) -- from a *nominal* model ``(A_0, B_0, C_0)`` and
the form of the actuator nonlinearity.  The true plant is not an argument: it enters only in
:meth:`MRACDesign.closed_loop`, which checks the paper's structural assumptions (same interactor
degrees, same signs of ``d*_i``, minimum phase) and refuses a plant that violates them.

What the design takes from the nominal model (the designer's knowledge)
    The modified left interactor ``xi_m`` (degrees, structure) and so ``W_m = xi_m^-1``; the
    signs of ``d*_i`` of ``K_p = L D* U``; the initial estimates (the nominal matching
    parameters of eq. (57) and the nominal inverse parameters); the scales that set the default
    gains and bounds below.

Defaults (continuous time; ``D`` is ``s``)
    * ``a = 0.4 rho(A_0)`` (``rho`` the spectral radius; 1 when ``rho = 0``): the reference model
      ``W_m = diag(1/(s + a)^l_i)`` is somewhat slower than the fastest open-loop mode.
    * Estimator filters ``h_i = 1/(s + 10 a)^n_i`` (``n_i`` the largest row degree of ``xi_m``
      in rows ``1..i``): fast against ``W_m`` so the filtered regressor of an inverse branch
      forgets the other branch quickly.
    * Scales at the reference bandwidth ``s_a = j a``: ``y_s`` = ``signal_scale`` (expected
      output amplitude, default 1 in the model's units), ``u_s = y_s sigma_max(G_0(s_a)^-1)``
      (actuator commands), ``x_s = y_s ||(s_a I - A_0 - B_0 K_1^T)^-1 B_0 K_2 xi_m(s_a)||_F``
      (states of the matched loop), ``h_s = max_i |h_i(s_a)|``, ``m_s^2 = 1 + h_s^2 (x_s^2 +
      u_s^2)`` (the normalisation ``m^2`` of eq. (88)).
    * Adaptation gains: diagonal ``Gamma_i`` per row, entry ``k`` of ``Theta_i`` getting
      ``Gamma_ik = kappa m_s^2 / (|d_0,i| h_s^2 sigma_k^2)``, where ``sigma_k`` is the expected
      amplitude of regressor entry ``k`` (states: the matched-loop state amplitudes; ``r``:
      ``|xi_m(s_a)| y_s``; inverse slopes and later-row ``u_d``, ``a_j``: ``0.7 u_s,j`` /
      ``u_s,j`` with ``u_s,j`` the command amplitude of channel ``j``; branch indicators:
      ``0.7``; the hysteresis inner-segment entry ``v - v_r``: ``0.07 u_s,j``, since it is
      non-zero only inside the band).  Each entry then converges at about the rate ``kappa``
      whatever the units: ``kappa = kappa_N = 6 a`` on the inverse parameters
      (``gains["inverse_rate"]``) and ``kappa = kappa_theta = a`` on all others
      (``gains["theta_rate"]``); the inverse learns faster than the controller, so the controller
      does not absorb the actuator error.  ``gamma_L = gamma_d = 1`` (LDU), ``Gamma_P = 1`` (SDU).
      The SDU design uses ``|d_0,i|`` of the nominal ``D*`` as its ``gamma_i`` (``D_s``).
    * Bounds (the projection of eqs. (85)-(91)): each controller parameter within
      ``2 |Theta_0,k| + 0.2 max_j |Theta_0,ij|`` of its nominal value ``Theta_0,k`` (row ``i``);
      ``d_i`` of the nominal sign with ``|d_i|`` in ``[|d_0,i|/3, 3 |d_0,i|]``; ``theta_L``
      within ``2 |theta_L0| + 1``; inverse slopes in ``[m_0/2, 2 m_0]``, break-point products
      ``m b`` (``m c``) on their sign side and at most ``B = max(4 |m_0 b_0|, u_s/2)``; the
      hysteresis inner slope ``m_t`` in ``[0.05 m_0, m_0/2]``: ``m_0/2`` is the smallest
      admissible outer slope, so every point of the box has ``m_t < m`` (a nominal ``m_t0``
      outside widens the interval to it); SDU: the eigenvalues of ``P`` in
      ``[1/(3 lambda_max(S_0)), 3/lambda_min(S_0)]``.

Discrete time (``D`` the advance operator, dt from the nominal model)
    ``a`` is the continuous-time equivalent (``0.4 rho(log(eig(A_0)))/dt``) and ``xi_m`` has
    ``d_i(z) = (z - p)^l_i``, ``p = exp(-a dt)``; filters ``f_i = z^n_i``, ``s_a = exp(j a dt)``,
    ``h_s = 1``; ``d0_i = 2 |d_0,i|`` are the known bounds on ``|d*_i|``.

    *LDU*: each row is normalised by its own ``m_i^2`` (:mod:`adaptctl.mrac.normalisation`) and
    adapts by normalised least squares (:mod:`adaptctl.mrac.least_squares`; ``gains["adaptation"] =
    "least_squares"``).  The gains ``Gamma_ik`` are those above times ``dt`` (with
    ``kappa_theta = a/3``, see below); they are the initial gain matrices ``G_i(0) =
    diag(Gamma_i)``.  The weights are ``w^G_i = d0_i / g``, ``w^chi_i = gamma_i / g``, ``w^eta
    = Gamma_L / g``, so every normalised step is ``g = gains["step"] = 1.5`` (admissible:
    below 2); the information rate is ``lambda_i = gains["information_rate"] w^G_i`` with
    ``information_rate = 1/3``, up to the information ``gains["information_cap"] = 3e4``.  The
    constant ``c_i = gains["m2_floor"] = 0.002`` times the row's weighted sum at the expected
    signal amplitudes keeps ``m_i^2 > 0`` and, once ``G_i`` has shrunk, sets the noise level
    of the least-squares fit.  Why least squares: the gradient law (86) moves each entry along
    its own filtered regressor, and the entries of a row are strongly correlated in a loop
    driven by a few sinusoids; on the 747 at ``dt = 0.5`` s the controller parameter error
    creeps from 0.107 to 0.094 in 1200 samples and the tracking error stays at a few 1e-4 rad
    (``gains["adaptation"] = "gradient"`` keeps that law, with the weights ``w_k = d0_i
    Gamma_ik / g`` and ``m2_floor = 0.02``).  With the paper's common ``m^2 = 1 + ...`` and
    gains capped below ``2/d0_i``, the increments of a loop whose signals are a few hundredths
    (rad) are ``10^-3`` of the admissible step and the estimates do not move at all.  The
    controller share ``kappa_theta = a/3`` (18 times smaller per entry than the inverse's
    ``6 a``) was chosen with the gradient law, where a rate ratio of 2 let the controller absorb
    the actuator error; ``gamma_L = gamma_d = 0.6``.

    *SDU*: the paper's common ``m^2`` with the gains above times ``dt`` capped at
    ``gains["theta_cap"]`` (inverse entries ``gains["inverse_cap"]``, default 0.5) of the
    admissible ``2/gamma_i^2``; ``Gamma_P = 0.5`` (admissible: below 2).

Every default can be overridden through ``gains`` and ``bounds``; :attr:`MRACDesign.gains` and
:attr:`MRACDesign.bounds` report the values in use.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis import Interactor, interactor
from adaptctl.analysis.errors import (
    AdaptctlError,
    DesignAssumptionError,
    InvalidValueError,
    NonMinimumPhaseError,
    ShapeError,
    ZeroMinorError,
)
from adaptctl.analysis.interactor import as_square_strictly_proper
from adaptctl.analysis.validation import checked_scalar, checked_vector
from adaptctl.blocks import (
    adaptive_backlash_inverse,
    adaptive_deadzone_inverse,
    adaptive_hysteresis_inverse,
    backlash_inverse,
    deadzone_inverse,
    hysteresis_inverse,
)
from adaptctl.mrac.basic import nominal_controller
from adaptctl.mrac.closed_loop import closed_loop as _closed_loop
from adaptctl.mrac.decompositions import ldu
from adaptctl.mrac.ldu_design import ldu_adaptive_controller, ldu_parameters
from adaptctl.mrac.least_squares import LeastSquares
from adaptctl.mrac.matching import unstable_zeros
from adaptctl.mrac.normalisation import Normalisation, eta_size
from adaptctl.mrac.parameters import LDUParameters, SDUParameters
from adaptctl.mrac.sdu_design import sdu_adaptive_controller, sdu_parameters

__all__ = ["MRACDesign", "DesignAssumptionError", "design_mrac", "NONLINEARITIES",
           "choose_output_order"]

#: Parameters per channel and the identity-like nominal inverse of each nonlinearity form.
NONLINEARITIES: dict[str, tuple[int, tuple[float, ...]]] = {
    "deadzone": (4, (1.0, 0.0, 1.0, 0.0)),       # [m_r, m_r b_r, m_l, m_l b_l]
    "backlash": (3, (1.0, 0.0, 0.0)),            # [m, m c_r, m c_l]
    "hysteresis": (4, (1.0, 0.0, 0.0, 0.5)),     # [m, m c_r, m c_l, m_t]
}
KAPPA_N = 6.0        # inverse adaptation rate / a
KAPPA_THETA = 1.0    # controller adaptation rate / a
KAPPA_THETA_DISCRETE = 1.0 / 3.0   # discrete LDU: controller share of the normalised step / a
A_FRACTION = 0.4     # a = A_FRACTION * spectral radius of A_0
FILTER_FACTOR = 10.0
D_RANGE = 3.0        # |d_i| in [|d_0i| / D_RANGE, D_RANGE |d_0i|]
D0_FACTOR = 2.0      # discrete: d0_i = D0_FACTOR |d_0i|
DISCRETE_CAP_INVERSE = 0.5   # discrete: inverse gains <= 0.5 * admissible bound
DISCRETE_CAP_THETA = 0.5     # discrete: controller gains <= 0.5 * admissible bound
DISCRETE_GAMMA_DL = 0.6      # discrete gamma_d, gamma_L: 3x either way stays below 2
DISCRETE_STEP = 1.5          # discrete LDU: normalised step g = d0_i Gamma_ik / w_k (< 2)
DISCRETE_M2_FLOOR = 0.02     # discrete LDU: c_i = floor * expected weighted sum of row i
LS_M2_FLOOR = 0.002          # discrete LDU least squares: the m2_floor default
INFORMATION_RATE = 1.0 / 3.0  # discrete LDU least squares: lambda_i = rate * d0_i / g
INFORMATION_CAP = 3e4        # discrete LDU least squares: bound of the information tau_i
GAIN_KEYS = ("inverse_rate", "theta_rate", "Gamma", "d", "L", "P", "filter_pole",
             "inverse_cap", "theta_cap", "step", "m2_floor", "adaptation", "information_rate",
             "information_cap")
BOUND_KEYS = ("inverse", "theta", "d", "thetaL", "P", "d0")


@dataclass(frozen=True)
class MRACDesign:
    """An output-tracking MRAC design built from a nominal model by :func:`design_mrac`.

    Attributes
    ----------
    method : {"ldu", "sdu"}
    nonlinearity : str or None
        Form of the actuator nonlinearity compensated by the adaptive inverse.
    adaptive : bool
        False for the fixed nominal design (nominal matching gains, fixed nominal inverse).
    nominal : control.StateSpace
        The nominal model with its outputs in the design's order.
    output_order : tuple of int
        Indices of the nominal model's outputs in the order the design uses (``y[i]`` of the
        loop is nominal output ``output_order[i]``).
    output_names : tuple of str
    interactor : analysis.Interactor
        Modified left interactor ``xi_m`` of the nominal model.
    reference_model : control.StateSpace
        ``W_m = xi_m^-1`` (inputs ``r[i]``, outputs ``y_m[i]``).
    controller : control.InputOutputSystem
        The adaptive controller (or the fixed nominal matching controller).
    inverse : control.InputOutputSystem or None
        Adaptive (or fixed nominal) inverse of the actuator nonlinearity.
    signs : ndarray
        ``sign(d*_i)`` assumed for the true plant.
    initial : dict
        ``matching``: :class:`LDUParameters` / :class:`SDUParameters` of the nominal model (with
        the nominal inverse parameters in ``Theta``); ``inverse``: nominal ``theta_N`` (M, p)
        or None.
    a : float
        Reference-model shift (continuous-time equivalent).
    gains, bounds : dict
        The gains, filters and projection bounds in use (see the module docstring).
    scales : dict
        ``y``, ``u``, ``x``, ``h``, ``m2``: the signal scales the defaults were chosen from.
    order_scores : dict
        With ``output_order="auto"``: the score ``min|d_i| / ||K_p||`` of each permutation.
    """

    method: str
    nonlinearity: str | None
    adaptive: bool
    nominal: control.StateSpace
    output_order: tuple[int, ...]
    output_names: tuple[str, ...]
    interactor: Interactor
    reference_model: control.StateSpace
    controller: control.InputOutputSystem
    inverse: control.InputOutputSystem | None
    signs: np.ndarray
    initial: dict
    a: float
    gains: dict
    bounds: dict
    scales: dict
    order_scores: dict = field(default_factory=dict)

    @property
    def dt(self):
        """Sampling time of the design (0 for continuous time)."""
        return self.nominal.dt

    def check_plant(self, plant: control.StateSpace) -> control.StateSpace:
        """Validate a true plant against the design's assumptions; return it in output order.

        Raises
        ------
        DesignAssumptionError
            Different state or channel dimensions, sampling time, interactor degrees or
            structure, or signs of ``d*_i``.
        adaptctl.analysis.errors.NonMinimumPhaseError
            Unstable transmission zeros.
        """
        if not isinstance(plant, control.StateSpace):
            raise DesignAssumptionError(f"the true plant must be a control.StateSpace, got "
                                        f"{type(plant).__name__}")
        P0 = self.nominal
        if plant.nstates != P0.nstates or plant.ninputs != P0.ninputs \
                or plant.noutputs != P0.noutputs:
            raise DesignAssumptionError(
                f"the true plant has (states, inputs, outputs) = ({plant.nstates}, "
                f"{plant.ninputs}, {plant.noutputs}); the design assumes ({P0.nstates}, "
                f"{P0.ninputs}, {P0.noutputs})")
        if bool(control.isdtime(plant, strict=True)) != bool(self.dt) or (
                self.dt and not np.isclose(plant.dt, self.dt)):
            raise DesignAssumptionError(f"the true plant has dt = {plant.dt!r}, the design "
                                        f"dt = {self.dt!r}")
        names = list(plant.output_labels)
        if set(self.output_names) <= set(names) and len(set(names)) == len(names):
            rows = [names.index(n) for n in self.output_names]
        else:
            rows = list(self.output_order)
        true = control.ss(plant.A, plant.B, np.asarray(plant.C)[rows], np.asarray(plant.D)[rows],
                          dt=plant.dt, name=plant.name, states=list(plant.state_labels),
                          inputs=list(plant.input_labels), outputs=[names[i] for i in rows])
        as_square_strictly_proper(true)
        bad = unstable_zeros(true)
        if bad.size:
            raise NonMinimumPhaseError(
                f"the true plant is not minimum phase: transmission zeros {bad.tolist()}; "
                "the MRAC design would cancel them")
        xi = self._true_interactor(true)
        if list(xi.degrees) != list(self.interactor.degrees):
            raise DesignAssumptionError(
                f"the true plant's interactor degrees {list(xi.degrees)} differ from the "
                f"design's {list(self.interactor.degrees)} (xi_m must be the true plant's)")
        if not _same_structure(xi, self.interactor):
            raise DesignAssumptionError(
                "the true plant's modified interactor xi_m differs from the design's (a "
                "non-diagonal interactor must be known exactly)")
        try:
            d = np.diag(ldu(xi.Kp)[1])
        except ZeroMinorError as exc:
            raise DesignAssumptionError(f"the true plant's K_p has no LDU decomposition: "
                                        f"{exc}") from exc
        if not np.array_equal(np.sign(d), self.signs):
            raise DesignAssumptionError(
                f"the true plant's signs of d*_i {np.sign(d).tolist()} differ from the "
                f"design's {self.signs.tolist()} (d* = {d.tolist()})")
        return true

    def _true_interactor(self, true: control.StateSpace) -> Interactor:
        return interactor(true, a=self.interactor.a.tolist())

    def closed_loop(self, plant: control.StateSpace,
                    nonlinearity_block: control.InputOutputSystem | None = None, *,
                    name: str = "mrac_loop") -> control.InterconnectedSystem:
        """The design in closed loop with a true plant (and its actuator nonlinearity).

        Parameters
        ----------
        plant : control.StateSpace
            True plant with the nominal model's states, inputs and outputs (outputs are taken
            by name in the design's order when the names match, else by index).
        nonlinearity_block : control.InputOutputSystem, optional
            The true actuator (inputs ``v[i]``, outputs ``u[i]``), e.g.
            :func:`adaptctl.blocks.deadzone`; default none (``u = v``).
        name : str

        Returns
        -------
        control.InterconnectedSystem
            :func:`adaptctl.mrac.closed_loop` of plant, controller, reference model, nonlinearity
            and inverse: inputs ``r[i]``, ``w[i]``; outputs ``y``, ``y_m``, ``e``, ``v``, ``u``,
            ``ud`` (+ ``thetaN``, ``eps``).

        Raises
        ------
        DesignAssumptionError, adaptctl.analysis.errors.NonMinimumPhaseError
            See :meth:`check_plant`.
        """
        true = self.check_plant(plant)
        if nonlinearity_block is not None and not isinstance(nonlinearity_block,
                                                             control.InputOutputSystem):
            raise InvalidValueError("nonlinearity_block must be a python-control system, got "
                                    f"{type(nonlinearity_block).__name__}")
        if nonlinearity_block is not None and (nonlinearity_block.ninputs != true.ninputs
                                               or nonlinearity_block.noutputs != true.ninputs):
            raise DesignAssumptionError(
                f"the nonlinearity block must have {true.ninputs} inputs and outputs, got "
                f"{nonlinearity_block.ninputs} and {nonlinearity_block.noutputs}")
        return _closed_loop(true, self.controller, self.reference_model,
                            nonlinearity=nonlinearity_block, inverse=self.inverse, name=name)

    def true_parameters(self, plant: control.StateSpace,
                        theta_n: np.ndarray | None = None) -> LDUParameters | SDUParameters:
        """Matching parameters ``Theta*`` of a true plant in the design's parametrisation.

        For verification only (the design never uses them): ``theta_n`` are the true actuator
        parameters (M, p) when the design has an inverse.
        """
        true = self.check_plant(plant)
        xi = self._true_interactor(true)
        tn = None
        if self.nonlinearity is not None:
            if theta_n is None:
                raise AdaptctlError("true_parameters of a design with an inverse needs the "
                                    "true actuator parameters theta_n")
            tn = np.asarray(theta_n, dtype=float).reshape(true.ninputs, -1)
        if self.method == "sdu":
            return sdu_parameters(true, xi, theta_n=tn, gammas=self.gains["sdu_gammas"])
        return ldu_parameters(true, xi, theta_n=tn)

    def estimates(self, states: np.ndarray, state_labels: Sequence[str]) -> np.ndarray:
        """The controller's ``Theta`` estimates along loop states (rows ``Theta[k]``)."""
        prefix = f"{self.controller.name}_Theta["
        idx = [i for i, s in enumerate(state_labels) if s.startswith(prefix)]
        return np.asarray(states)[idx]

    def summary(self) -> dict[str, Any]:
        """A JSON-ready description: interactor, ``W_m``, signs, gains, bounds, scales."""
        xi = self.interactor
        return {
            "method": self.method, "nonlinearity": self.nonlinearity, "adaptive": self.adaptive,
            "dt": float(self.dt or 0.0), "outputs": list(self.output_names),
            "output_order": list(self.output_order),
            "order_scores": {",".join(k): v for k, v in self.order_scores.items()},
            "interactor_degrees": [int(k) for k in xi.degrees], "diagonal": xi.is_diagonal,
            "a": self.a, "Kp": np.asarray(xi.Kp).tolist(),
            "W_m": [[_poly_string(xi.diagonal_polynomial(i), bool(self.dt))]
                    for i in range(xi.M)] if xi.is_diagonal else "non-diagonal",
            "signs": self.signs.tolist(), "gains": _jsonable(self.gains),
            "bounds": _jsonable(self.bounds), "scales": _jsonable(self.scales),
        }


def _poly_string(c: np.ndarray, discrete: bool) -> str:
    return f"1/({np.poly1d(c)})".replace("x", "z" if discrete else "s").replace("\n", " ")


def _jsonable(obj):
    if isinstance(obj, Mapping):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.floating | np.integer):
        return obj.item()
    return obj


def _same_structure(xi: Interactor, ref: Interactor) -> bool:
    if xi.is_diagonal and ref.is_diagonal:
        return True
    a, b = xi.matrix_coefficients(), ref.matrix_coefficients()
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=1e-6, atol=1e-9))


def _permuted(plant: control.StateSpace, order: Sequence[int]) -> control.StateSpace:
    names = list(plant.output_labels)
    rows = list(order)
    return control.ss(plant.A, plant.B, np.asarray(plant.C)[rows], np.asarray(plant.D)[rows],
                      dt=plant.dt, name=plant.name, states=list(plant.state_labels),
                      inputs=list(plant.input_labels), outputs=[names[i] for i in rows])


def _default_a(plant: control.StateSpace) -> float:
    eig = np.linalg.eigvals(np.asarray(plant.A, dtype=float))
    if plant.dt:
        eig = np.log(eig[np.abs(eig) > 0].astype(complex)) / plant.dt
    rho = float(np.max(np.abs(eig))) if eig.size else 0.0
    return A_FRACTION * rho if rho > 1e-9 else 1.0


def _interactor_for(plant: control.StateSpace, a: float) -> Interactor:
    if plant.dt:
        return interactor(plant, a=-float(np.exp(-a * plant.dt)))
    return interactor(plant, a=a)


def choose_output_order(nominal: control.StateSpace, a: float | None = None
                        ) -> tuple[tuple[int, ...], dict[tuple[str, ...], float]]:
    """Output permutation whose LDU factor ``D*`` has the largest ``min_i |d*_i| / ||K_p||``.

    Row ``i`` of the LDU error model (eqs. (75)-(83)) excites the parameters of the channels
    ``j >= i`` only through ``d*_i``; a tiny ``|d*_i|`` makes row ``i``'s estimator blind, so
    the nonlinearity of the channel it pairs with is not learned.  With the 747, ``[phi, psi]``
    gives ``d*_1 = 0.041`` (the rudder barely rolls the aircraft) and leaves the rudder
    dead-zone unlearned; ``[psi, phi]`` gives ``|d*| = (0.151, 0.238)``.

    Returns
    -------
    order : tuple of int
    scores : dict
        Score of every admissible permutation (keyed by output names); permutations with a
        zero leading minor are left out.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> order, scores = choose_output_order(aircraft_lateral(outputs=("phi", "psi")), a=0.5)
    >>> order, {k: round(v, 3) for k, v in scores.items()}
    ((1, 0), {('phi', 'psi'): 0.175, ('psi', 'phi'): 0.644})
    """
    nominal = as_square_strictly_proper(nominal)
    a = _default_a(nominal) if a is None else float(a)
    names = list(nominal.output_labels)
    best, best_score, scores = None, -np.inf, {}
    for perm in itertools.permutations(range(nominal.noutputs)):
        try:
            xi = _interactor_for(_permuted(nominal, perm), a)
            d = np.diag(ldu(xi.Kp)[1])
        except (ValueError, np.linalg.LinAlgError):
            continue
        score = float(np.min(np.abs(d)) / np.linalg.norm(xi.Kp, 2))
        scores[tuple(names[i] for i in perm)] = score
        if score > best_score * (1 + 1e-12):
            best, best_score = perm, score
    if best is None:
        raise ZeroMinorError("no output order gives K_p an LDU decomposition (a leading "
                             "principal minor is zero for every permutation)")
    return tuple(best), scores


def _check_choice(value, name: str, allowed: Sequence) -> None:
    if value not in allowed:
        raise AdaptctlError(f"{name} must be one of {list(allowed)}, got {value!r}")


def _scales(P: control.StateSpace, xi: Interactor, par, a: float, filters, signal_scale):
    dt = P.dt
    sa = np.exp(1j * a * dt) if dt else 1j * a
    G = np.asarray(P(sa), dtype=complex).reshape(P.noutputs, P.ninputs)
    u_s = signal_scale * float(np.linalg.svd(np.linalg.inv(G), compute_uv=False)[0])
    Ac = np.asarray(P.A) + np.asarray(P.B) @ par.K1.T
    X = np.linalg.solve(sa * np.eye(P.nstates) - Ac, np.asarray(P.B) @ par.K2 @ xi(sa))
    x_s = signal_scale * float(np.linalg.norm(X))
    h_s = 1.0 if dt else max(1.0 / abs(np.polyval(f, sa)) for f in filters)
    m2 = 1.0 + h_s**2 * (x_s**2 + u_s**2)
    Xi = np.asarray(xi(sa), dtype=complex)
    return dict(y=float(signal_scale), u=u_s, x=x_s, h=h_s, m2=m2,
                u_channels=signal_scale * np.linalg.norm(np.linalg.inv(G), axis=1),
                x_states=signal_scale * np.linalg.norm(X, axis=1),
                r_channels=signal_scale * np.linalg.norm(Xi, axis=1))


ACTIVITY = 0.7   # a branch indicator is on about half the time: RMS ~ 0.7
#: The hysteresis inverse's inner-segment entry ``chi_t (v - v_r)`` is zero on the outer lines
#: and, inside the band, at most the band's width: RMS about ``INNER_ACTIVITY u_j`` (on the
#: 747 scenario 0.02 and 0.08 rad against commands of 0.12 and 0.10 rad RMS).
INNER_ACTIVITY = 0.07
#: Expected amplitude of each inverse regressor entry of a channel: ``factor u_j`` (entries
#: proportional to the command ``v``) or ``factor`` (branch indicators), as ``(factor, uses
#: u_j)``; the entries are those of the anchored regressors of :mod:`adaptctl.blocks`.
_OMEGA_SCALES = {
    "deadzone": ((ACTIVITY, True), (ACTIVITY, False), (ACTIVITY, True), (ACTIVITY, False)),
    "backlash": ((ACTIVITY, True), (ACTIVITY, False), (ACTIVITY, False)),
    "hysteresis": ((ACTIVITY, True), (ACTIVITY, False), (ACTIVITY, False),
                   (INNER_ACTIVITY, True)),
}


def _regressor_scales(st, kind, sc) -> np.ndarray:
    """Expected amplitude of every entry of the concatenated regressor ``omega``."""
    Wo, Wa, Wx, Wr, Wu = st.regressor_maps()
    u = sc["u_channels"]
    parts = np.abs(Wx) @ sc["x_states"] + np.abs(Wr) @ sc["r_channels"] + np.abs(Wu) @ u
    if kind:
        s_om = np.array([f * uj if by_u else f for uj in u for f, by_u in _OMEGA_SCALES[kind]])
        parts = parts + np.abs(Wo) @ s_om + np.abs(Wa) @ u
    return np.maximum(parts, 1e-12)


def _inverse_box(kind: str, theta0: np.ndarray, u_s: float):
    """Default (lower, upper) of each channel's inverse parameters, shape (M, p) each."""
    M, p = theta0.shape
    lo, hi = np.empty((M, p)), np.empty((M, p))
    for i in range(M):
        t = theta0[i]
        if kind == "deadzone":
            B = max(4 * abs(t[1]), 4 * abs(t[3]), u_s / 2)
            lo[i] = [t[0] / 2, 0.0, t[2] / 2, -B]
            hi[i] = [2 * t[0], B, 2 * t[2], 0.0]
        elif kind == "backlash":
            B = max(4 * abs(t[1]), 4 * abs(t[2]), u_s / 2)
            lo[i] = [t[0] / 2, 0.0, -B]
            hi[i] = [2 * t[0], B, 0.0]
        else:
            B = max(4 * abs(t[1]), 4 * abs(t[2]), u_s / 2)
            # inner slope below the smallest admissible outer slope: every point of the box
            # is a hysteresis (m_t < m), and the estimate cannot turn the inner segment into
            # a line steeper than the outer ones
            lo[i] = [t[0] / 2, 0.0, -B, min(0.05 * t[0], t[3])]
            hi[i] = [2 * t[0], B, 0.0, max(t[0] / 2, t[3])]
    return lo, hi


def _theta0(kind: str, M: int, nominal_inverse) -> np.ndarray:
    p, ident = NONLINEARITIES[kind]
    if nominal_inverse is None:
        return np.tile(np.asarray(ident, float), (M, 1))
    t = np.asarray(nominal_inverse, dtype=float)
    if t.ndim == 1:
        t = np.tile(t, (M, 1))
    if t.shape != (M, p) or not np.all(np.isfinite(t)):
        raise AdaptctlError(f"nominal_inverse for a {kind} must have shape ({p},) or ({M}, {p}) "
                            f"and be finite, got {np.asarray(nominal_inverse).tolist()}")
    slopes = t[:, [0, 3]] if kind == "hysteresis" else t[:, [0, 2]] if kind == "deadzone" \
        else t[:, [0]]
    if np.any(slopes <= 0):
        raise AdaptctlError(f"nominal_inverse slopes must be positive, got {t.tolist()}")
    return t


def _fixed_inverse(kind: str, t: np.ndarray, dt):
    """Fixed inverse of the nominal parameters; None when they describe the identity."""
    ident = np.asarray(NONLINEARITIES[kind][1])
    if np.allclose(t, ident):
        return None
    if kind == "deadzone":
        return deadzone_inverse(t[:, 0], t[:, 2], t[:, 1] / t[:, 0], t[:, 3] / t[:, 2],
                                dt=dt, name="nominal_inverse")
    if kind == "backlash":
        return backlash_inverse(t[:, 0], t[:, 1] / t[:, 0], t[:, 2] / t[:, 0], dt=dt,
                                name="nominal_inverse")
    return hysteresis_inverse(t[:, 0], t[:, 3], t[:, 1] / t[:, 0], t[:, 2] / t[:, 0], dt=dt,
                              name="nominal_inverse")


_ADAPTIVE_INVERSES = {"deadzone": adaptive_deadzone_inverse, "backlash": adaptive_backlash_inverse,
                      "hysteresis": adaptive_hysteresis_inverse}


def _row_gain(value, M: int, name: str) -> np.ndarray:
    g = np.broadcast_to(np.asarray(value, dtype=float), (M,)).copy()
    if not np.all(np.isfinite(g)) or np.any(g < 0):
        raise AdaptctlError(f"gains[{name!r}] must be finite and >= 0, got {np.asarray(value)}")
    return g


def _discrete_normalisation(row_gains, g_d, g_L, d0, sigma, st, step, floor) -> Normalisation:
    """The weighted per-row ``m_i^2`` of the discrete LDU design (module docstring).

    Weights ``w_k = d0_i Gamma_ik / g``, ``w^chi_i = gamma_i / g``, ``w^eta = Gamma_L / g``
    make every normalised step ``g`` (admissible: ``g < 2``); ``c_i = floor sum_k w_k
    sigma_k^2`` over row ``i`` is the given fraction of the row's weighted sum at the expected
    signal amplitudes ``sigma``.
    """
    M = st.M
    wz = np.concatenate([d0[i] * np.asarray(row_gains[i], float) for i in range(M)]) / step
    row_of = st.row_of
    c = np.array([floor * float(np.sum((wz * sigma**2)[row_of == i])) for i in range(M)])
    c = np.where(c > 0, c, floor)
    return Normalisation(constant=c, zeta=wz, chi=np.asarray(g_d, float) / step,
                         eta=np.full(eta_size(M, "ldu"), g_L / step), per_row=True)


def _theta_bounds(par, st, inv_lo, inv_hi, thetaN_slice) -> tuple[np.ndarray, np.ndarray]:
    """Default box of the concatenated Theta (module docstring)."""
    lo, hi = [], []
    for th in par.Theta:
        th = np.asarray(th, dtype=float)
        w = 2 * np.abs(th) + 0.2 * (np.max(np.abs(th)) if th.size else 0.0)
        w = np.where(w > 0, w, 1.0)
        lo.append(th - w)
        hi.append(th + w)
    lo, hi = np.concatenate(lo), np.concatenate(hi)
    if st.inverse:
        idx = st.theta_n_index().reshape(st.M, st.p)
        lo[idx], hi[idx] = inv_lo, inv_hi
    return lo, hi


def design_mrac(
    nominal: control.StateSpace,
    *,
    method: str = "ldu",
    nonlinearity: str | None = None,
    a: float | None = None,
    output_order: str | Sequence[int] | None = None,
    gains: Mapping[str, Any] | None = None,
    bounds: Mapping[str, Any] | None = None,
    signal_scale: float | None = None,
    nominal_inverse: ArrayLike | None = None,
    adaptive: bool = True,
) -> MRACDesign:
    """Output-tracking MRAC with adaptive actuator inverse, designed from a nominal model.

    Tao & Burkholder (2011), Section III: controller (66) with the LDU (eqs. (75)-(93)) or SDU
    (eq. (94)) estimator, adaptive inverse (eqs. (7)-(9)), projection (eqs. (85)-(91)).  The
    defaults are described in the module docstring (:mod:`adaptctl.mrac.design`).

    Parameters
    ----------
    nominal : control.StateSpace
        Square, strictly proper, minimum-phase nominal model (continuous or discrete).  Only
        this model is seen by the design.
    method : {"ldu", "sdu"}, default "ldu"
    nonlinearity : {None, "deadzone", "backlash", "hysteresis"}
        Form of the actuator nonlinearity (one per input channel); None: no inverse.
    a : float, optional
        Reference-model shift (continuous-time equivalent in discrete time); default
        ``0.4 rho(A_0)``.
    output_order : None, "auto" or sequence of int
        Order of the outputs (``y[i]`` = nominal output ``output_order[i]``); "auto" takes
        :func:`choose_output_order`.
    gains : dict, optional
        Overrides: ``inverse_rate`` and ``theta_rate`` (the ``kappa`` of the module
        docstring, 1/s), ``Gamma`` (explicit per-row gain vectors), ``d``, ``L``, ``P``,
        ``filter_pole`` (continuous filters ``(s + filter_pole)^n_i``) and, in discrete time,
        ``step`` (normalised step of the LDU laws, in (0, 2)), ``m2_floor`` (the constant of
        the LDU normalisation, relative), ``adaptation`` (LDU: ``"least_squares"``, the
        default, or ``"gradient"``), ``information_rate`` and ``information_cap`` (LDU least
        squares, :mod:`adaptctl.mrac.least_squares`), ``inverse_cap``, ``theta_cap`` (SDU: fractions
        of the admissible gain bound, in (0, 1)).
    bounds : dict, optional
        Overrides: ``inverse`` ((lower, upper), each ``(p,)`` or ``(M, p)``), ``theta``
        ((lower, upper) of the whole concatenated ``Theta``), ``d`` ((lower, upper)),
        ``thetaL`` (half-width), ``P`` ((lower, upper) eigenvalue bounds), ``d0`` (discrete).
    signal_scale : float, optional
        Expected output amplitude (default 1 in the model's units).
    nominal_inverse : array_like, optional
        Nominal actuator parameters ``theta_N0`` ((p,) or (M, p)); default the identity
        (unit slopes, no dead band).
    adaptive : bool, default True
        False: the fixed nominal design (matching gains of the nominal model, eq. (57), and
        the fixed inverse of ``nominal_inverse``).

    Returns
    -------
    MRACDesign

    Raises
    ------
    adaptctl.analysis.errors.AdaptctlError
        Bad options, a non-square, improper or non-minimum-phase nominal model, a zero leading
        minor of ``K_p``.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> des = design_mrac(aircraft_lateral(outputs=("phi", "psi")), nonlinearity="deadzone",
    ...                   output_order="auto", signal_scale=0.08)
    >>> des.output_names, des.signs.tolist(), round(des.a, 3)
    (('psi', 'phi'), [-1.0, 1.0], 0.489)
    >>> des.controller.name, des.inverse.name
    ('ldu_controller', 'adaptive_deadzone_inverse')
    """
    _check_choice(method, "method", ("ldu", "sdu"))
    _check_choice(nonlinearity, "nonlinearity", (None, *NONLINEARITIES))
    if not isinstance(nominal, control.StateSpace):
        raise AdaptctlError(f"nominal must be a control.StateSpace, got {type(nominal).__name__}")
    nominal = as_square_strictly_proper(nominal)
    gains = dict(gains or {})
    bounds = dict(bounds or {})
    for d, keys, what in ((gains, GAIN_KEYS, "gains"), (bounds, BOUND_KEYS, "bounds")):
        unknown = sorted(set(d) - set(keys))
        if unknown:
            raise AdaptctlError(f"unknown {what} keys {unknown}; known: {list(keys)}")
    ys = 1.0 if signal_scale is None else checked_scalar(signal_scale, "signal_scale",
                                                         positive=True)
    a = _default_a(nominal) if a is None else checked_scalar(a, "a", positive=True)
    M = nominal.noutputs
    scores: dict = {}
    if output_order is None:
        order = tuple(range(M))
    elif isinstance(output_order, str):
        if output_order != "auto":
            raise AdaptctlError(f"output_order must be None, 'auto' or a permutation, got "
                                f"{output_order!r}")
        order, scores = choose_output_order(nominal, a)
    else:
        order = tuple(int(i) for i in output_order)
        if sorted(order) != list(range(M)):
            raise AdaptctlError(f"output_order must be a permutation of 0..{M - 1}, got "
                                f"{list(output_order)}")
    P = _permuted(nominal, order)
    bad = unstable_zeros(P)
    if bad.size:
        raise NonMinimumPhaseError(f"the nominal model is not minimum phase: transmission "
                                   f"zeros {bad.tolist()}")
    dt = P.dt if control.isdtime(P, strict=True) else 0
    xi = _interactor_for(P, a)
    kind = nonlinearity
    p = NONLINEARITIES[kind][0] if kind else 0
    theta0 = _theta0(kind, M, nominal_inverse) if kind else None
    par_ldu = ldu_parameters(P, xi)
    d_nom = np.asarray(par_ldu.d, dtype=float)
    signs = np.sign(d_nom)
    # ---- filters and scales
    fp = float(gains.get("filter_pole", FILTER_FACTOR * a))
    if not (np.isfinite(fp) and fp > 0):
        raise AdaptctlError(f"gains['filter_pole'] must be finite and positive, got {fp!r}")
    degrees = list(xi.degrees)
    if dt:
        filters = [np.eye(1, max(degrees[:i + 1]) + 1)[0] for i in range(M)]
    else:
        filters = [np.poly(np.full(max(degrees[:i + 1]), -fp)) for i in range(M)]
    sc = _scales(P, xi, par_ldu, a, filters, ys)
    gam_sdu = np.abs(d_nom)
    # ---- initial (nominal) parameters and bounds
    if method == "ldu":
        par = ldu_parameters(P, xi, theta_n=theta0)
    else:
        par = sdu_parameters(P, xi, theta_n=theta0, gammas=gam_sdu)
    st = par.structure
    # ---- gains: per-entry Gamma from the regressor scales (module docstring)
    weighted = bool(dt) and method == "ldu"     # discrete LDU: the weighted per-row m_i^2
    k_inv = float(gains.get("inverse_rate", KAPPA_N * a))
    k_th = float(gains.get("theta_rate", (KAPPA_THETA_DISCRETE if weighted else KAPPA_THETA)
                           * a))
    if not (np.isfinite(k_inv) and k_inv >= 0 and np.isfinite(k_th) and k_th >= 0):
        raise AdaptctlError(f"gains['inverse_rate'] and gains['theta_rate'] must be finite and "
                            f">= 0, got {k_inv!r}, {k_th!r}")
    sigma = _regressor_scales(st, kind, sc)
    cap_inv = float(gains.get("inverse_cap", DISCRETE_CAP_INVERSE))
    cap_th = float(gains.get("theta_cap", DISCRETE_CAP_THETA))
    if not (0 < cap_inv < 1 and 0 < cap_th < 1):
        raise AdaptctlError(f"gains['inverse_cap'] and gains['theta_cap'] must be in (0, 1) "
                            f"(fractions of the admissible discrete gain), got {cap_inv!r}, "
                            f"{cap_th!r}")
    step = float(gains.get("step", DISCRETE_STEP))
    adaptation = gains.get("adaptation", "least_squares" if weighted else "gradient")
    _check_choice(adaptation, "gains['adaptation']",
                  ("least_squares", "gradient") if weighted else ("gradient",))
    floor = float(gains.get("m2_floor", LS_M2_FLOOR if adaptation == "least_squares"
                            else DISCRETE_M2_FLOOR))
    if not (0 < step < 2 and np.isfinite(floor) and floor > 0):
        raise AdaptctlError(f"gains['step'] must be in (0, 2) (the admissible normalised "
                            f"discrete step) and gains['m2_floor'] finite and positive, got "
                            f"{step!r}, {floor!r}")
    rate = dt if dt else 1.0
    d0 = None
    if dt:
        d0 = np.asarray(bounds.get("d0", D0_FACTOR * np.abs(d_nom)), dtype=float).reshape(-1)
    row_gains = []
    for i, (o, q) in enumerate(zip(st.offsets, st.sizes, strict=True)):
        kap = np.full(q, k_th)
        kap[:p] = k_inv
        g = kap * sc["m2"] * rate / (np.abs(d_nom[i]) * sc["h"] ** 2 * sigma[o:o + q] ** 2)
        if dt and not weighted:
            limit = 2.0 / gam_sdu[i] ** 2
            frac = np.full(q, cap_th)
            frac[:p] = cap_inv
            g = np.minimum(g, frac * limit)
        row_gains.append(g)
    if "Gamma" in gains:
        rows = gains["Gamma"]
        if isinstance(rows, str | bytes) or not hasattr(rows, "__len__") or len(rows) != M:
            raise ShapeError(f"gains['Gamma'] must hold one gain vector per row ({M}), got "
                             f"{rows!r}")
        row_gains = [checked_vector(g, f"gains['Gamma'][{i}]", q, positive=True,
                                    broadcast=True)
                     for i, (g, q) in enumerate(zip(rows, st.sizes, strict=True))]
    g_dl = DISCRETE_GAMMA_DL if dt else 1.0
    g_d = _row_gain(gains.get("d", g_dl), M, "d")
    g_L = float(gains.get("L", g_dl))
    normalisation = least_squares = None
    info_rate = float(gains.get("information_rate", INFORMATION_RATE))
    info_cap = float(gains.get("information_cap", INFORMATION_CAP))
    if not (np.isfinite(info_rate) and info_rate >= 0 and np.isfinite(info_cap)
            and info_cap > 0):
        raise AdaptctlError(f"gains['information_rate'] must be finite and >= 0 and "
                            f"gains['information_cap'] finite and positive, got "
                            f"{info_rate!r}, {info_cap!r}")
    if weighted:
        normalisation = _discrete_normalisation(row_gains, g_d, g_L, d0, sigma, st, step, floor)
        if adaptation == "least_squares":      # the G_i metric replaces the zeta weights
            normalisation = replace(normalisation, zeta=np.zeros_like(normalisation.zeta))
            least_squares = LeastSquares(weight=d0 / step, rate=info_rate * d0 / step,
                                         cap=info_cap)
    g_P = float(gains.get("P", 0.5 if dt else 1.0))
    inv_lo = inv_hi = None
    if kind:
        if "inverse" in bounds:
            inv_lo = np.broadcast_to(np.asarray(bounds["inverse"][0], float), (M, p))
            inv_hi = np.broadcast_to(np.asarray(bounds["inverse"][1], float), (M, p))
        else:
            inv_lo, inv_hi = _inverse_box(kind, theta0, sc["u"])
    if "theta" in bounds:
        th_lo, th_hi = (np.asarray(b, float) for b in bounds["theta"])
    else:
        th_lo, th_hi = _theta_bounds(par, st, inv_lo, inv_hi, None)
    if "d" in bounds:
        d_lo, d_hi = (np.asarray(b, float) for b in bounds["d"])
    else:
        mag_lo, mag_hi = np.abs(d_nom) / D_RANGE, D_RANGE * np.abs(d_nom)
        if dt:
            mag_hi = np.minimum(mag_hi, d0)
        d_lo = np.where(signs > 0, mag_lo, -mag_hi)
        d_hi = np.where(signs > 0, mag_hi, -mag_lo)
    gains_out = {"inverse_rate": k_inv, "theta_rate": k_th, "Gamma": row_gains,
                 "d": g_d, "L": g_L, "P": g_P, "step": step if weighted else None,
                 "m2_floor": floor if weighted else None, "adaptation": adaptation,
                 "information_rate": info_rate if least_squares else None,
                 "information_cap": info_cap if least_squares else None,
                 "normalisation": None if normalisation is None else asdict(normalisation),
                 "filter_pole": None if dt else fp, "filters": [f.tolist() for f in filters],
                 "sdu_gammas": gam_sdu}
    bounds_out = {"inverse": None if inv_lo is None else (inv_lo, inv_hi),
                  "theta": (th_lo, th_hi), "d": (d_lo, d_hi), "d0": d0}
    inverse = None
    if not adaptive:
        ctrl = nominal_controller(par_ldu.K1, par_ldu.K2, dt=dt or None)
        if kind:
            inverse = _fixed_inverse(kind, theta0, dt)
    elif method == "ldu":
        ctrl = ldu_adaptive_controller(
            xi, P.nstates, signs, n_params=p or 4, inverse=bool(kind), initial=par,
            theta_n0=theta0, gamma_theta=row_gains, gamma_L=g_L, gamma_d=g_d,
            theta_bounds=(th_lo, th_hi), d_bounds=(d_lo, d_hi), d0=d0, filters=filters,
            normalisation=normalisation, least_squares=least_squares, name="ldu_controller")
    else:
        Pbox = bounds.get("P")
        if Pbox is None:
            ev = np.linalg.eigvalsh(par.S)
            Pbox = (1.0 / (D_RANGE * ev.max()), D_RANGE / ev.min())
        bounds_out["P"] = tuple(float(v) for v in Pbox)
        ctrl = sdu_adaptive_controller(
            xi, P.nstates, signs, gammas=gam_sdu, n_params=p or 4, inverse=bool(kind),
            initial=par, theta_n0=theta0, gamma_theta=row_gains, gamma_P=g_P,
            theta_bounds=(th_lo, th_hi), P_bounds=Pbox, common_filter=filters[-1], d0=None,
            name="sdu_controller")
    if adaptive and kind:
        inverse = _ADAPTIVE_INVERSES[kind](M, dt=dt)
    names = tuple(P.output_labels)
    return MRACDesign(
        method=method, nonlinearity=kind, adaptive=bool(adaptive), nominal=P,
        output_order=order, output_names=names, interactor=xi,
        reference_model=xi.reference_model(), controller=ctrl, inverse=inverse, signs=signs,
        initial={"matching": par, "inverse": theta0}, a=a, gains=gains_out, bounds=bounds_out,
        scales=sc, order_scores=scores)



