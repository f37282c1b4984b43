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
      (``MRACGains.inverse_rate``) and ``kappa = kappa_theta = a`` on all others
      (``MRACGains.theta_rate``); the inverse learns faster than the controller, so the controller
      does not absorb the actuator error.  ``gamma_L = gamma_d = 1`` (LDU), ``Gamma_P = 1`` (SDU).
      The SDU design uses ``|d_0,i|`` of the nominal ``D*`` as its ``gamma_i`` (``D_s``).
    * Bounds (the projection of eqs. (85)-(91)): each controller parameter within
      ``2 |Theta_0,k| + 0.2 max_j |Theta_0,ij|`` of its nominal value ``Theta_0,k`` (row ``i``);
      ``d_i`` of the nominal sign with ``|d_i|`` in ``[|d_0,i|/3, 3 |d_0,i|]`` (``theta_L`` is
      not projected); inverse slopes in ``[m_0/2, 2 m_0]``, break-point products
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
    adapts by normalised least squares (:mod:`adaptctl.mrac.least_squares`; ``MRACGains.adaptation =
    "least_squares"``).  The gains ``Gamma_ik`` are those above times ``dt`` (with
    ``kappa_theta = a/3``, see below); they are the initial gain matrices ``G_i(0) =
    diag(Gamma_i)``.  The weights are ``w^G_i = d0_i / g``, ``w^chi_i = gamma_i / g``, ``w^eta
    = Gamma_L / g``, so every normalised step is ``g = MRACGains.step = 1.5`` (admissible:
    below 2); the information rate is ``lambda_i = MRACGains.information_rate w^G_i`` with
    ``information_rate = 1/3``, up to the information ``MRACGains.information_cap = 3e4``.  The
    constant ``c_i = MRACGains.m2_floor = 0.002`` times the row's weighted sum at the expected
    signal amplitudes keeps ``m_i^2 > 0`` and, once ``G_i`` has shrunk, sets the noise level
    of the least-squares fit.  Why least squares: the gradient law (86) moves each entry along
    its own filtered regressor, and the entries of a row are strongly correlated in a loop
    driven by a few sinusoids; on the 747 at ``dt = 0.5`` s the controller parameter error
    creeps from 0.107 to 0.094 in 1200 samples and the tracking error stays at a few 1e-4 rad
    (``MRACGains.adaptation = "gradient"`` keeps that law, with the weights ``w_k = d0_i
    Gamma_ik / g`` and ``m2_floor = 0.02``).  With the paper's common ``m^2 = 1 + ...`` and
    gains capped below ``2/d0_i``, the increments of a loop whose signals are a few hundredths
    (rad) are ``10^-3`` of the admissible step and the estimates do not move at all.  The
    controller share ``kappa_theta = a/3`` (18 times smaller per entry than the inverse's
    ``6 a``) was chosen with the gradient law, where a rate ratio of 2 let the controller absorb
    the actuator error; ``gamma_L = gamma_d = 0.6``.

    *SDU*: the paper's common ``m^2`` with the gains above times ``dt`` capped at
    ``MRACGains.theta_cap`` (inverse entries ``MRACGains.inverse_cap``, default 0.5) of the
    admissible ``2/gamma_i^2``; ``Gamma_P = 0.5`` (admissible: below 2).

Every default can be overridden through ``gains`` (:class:`MRACGains`) and ``bounds``
(:class:`ProjectionBounds`), each field checked once where it is built;
:attr:`MRACDesign.gains` and :attr:`MRACDesign.bounds` report the values in use.

