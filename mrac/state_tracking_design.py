"""State-tracking MRAC designed from a nominal model only (Tao & Burkholder (2011), (105)-(118)).

:func:`design_state_tracking` sees a nominal model ``(A_0, B_0, C_0)`` and returns a frozen
:class:`StateTrackingDesign`: the reference model, the adaptive controller (111) with the laws
(117) and the projection (85)-(91) of every estimate, the adaptive inverse of the chosen
actuator nonlinearity, the signs of ``d*_i`` and the nominal initial estimates.  The true plant
enters only :meth:`StateTrackingDesign.closed_loop`, which first checks the paper's structural
assumptions on it (:meth:`StateTrackingDesign.check_plant`).

Defaults (all from the nominal model and the expected signal scale ``s``, ``signal_scale``)

* **Reference model** ``x_m' = A_m x_m + B_m r``: ``A_m = A_0 - B_0 K`` with the LQR gain ``K``
  of ``Q = C_0^T C_0 / s^2 + I / (10 s)^2`` (Bryson's rule on the outputs, a small weight on
  every state) and ``R = I / u_s^2`` with ``u_s = 10 s`` (at most about ten times the
  command in surface deflection); ``B_m = B_0 K_2`` with unit DC gain from ``r`` to ``y``.
  Both match the nominal model exactly (``A_m - A_0``, ``B_m`` in the range of ``B_0``).
* **Lyapunov matrix** ``P``: the solution of ``P A_m + A_m^T P = -Q_P`` with ``Q_P = S^-2``,
  ``S = diag(sigma_x)`` the expected state amplitudes below.  In the scaled state
  ``S^-1 x`` this is ``Q = I``: the states enter ``V`` and ``ebar`` relative to their expected
  size, whatever their units (m/s and rad for the 747, where ``S P S`` has condition number 91).
* **Signal scales** ``sigma``: the peak over frequency of the nominal closed-loop responses to a
  command of amplitude ``s``: ``sigma_x = s max_w |(jw - A_m)^-1 B_m|`` per state (row norm),
  ``sigma_u`` likewise for the nominal ``u_d = K_1^T x_m + K_2 r``, ``sigma_r = s``.
* **Adaptation gains** (law (117), ``Theta_i' = -sign(d*_i) Gamma_i ebar_i omega_i``): the
  nominal loop gain from ``rho`` to ``ebar`` is ``H = -(B_m L_0)^T P A_m^-1 B_m L_0 D``, whose
  diagonal has the sign of ``d_i`` (the symmetric part of ``-P A_m^-1`` is
  ``A_m^-T Q_P A_m^-1 / 2 > 0``), so with ``Gamma_i = lambda diag(1 / sigma_k^2) / (|H_ii| q_i)``
  (``sigma_k`` the expected amplitude of regressor entry ``k``, ``q_i`` the number of entries of
  row ``i``) every row adapts at a rate of about ``lambda`` (1/s) whatever the units and the
  signal level.  ``lambda`` defaults to the magnitude of the slowest eigenvalue of ``A_m``
  (adaptation no faster than the reference model), times ``gains["rate"]`` (default 1);
  ``gains["inverse"]`` (default 10) multiplies the inverse parameters' gains (the actuator is
  the fast, well excited part).
* **Bounds** (projection (91)): every controller estimate stays within
  ``Theta_0 +- (bounds["controller"] |Theta_0| + 0.1 max_row |Theta_0|)`` of its nominal value
  (default ``bounds["controller"] = 1``); inverse slopes in ``[0.25, 4]`` (times the nominal
  1), offsets ``m b`` / ``m c`` on their sign side with magnitude at most
  ``bounds["offset"] = sigma_u`` (the dead-zone ``m_r b_r >= 0 >= m_l b_l``, the backlash and
  hysteresis ``m c_r >= 0 >= m c_l``), the hysteresis inner slope in ``[0.25, 4]``.

Why the gains are normalised (drift and chattering of fixed gains).  The law (117) is not
normalised: its speed is ``Gamma_i |H_ii| sigma^2``, quadratic in the signal level and
proportional to the loop gain ``H``, which depends on ``P`` and on the units of the states.
Fixed gains chosen without these factors (``Gamma = 2`` on the 747's inverse parameters, 0.003
on the others, with ``Q = I``) adapt 100-1000 times faster than the reference model: the
estimates then follow every zero crossing of ``u_d``, the dead-zone inverse switches between
its branches (about 1000 surface-command reversals in 80 s against about 10 for the fixed
design) and the slopes drift (1.00 to 1.5-2 within minutes), with either reference model.
With the normalised gains above the same loops reverse about 40 times in 80 s and the slope
estimates settle (``tests/mrac/test_state_tracking_design.py``, slow tests: 600 s).

The structural assumptions checked on the true plant (:class:`StateTrackingAssumptionError`):
the input matching ``B K_2* = B_m`` has an exact solution, ``K_p = K_2*^-1`` has the design's
``L_0`` (the paper's "``L_0`` known") and the signs of ``d*_i``, and the part of ``A_m - A``
outside the range of ``B`` (which no state feedback can match) is at most
``unmatched_tolerance`` (default 0.05) of ``|A|`` (Frobenius norms).  A perturbation of the
rows of ``A`` that ``B`` does not span, as :func:`adaptctl.plants.perturbed_plant` draws, leaves
such an unmatched part: the adaptive controller then matches the least-squares part, and the state
error keeps a residual that the scenario reports.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np

from adaptctl.analysis.errors import AdaptctlError, ShapeError, StateTrackingAssumptionError
from adaptctl.analysis.validation import checked_array, checked_statespace
from adaptctl.blocks.family import INNER_SLOPE, NEGATIVE, POSITIVE, SLOPE, NonlinearityFamily
from adaptctl.blocks.registry import FAMILIES, family
from adaptctl.mrac.closed_loop import closed_loop as _closed_loop
from adaptctl.mrac.decompositions import ldu
from adaptctl.mrac.design_checks import check_choice, check_known_keys, nonnegative
from adaptctl.mrac.parameters import StateTrackingParameters
from adaptctl.mrac.projection import ParameterBox
from adaptctl.mrac.state_tracking import (
    state_reference_model,
    state_tracking_adaptive_controller,
    state_tracking_parameters,
)

__all__ = ["StateTrackingDesign", "StateTrackingAssumptionError", "design_state_tracking",
           "NOMINAL_INVERSE_PARAMETERS"]

#: Nominal (initial) inverse parameters per channel: the identity actuator (every slope 1,
#: every product ``m b`` 0), e.g. ``[m_r, m_r b_r, m_l, m_l b_l] = [1, 0, 1, 0]``.
NOMINAL_INVERSE_PARAMETERS = {name: f.identity_theta for name, f in FAMILIES.items()}
#: The box of an entry of ``theta_N`` by its role, from the slope range and the offset bound.
_BOX_RULES = {SLOPE: lambda slope, b: slope, INNER_SLOPE: lambda slope, b: slope,
              POSITIVE: lambda slope, b: (0.0, b), NEGATIVE: lambda slope, b: (-b, 0.0)}
_GAINS = {"rate": 1.0, "inverse": 10.0}
_BOUNDS = {"controller": 1.0, "slope": (0.25, 4.0), "offset": None}


def _frequency_peak(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Per output row, the peak over frequency of ``|C (jw - A)^-1 B + D|`` (row 2-norm)."""
    eig = np.abs(np.linalg.eigvals(A))
    w = np.concatenate([[0.0], np.geomspace(max(eig.min(), 1e-4) / 10, eig.max() * 10, 200)])
    n = A.shape[0]
    peak = np.zeros(C.shape[0])
    for wk in w:
        G = C @ np.linalg.solve(1j * wk * np.eye(n) - A, B) + D
        peak = np.maximum(peak, np.linalg.norm(G, axis=1))
    return peak