The steps, one module each: structure (output order, ``xi_m``, ``K_p = L D* U``, signs;
:mod:`adaptctl.mrac.design_structure`), reference-model scales (filters, signal scales;
:mod:`adaptctl.mrac.design_scales`), inverse (:mod:`adaptctl.mrac.design_inverse`), bounds
(:mod:`adaptctl.mrac.design_bounds`), gains (:mod:`adaptctl.mrac.design_gains`), then the
controller.
"""


from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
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
    ZeroMinorError,
)
from adaptctl.analysis.interactor import as_square_strictly_proper
from adaptctl.analysis.validation import checked_scalar
from adaptctl.blocks.registry import FAMILIES, family
from adaptctl.mrac.basic import nominal_controller
from adaptctl.mrac.closed_loop import closed_loop as _closed_loop
from adaptctl.mrac.decompositions import ldu
from adaptctl.mrac.design_bounds import DesignBounds, design_bounds
from adaptctl.mrac.design_checks import check_choice
from adaptctl.mrac.design_gains import AdaptationGains, design_gains
from adaptctl.mrac.design_inverse import (
    NONLINEARITIES,
    inverse_block,
    nominal_inverse_parameters,
)
from adaptctl.mrac.design_options import MRACGains, ProjectionBounds
from adaptctl.mrac.design_scales import estimator_filters, signal_scales
from adaptctl.mrac.design_structure import (
    DesignStructure,
    choose_output_order,
    design_structure,
    nominal_estimates,
)
from adaptctl.mrac.ldu_design import ldu_adaptive_controller, ldu_parameters
from adaptctl.mrac.matching import unstable_zeros
from adaptctl.mrac.parameters import LDUParameters, SDUParameters
from adaptctl.mrac.sdu_design import sdu_adaptive_controller, sdu_parameters

__all__ = ["MRACDesign", "MRACGains", "ProjectionBounds", "DesignAssumptionError", "design_mrac",
           "NONLINEARITIES", "choose_output_order"]

METHODS = ("ldu", "sdu")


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
        The gains, filters and projection bounds in use (see the module docstring); the
        options they were built from are :class:`MRACGains` and :class:`ProjectionBounds`.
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


def design_mrac(
    nominal: control.StateSpace,
    *,
    method: str = "ldu",
    nonlinearity: str | None = None,
    a: float | None = None,
    output_order: str | Sequence[int] | None = None,
    gains: MRACGains | Mapping[str, Any] | None = None,
    bounds: ProjectionBounds | Mapping[str, Any] | None = None,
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
        Form of the actuator nonlinearity (one per input channel), a name of
        :data:`adaptctl.blocks.FAMILIES`; None: no inverse.
    a : float, optional
        Reference-model shift (continuous-time equivalent in discrete time); default
        ``0.4 rho(A_0)``.
    output_order : None, "auto" or sequence of int
        Order of the outputs (``y[i]`` = nominal output ``output_order[i]``); "auto" takes
        :func:`choose_output_order`.
    gains : MRACGains or mapping, optional
        Adaptation gains, filters and discrete step (:class:`MRACGains`: ``inverse_rate``,
        ``theta_rate``, ``Gamma``, ``d``, ``L``, ``P``, ``filter_pole``, ``inverse_cap``,
        ``theta_cap``, ``step``, ``m2_floor``, ``adaptation``, ``information_rate``,
        ``information_cap``), or a mapping of those field names; unset fields take the
        defaults of the module docstring.
    bounds : ProjectionBounds or mapping, optional
        Projection bounds (:class:`ProjectionBounds`: ``inverse``, ``theta``, ``d``,
        ``thetaL``, ``P``, ``d0``), or a mapping of those field names.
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
        Bad options (an option outside its range: :class:`MRACGains`,
        :class:`ProjectionBounds`), a non-square, improper or non-minimum-phase nominal model,
        a zero leading minor of ``K_p``.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> des = design_mrac(aircraft_lateral(outputs=("phi", "psi")), nonlinearity="deadzone",
    ...                   output_order="auto", signal_scale=0.08)
    >>> des.output_names, des.signs.tolist(), round(des.a, 3)
    (('psi', 'phi'), [-1.0, 1.0], 0.489)
    >>> des.controller.name, des.inverse.name
    ('ldu_controller', 'adaptive_deadzone_inverse')
    >>> slow = design_mrac(aircraft_lateral(outputs=("psi", "phi")), nonlinearity="deadzone",
    ...                    gains=MRACGains(theta_rate=0.1), signal_scale=0.08)
    >>> slow.gains["theta_rate"], slow.gains["inverse_rate"] == 6 * slow.a
    (0.1, True)
    """
    check_choice("method", method, METHODS)
    check_choice("nonlinearity", nonlinearity, (None, *FAMILIES))
    gain_options = MRACGains.coerce(gains)
    bound_options = ProjectionBounds.coerce(bounds)
    ys = 1.0 if signal_scale is None else checked_scalar(signal_scale, "signal_scale",
                                                         positive=True)
    # 1. structure: output order, xi_m (so W_m), K_p = L D* U and the signs of d*_i
    structure = design_structure(nominal, a, output_order)
    # 2. reference model: W_m = xi_m^-1; its bandwidth sets the filters and signal scales
    reference_model = structure.interactor.reference_model()
    filters, pole = estimator_filters(structure, gain_options.filter_pole)
    scales = signal_scales(structure, filters, ys)
    # 3. inverse: nominal actuator parameters; with them the initial estimates (eq. (57))
    theta0 = nominal_inverse_parameters(nonlinearity, structure.M, nominal_inverse)
    initial = nominal_estimates(structure, method, theta0)
    # 4. bounds of the projection (85)-(91); the known d0_i also scale the discrete gains
    box = design_bounds(bound_options, structure, initial, nonlinearity, theta0, scales["u"],
                        with_P=bool(adaptive) and method == "sdu")
    # 5. gains of the adaptive laws (86)-(94)
    adapt = design_gains(gain_options, structure, initial.structure, nonlinearity, scales,
                         method, box.d0)
    controller = _controller(structure, method, nonlinearity, adaptive, initial, theta0, adapt,
                             box, filters)
    gains_out = {**adapt.report(), "filter_pole": None if structure.dt else pole,
                 "filters": [f.tolist() for f in filters], "sdu_gammas": np.abs(structure.d)}
    return MRACDesign(
        method=method, nonlinearity=nonlinearity, adaptive=bool(adaptive), nominal=structure.plant,
        output_order=structure.order, output_names=tuple(structure.plant.output_labels),
        interactor=structure.interactor, reference_model=reference_model,
        controller=controller,
        inverse=inverse_block(nonlinearity, theta0, structure.dt, adaptive=bool(adaptive)),
        signs=structure.signs, initial={"matching": initial, "inverse": theta0}, a=structure.a,
        gains=gains_out, bounds=box.report(), scales=scales, order_scores=structure.scores)