@dataclass(frozen=True, eq=False)
class StateTrackingDesign:
    """A state-tracking MRAC built from a nominal model (see :func:`design_state_tracking`).

    Attributes
    ----------
    nominal : control.StateSpace
        The nominal model the design was built from.
    reference_model : control.StateSpace
        ``x_m' = A_m x_m + B_m r`` with outputs ``x_m[j]``, ``y_m[i]``.
    Am, Bm, P : ndarray
        Reference model matrices and the Lyapunov matrix of the laws.
    controller : control.NonlinearIOSystem
        Controller (111) with laws (117) and projection (85)-(91).
    inverse : control.NonlinearIOSystem or None
        Adaptive inverse of the actuator nonlinearity (None without).
    nonlinearity : str or None
    signs : ndarray
        ``sign(d*_i)`` (of the nominal ``K_p``; assumed to be the true plant's).
    L0 : ndarray
        The known ``L_0`` of ``K_p = L_0 D* U``.
    initial : StateTrackingParameters
        Nominal matching parameters with the nominal inverse parameters (the initial
        estimates).
    gains, bounds : dict
        The chosen rates, per-row gains and projection box (``bounds["box"]``).
    scales : dict
        The expected signal amplitudes ``x``, ``u``, ``r``.
    """

    nominal: control.StateSpace
    reference_model: control.StateSpace
    Am: np.ndarray
    Bm: np.ndarray
    P: np.ndarray
    controller: control.NonlinearIOSystem
    inverse: control.NonlinearIOSystem | None
    nonlinearity: str | None
    signs: np.ndarray
    L0: np.ndarray
    initial: StateTrackingParameters
    gains: dict = field(default_factory=dict)
    bounds: dict = field(default_factory=dict)
    scales: dict = field(default_factory=dict)

    def check_plant(self, plant: control.StateSpace, *,
                    unmatched_tolerance: float = 0.05) -> dict[str, Any]:
        """Check the structural assumptions on a true plant; return what was measured.

        Returns
        -------
        dict
            ``unmatched`` (relative unmatched part of ``A_m - A``), ``L0_error``, ``signs``.

        Raises
        ------
        StateTrackingAssumptionError
            Different dimensions or time base, no exact input matching, a different ``L_0``
            or different signs of ``d*_i``, or an unmatched part above the tolerance.
        """
        A0 = np.asarray(self.nominal.A)
        n, M = np.asarray(self.nominal.B).shape
        if not isinstance(plant, control.StateSpace):
            raise StateTrackingAssumptionError(
                f"the true plant must be a control.StateSpace, got {type(plant).__name__}")
        A, B = np.asarray(plant.A, float), np.asarray(plant.B, float)
        if A.shape != A0.shape or B.shape != (n, M) or plant.noutputs != M:
            raise StateTrackingAssumptionError(
                f"the true plant has {A.shape[0]} states, {B.shape[1]} inputs and "
                f"{plant.noutputs} outputs; the design assumes {n}, {M} and {M}")
        if not control.isctime(plant, strict=True):
            raise StateTrackingAssumptionError(
                f"the state-tracking design is continuous-time; the plant has dt = {plant.dt}")
        K2, *_ = np.linalg.lstsq(B, self.Bm, rcond=None)
        res = np.linalg.norm(B @ K2 - self.Bm) / np.linalg.norm(self.Bm)
        if res > 1e-8 or np.linalg.matrix_rank(K2) < M:
            raise StateTrackingAssumptionError(
                f"input matching B K_2* = B_m has no (invertible) solution for the true plant "
                f"(relative residual {res:.2e}): B_m is not in the range of B")
        L0, D, _ = ldu(np.linalg.inv(K2))
        L0_error = float(np.abs(L0 - self.L0).max())
        if L0_error > 1e-6 * max(1.0, float(np.abs(self.L0).max())):
            raise StateTrackingAssumptionError(
                f"the true K_p = K_2*^-1 has L_0 = {L0.round(6).tolist()}, the design assumes "
                f"the known L_0 = {self.L0.round(6).tolist()}")
        signs = np.sign(np.diag(D))
        if np.any(signs != self.signs):
            raise StateTrackingAssumptionError(
                f"the true signs of d*_i are {signs.tolist()}, the design assumes "
                f"{self.signs.tolist()}")
        K1T, *_ = np.linalg.lstsq(B, self.Am - A, rcond=None)
        unmatched = float(np.linalg.norm(self.Am - A - B @ K1T) / np.linalg.norm(A))
        if not unmatched <= unmatched_tolerance:
            raise StateTrackingAssumptionError(
                f"matching condition A + B K_1*^T = A_m not satisfiable: the part of A_m - A "
                f"outside the range of B is {unmatched:.3g} of |A| (tolerance "
                f"{unmatched_tolerance})")
        return {"unmatched": unmatched, "L0_error": L0_error, "signs": signs.tolist()}

    def true_parameters(self, plant: control.StateSpace,
                        theta_n: np.ndarray | None = None) -> StateTrackingParameters:
        """Matching parameters ``Theta*`` of a true plant (least squares for ``K_1*`` when the
        matching is not exact: the best state feedback), with actuator parameters ``theta_n``.
        """
        A, B = np.asarray(plant.A, float), np.asarray(plant.B, float)
        K1T, *_ = np.linalg.lstsq(B, self.Am - A, rcond=None)
        return state_tracking_parameters(A, B, A + B @ K1T, self.Bm, theta_n=theta_n)

    def closed_loop(self, plant: control.StateSpace,
                    nonlinearity_block: control.InputOutputSystem | None = None, *,
                    unmatched_tolerance: float = 0.05,
                    name: str = "state_tracking_loop") -> control.InterconnectedSystem:
        """The design around a true plant (and actuator), via :func:`adaptctl.mrac.closed_loop`.

        Signals: inputs ``r[i]``, ``w[i]``; outputs ``y``, ``y_m``, ``e``, ``ex``, ``v``,
        ``u``, ``ud``, ``thetaN`` (with an inverse), ``ebar``.  Raises
        :class:`StateTrackingAssumptionError` if the plant fails :meth:`check_plant`.
        """
        self.check_plant(plant, unmatched_tolerance=unmatched_tolerance)
        return _closed_loop(plant, self.controller, self.reference_model,
                            nonlinearity=nonlinearity_block, inverse=self.inverse, name=name)