def _controller(structure: DesignStructure, method: str, kind: str | None, adaptive: bool,
                initial: LDUParameters | SDUParameters, theta0: np.ndarray | None,
                gains: AdaptationGains, box: DesignBounds,
                filters: list[np.ndarray]) -> control.InputOutputSystem:
    """The fixed nominal matching controller, or the adaptive LDU (eqs. (75)-(93)) or SDU
    (eq. (94)) controller with the design's gains and bounds."""
    xi, n, dt = structure.interactor, structure.plant.nstates, structure.dt
    p = family(kind).n_theta if kind else 0
    if not adaptive:
        return nominal_controller(structure.matching.K1, structure.matching.K2, dt=dt or None)
    if method == "ldu":
        return ldu_adaptive_controller(
            xi, n, structure.signs, n_params=p or 4, inverse=bool(kind), initial=initial,
            theta_n0=theta0, gamma_theta=gains.Gamma, gamma_L=gains.L, gamma_d=gains.d,
            theta_bounds=box.theta, d_bounds=box.d, d0=box.d0, filters=filters,
            normalisation=gains.normalisation, least_squares=gains.least_squares,
            name="ldu_controller")
    return sdu_adaptive_controller(
        xi, n, structure.signs, gammas=np.abs(structure.d), n_params=p or 4,
        inverse=bool(kind), initial=initial, theta_n0=theta0, gamma_theta=gains.Gamma,
        gamma_P=gains.P, theta_bounds=box.theta, P_bounds=box.P, common_filter=filters[-1],
        d0=None, name="sdu_controller")