def _scales(signal_scale, M: int) -> np.ndarray:
    s = np.broadcast_to(np.asarray(1.0 if signal_scale is None else signal_scale, float),
                        (M,)).copy()
    if not np.all(np.isfinite(s) & (s > 0)):
        raise AdaptctlError(f"signal_scale must be finite and positive, got {s.tolist()}")
    return s


def _default_reference(A, B, C, s):
    n, M = B.shape
    Q = C.T @ np.diag(1.0 / s**2) @ C + np.eye(n) / (10 * s.mean()) ** 2
    R = np.diag(1.0 / (10 * s) ** 2)
    K, _, _ = control.lqr(A, B, Q, R)
    Am = A - B @ K
    K2 = -np.linalg.inv(C @ np.linalg.inv(Am) @ B)
    return Am, B @ K2


def _inverse_box(fam: NonlinearityFamily, slope: tuple, offset: np.ndarray, M: int):
    """Slopes (outer and inner) in ``slope``, products ``m b`` on their sign side, at most
    ``offset[i]`` in magnitude."""
    lo_m, hi_m = slope
    rows = [[_BOX_RULES[e.role]((lo_m, hi_m), float(offset[i])) for e in fam.theta_entries]
            for i in range(M)]
    box = np.array(rows, dtype=float)          # (M, p, 2)
    return box[..., 0], box[..., 1]


def design_state_tracking(
    nominal: control.StateSpace, *, nonlinearity: str | None = None,
    reference: tuple[np.ndarray, np.ndarray] | None = None,
    gains: Mapping[str, float] | None = None, bounds: Mapping[str, Any] | None = None,
    signal_scale: float | np.ndarray | None = None, name: str = "state_tracking_controller",
) -> StateTrackingDesign:
    """State-tracking MRAC (eqs. (105)-(118)) from a nominal model (defaults: module docstring).

    Parameters
    ----------
    nominal : control.StateSpace
        Continuous-time, strictly proper nominal model with ``M`` inputs and ``M`` outputs.
    nonlinearity : {None, "deadzone", "backlash", "hysteresis"}
        Form of the actuator nonlinearity (one per channel) compensated by an adaptive inverse.
    reference : (A_m, B_m), optional
        A reference model matchable by the nominal model; default the LQR choice.
    gains : dict, optional
        ``rate`` (times the default adaptation rate, 1) and ``inverse`` (extra factor on the
        inverse parameters, 10); 0 freezes.
    bounds : dict, optional
        ``controller`` (relative half-width of the controller box, 1), ``slope`` (inverse
        slope range, ``(0.25, 4)``), ``offset`` (largest offset magnitude, per channel;
        default the expected control amplitude).
    signal_scale : float or array (M,), optional
        Expected command (output) amplitude, default 1 in the output units.
    name : str
        Name of the controller.

    Returns
    -------
    StateTrackingDesign

    Raises
    ------
    adaptctl.analysis.errors.AdaptctlError
        A malformed nominal model or option, or a reference model the nominal model cannot
        match.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> G = aircraft_lateral(outputs=("psi", "phi"))
    >>> des = design_state_tracking(G, nonlinearity="deadzone", signal_scale=0.02)
    >>> des.signs.tolist(), des.inverse.name
    ([-1.0, 1.0], 'adaptive_deadzone_inverse')
    """
    if not isinstance(nominal, control.StateSpace) or not control.isctime(nominal, strict=True):
        raise AdaptctlError(f"nominal must be a continuous-time control.StateSpace, got "
                            f"{nominal!r}")
    nominal = checked_statespace(nominal, "nominal")
    A, B, C = (np.asarray(m, dtype=float) for m in (nominal.A, nominal.B, nominal.C))
    n, M = B.shape
    if C.shape[0] != M or np.any(np.asarray(nominal.D) != 0):
        raise AdaptctlError(f"nominal must be square ({M} inputs, got {C.shape[0]} outputs) "
                            "and strictly proper (D = 0)")
    check_choice("nonlinearity", nonlinearity, (None, *FAMILIES))
    for given, known, what in ((gains, _GAINS, "gains"), (bounds, _BOUNDS, "bounds")):
        check_known_keys(what, given or {}, list(known))
    g = {**_GAINS, **{key: nonnegative(f"gains[{key!r}]", value)
                      for key, value in (gains or {}).items()}}
    bd = {**_BOUNDS, **(bounds or {})}
    s = _scales(signal_scale, M)
    if reference is None:
        Am, Bm = _default_reference(A, B, C, s)
    else:
        if isinstance(reference, str | bytes) or len(reference) != 2:
            raise ShapeError(f"reference must be a pair (A_m, B_m), got {reference!r}")
        Am, Bm = (checked_array(m, name) for m, name in zip(reference, ("A_m", "B_m"),
                                                             strict=True))
        if Am.shape != (n, n) or Bm.shape != (n, M):
            raise AdaptctlError(f"reference must be (A_m, B_m) of shapes ({n}, {n}), ({n}, {M})")
        if np.any(np.linalg.eigvals(Am).real >= 0):
            raise AdaptctlError("reference A_m must be Hurwitz, eigenvalues "
                                f"{np.linalg.eigvals(Am).round(4).tolist()}")
    fam = None if nonlinearity is None else family(nonlinearity)
    p = 0 if fam is None else fam.n_theta
    tn = None if fam is None else np.array([fam.identity_theta] * M)
    try:
        init = state_tracking_parameters(A, B, Am, Bm, theta_n=tn)
    except ValueError as exc:
        raise AdaptctlError(f"the nominal model cannot match the reference model: {exc}") \
            from exc
    # signal scales of the nominal closed loop
    sx = s.mean() * _frequency_peak(Am, Bm, np.eye(n), np.zeros((n, M)))
    su = s.mean() * _frequency_peak(Am, Bm, init.K1.T, init.K2)
    sx = np.maximum(sx, 1e-6 * sx.max())
    su = np.maximum(su, 1e-6 * su.max())
    from adaptctl.analysis import lyapunov_certificate

    cert = lyapunov_certificate(Am, np.diag(1.0 / sx**2))
    P = cert.P
    st = init.structure
    # gains: every row adapts at about `rate` 1/s
    lam = float(np.abs(np.linalg.eigvals(Am).real).min()) * g["rate"]
    G = (Bm @ init.L0).T @ P
    H = -G @ np.linalg.solve(Am, Bm @ init.L0 @ np.diag(init.d))
    # expected size of every regressor entry: omega_i = [-omega_Ni, eta_i, x, r]; omega_N has
    # entries ~ v (scale sigma_u) and indicator entries ~ 1; eta_i = [omega_Nj, a_j]_(j>i)
    # (or u_dj without an inverse) is taken at the scale sigma_u of channel j
    entry_scale = []
    for i in range(M):
        parts = []
        if p:
            by_v = np.array([proportional for _, proportional in fam.activity_scales])
            parts.append(np.where(by_v, su[i], 1.0))
        for j in range(i + 1, M):
            parts.append(np.full(p + 1 if p else 1, su[j]))
        parts += [sx, s]
        entry_scale.append(np.concatenate([np.asarray(q, float).ravel() for q in parts]))
    row_gain = []
    for i in range(M):
        q = entry_scale[i].size
        gi = lam / (abs(H[i, i]) * q) / entry_scale[i] ** 2
        if p:
            gi[:p] *= g["inverse"]
        row_gain.append(gi)
    # projection box
    Theta0 = np.concatenate(init.Theta)
    width = np.concatenate([bd["controller"] * np.abs(t) + 0.1 * np.abs(t).max()
                            for t in init.Theta])
    lower, upper = Theta0 - width, Theta0 + width
    offset = su if bd["offset"] is None else np.broadcast_to(
        np.asarray(bd["offset"], float), (M,))
    if p:
        lo, hi = _inverse_box(fam, tuple(bd["slope"]), offset, M)
        idx = st.theta_n_index().reshape(M, p)
        for i in range(M):
            lower[idx[i]], upper[idx[i]] = lo[i], hi[i]
    box = ParameterBox(lower, upper, st.total)
    signs = np.sign(init.d)
    ctrl = state_tracking_adaptive_controller(
        Am, Bm, init.L0, signs, n_params=max(p, 1), inverse=bool(p), initial=init,
        theta_n0=None, gamma_theta=row_gain, theta_bounds=box, P=P, name=name)
    inv = None if fam is None else fam.adaptive_inverse(M, m_min=float(bd["slope"][0]))
    return StateTrackingDesign(
        nominal=nominal, reference_model=state_reference_model(Am, Bm, C), Am=Am, Bm=Bm, P=P,
        controller=ctrl, inverse=inv, nonlinearity=nonlinearity, signs=signs, L0=init.L0,
        initial=init, gains={"rate": lam, "inverse": g["inverse"], "Gamma": row_gain},
        bounds={"box": box, "slope": tuple(bd["slope"]), "offset": offset.tolist()},
        scales={"x": sx.tolist(), "u": su.tolist(), "r": s.tolist()})
