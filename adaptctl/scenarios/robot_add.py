"""``robot-add``: five-bar robot, ADD controller (4-36) vs plain adaptive backstepping (4-38).

Reproduces the comparison of Abareghi (2015), Section 4.6: the five-bar parallel robot of
Table 4-1 starts at the thesis's pose ``Q0_THESIS`` with its estimate ``THETA0_THESIS`` and is
driven to the set point ``QD_THESIS`` (active joints, a quarter turn from the start) by

* ``add``: the adaptive almost-disturbance-decoupling controller (4-36), attenuation ``gamma``,
  and
* ``plain``: the adaptive backstepping controller (4-38) (no attenuation term),

both with the thesis's gains (:data:`adaptctl.mrac.disturbance_decoupling.THESIS_ROBOT_GAINS`).  The
initial error is large, so is ``z_2(0) = c_1 z_1(0)``, and the first instant asks for a large
torque (about ``c_2 |z_2(0)|`` for ``plain``, several times more for ``add`` whose extra term
``W^T W z_2 / (4 gamma^2)`` grows as ``gamma`` shrinks); ``max_abs_tau`` reports it as it is,
and the ``*_window.png`` plots zoom on the disturbance window.

Disturbance
-----------
The disturbance of the thesis's Figs. 4-2/4-3 is not recoverable from its text.  This scenario
uses a bounded joint torque switched on for ``t`` in ``WINDOW = (t_on, t_off)``,
``d_k(t) = A_k sin(omega_k (t - t_on))`` with amplitudes ``A = AMPLITUDE`` (N m) and
frequencies ``omega = OMEGA`` (rad/s, whole half-periods over the window, so the torque is
continuous at both ends).  ``--disturbance active`` (the default) puts it on the actuated joints,
``d = [d1, d2, 0, 0]``, as the thesis does: it writes the disturbance in the pattern of
``tau = [tau1, tau2, 0, 0]`` and shows two disturbance signals; the ADD term is then
``z_2 / (4 gamma^2)``.  ``--disturbance all`` puts a torque on all four joints (on the passive
joints it enters the reduced model through ``W^T``) and the ADD law is derived for it, with the
term ``W^T W z_2 / (4 gamma^2)`` (:func:`adaptctl.mrac.disturbance_decoupling.disturbance_matrix`).
All
of it is a parameter of :func:`disturbance_torque`.

Metrics (per design)
--------------------
From the thesis's initial pose (or ``--initial-pose``): ``rms_error``, ``sqrt(mean_t |q_a -
q_d|^2)`` (rad) over the run; ``rms_error_disturbance``, the same over the disturbance window;
``max_abs_tau``, the largest motor torque (N m); ``first_abs_tau``, the largest torque at
``t = 0``, where the 90-degree error asks for ``c_2 c_1 |z_1|`` plus, for ADD, ``c_1 |z_1| /
(4 gamma^2)`` (the price of a small ``gamma``); ``bounded``, whether the run stayed finite with
torques below ``TORQUE_LIMIT``; ``dissipation``: ``int |z_1|^2``, ``gamma^2 int |d|^2``, the
storage ``V(0)`` (4-32) and the slack ``gamma^2 int |d|^2 + V(0) - int |z_1|^2`` of the
dissipation inequality that (4-37) guarantees for ADD (``c_1 >= 1``).

Worst-case L2 evidence, from zero storage (at rest at the set point, ``Theta^ = Theta``, as
Definition 3.1 requires): ``l2_gain`` is the largest ``|z_1|_2 / |d|_2`` over the family of
:mod:`adaptctl.mrac.disturbance_decoupling.evidence` -- the scenario's sines, a chirp over 0.1-20
rad/s, steps, seeded band-limited noise and the worst input direction at the peak frequency of the
loop linearised at the set point -- with the ratio of each member in ``l2_gain_by_signal``;
``l2_gain_linearized`` is the certified H-infinity norm of that linearisation
(:func:`adaptctl.analysis.hinf_bound`), at ``omega_peak``.  ADD guarantees ``l2_gain <= gamma`` and
``l2_gain_linearized <= gamma`` (in fact ``gamma / sqrt(min c_1)``); the plain design does not
depend on ``gamma`` at all, so its gain is one number, and a small enough ``gamma`` is below it.
``checks`` holds the verdicts; a run that is not ``bounded`` never passes.

At the set point ``q1 = q2 = 90`` degrees the gravity columns ``cos q1``, ``cos q2`` of the
regressor vanish and the remaining ones act on both joints alike: the gravity regressor has rank
one, so the estimate integrates the error in one joint direction only and the other keeps the
static gain of the two backstepping steps, ``1 / (c_1 (c_2 + 1/(4 gamma^2)) + 1)`` for ADD on the
actuated joints and ``1 / (c_1 c_2 + 1) = 1/76`` for the plain design.  That is where the
linearisation peaks (``omega_peak = 0``) and why the worst member of the family is usually
``worst_direction``, a slowly faded-in constant torque along that direction.

``--gamma-sweep`` repeats the ADD evidence for ``gamma`` in ``GAMMA_SWEEP`` (0.2 ... 0.002) and
the plain design's once, and the plots show both gains against ``gamma`` on log-log axes with
the line ``gain = gamma``, and the peak and first-instant torques against ``gamma``.

Simulation: the closed loop is one system (:func:`adaptctl.mrac.disturbance_decoupling.
robot_closed_loop`) whose right-hand side is the robot's lambdified closed-form terms,
integrated by :func:`adaptctl.plants.five_bar.simulate_five_bar` (which stops at a singular pose);
the ADD term makes it stiff for small ``gamma``, so the implicit ``Radau`` method is used for
``add`` (``RK45`` for ``plain``).  The time grid holds the window's edges, so the window metrics
are defined for any horizon past its start.  Each loop is compiled once for its runs on the
engine of ``$ADAPTCTL_ENGINE`` (:func:`adaptctl.analysis.compile_system`; ``numba``, or ``auto``
when the runs repay the compilation, integrates with the compiled RK45 and Radau over the kernels of
:mod:`adaptctl.mrac.disturbance_decoupling.kernels`).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import trapezoid

from adaptctl.analysis import compile_system, hinf_bound, l2_gain
from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.analysis.simulation.numba_response import expected_evaluations
from adaptctl.mrac.disturbance_decoupling import (
    THESIS_ROBOT_GAINS,
    GammaRangeError,
    robot_closed_loop,
    robot_storage,
)
from adaptctl.mrac.disturbance_decoupling.evidence import (
    CHIRP_BAND,
    disturbance_family,
    reduced_linearization,
    worst_direction_signal,
)
from adaptctl.plants.five_bar import (
    Q0_THESIS,
    QD_THESIS,
    THETA0_THESIS,
    FiveBarModel,
    FiveBarParameters,
    passive_angles,
    simulate_five_bar,
)
from adaptctl.scenarios import Scenario, ScenarioResult

__all__ = ["SCENARIO", "GAMMA_SWEEP", "disturbance_torque", "simulate", "simulation_problem",
           "l2_evidence", "sweep_gammas", "is_bounded", "verdicts", "run"]

T_FINAL = 10.0
DT = 0.01
WINDOW = (2.0, 6.0)
AMPLITUDE = (1.0, 0.8, 0.3, 0.3)
OMEGA = (2 * np.pi, np.pi, 2 * np.pi, np.pi)
DESIGNS = ("add", "plain")
#: disturbance channels: the actuated joints (the thesis's) or all four joints
DISTURBANCES = ("active", "all")
CHANNELS = {"active": 2, "all": 4}
#: attenuation levels of ``--gamma-sweep``
GAMMA_SWEEP = (0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002)
#: accepted ``gamma``: below 1e-4 the ADD gain 1/(4 gamma^2) > 2.5e7 resolves z_2 below the
#: round-off of q_a' + c_1 z_1 and the torques lose meaning; above 1e3 ADD is the plain design.
GAMMA_RANGE = (1e-4, 1e3)
#: a run whose torques exceed this (N m) is reported as not bounded
TORQUE_LIMIT = 1e9
#: seed of the band-limited noise of the L2 family
NOISE_SEED = 2015
#: ADD's term z_2 / (4 gamma^2) makes its loop stiff for small gamma: a loop whose linearisation
#: at the set point has an eigenvalue beyond ``STIFF_RATE`` (1/s) is integrated by the implicit
#: Radau method, any other by RK45.  ``max_step`` keeps the solver from stepping over the onset
#: of the (sampled) disturbance from an exact equilibrium, where the error estimate is zero and
#: the step would grow unchecked.
STIFF_RATE = 2000.0
SOLVE_IVP_KWARGS = {"rtol": 1e-6, "atol": 1e-8, "max_step": 0.05}
#: the L2 family: grid step (s) and tolerances (the ratios need about three digits; the errors
#: z_1 are ~1e-3 rad for 1 N m)
L2_DT = 0.02
L2_TOLERANCES = {"rtol": 1e-5, "atol": 1e-8}


def disturbance_torque(
    timepts: ArrayLike,
    amplitude: ArrayLike = AMPLITUDE,
    omega: ArrayLike = OMEGA,
    window: tuple[float, float] = WINDOW,
) -> np.ndarray:
    """Disturbance torques ``d1..dm`` (shape (m, N), ``m = len(amplitude)``), zero outside
    ``window``: ``d_k = A_k sin(omega_k (t - t_on))``.

    Examples
    --------
    >>> d = disturbance_torque([1.0, 2.25, 7.0])
    >>> np.round(d, 3)
    array([[0.   , 1.   , 0.   ],
           [0.   , 0.566, 0.   ],
           [0.   , 0.3  , 0.   ],
           [0.   , 0.212, 0.   ]])
    """
    t = np.asarray(timepts, dtype=float)
    amp = np.asarray(amplitude, dtype=float).reshape(-1, 1)
    om = np.asarray(omega, dtype=float).reshape(-1, 1)
    if amp.shape != om.shape or amp.size not in (2, 4):
        raise ValueError(f"amplitude and omega must both have length 2 (actuated joints) or 4 "
                         f"(all joints), got {amp.size} and {om.size}")
    start, stop = window
    if not stop > start:
        raise ValueError(f"window must satisfy start < stop, got {window}")
    on = (t >= start) & (t <= stop)
    return np.where(on, amp * np.sin(om * (t - start)), 0.0)


def _check_gamma(gamma: float) -> float:
    gamma = float(gamma)
    lo, hi = GAMMA_RANGE
    if not (np.isfinite(gamma) and gamma > 0):
        raise GammaRangeError(f"gamma must be finite and positive, got {gamma}")
    if not lo <= gamma <= hi:
        raise GammaRangeError(f"gamma = {gamma:g} is outside the range [{lo:g}, {hi:g}] of this "
                              "scenario")
    return gamma


def _check_disturbance(disturbance: str) -> str:
    if disturbance not in DISTURBANCES:
        raise ValueError(f"disturbance must be one of {DISTURBANCES}, got {disturbance!r}")
    return disturbance


def _timepts(t_final: float, dt: float, window: tuple[float, float]) -> np.ndarray:
    """Uniform grid of step ``dt`` on ``[0, t_final]`` plus the window's edges inside it."""
    n = max(int(round(t_final / dt)), 1)
    grid = np.linspace(0.0, t_final, n + 1)
    edges = [e for e in window if 0.0 < e < t_final]
    return np.unique(np.concatenate([grid, edges]))


def _initial_pose(initial_pose: ArrayLike | None) -> np.ndarray:
    if initial_pose is None:
        return Q0_THESIS[:2].copy()
    qa = np.asarray(initial_pose, dtype=float).reshape(-1)
    if qa.shape != (2,) or not np.all(np.isfinite(qa)):
        raise ValueError(f"initial_pose must be two finite active angles (rad), got {qa}")
    try:
        passive_angles(qa)
    except SingularConfigurationError as exc:
        raise SingularConfigurationError(f"initial_pose {np.rad2deg(qa).tolist()} deg is not a "
                                         f"regular pose: {exc}") from None
    return qa


def simulation_problem(
    t_final: float | None = None,
    design: str = "add",
    gamma: float = THESIS_ROBOT_GAINS["gamma"],
    at_set_point: bool = False,
    *,
    disturbance: str = "active",
    initial_pose: ArrayLike | None = None,
    **options: Any,
) -> dict[str, Any]:
    """Arguments of :func:`adaptctl.plants.five_bar.simulate_five_bar` for one closed loop of the
    scenario.

    Parameters
    ----------
    t_final : float, optional
        Horizon in seconds (default ``T_FINAL``).
    design : {"add", "plain"}
    gamma : float
        Attenuation level of the ADD controller, in ``GAMMA_RANGE``.
    at_set_point : bool
        Start at rest at the set point with ``Theta^(0) = Theta`` (zero storage: the L2-gain
        runs) instead of the initial pose with the thesis's estimate.
    disturbance : {"active", "all"}
        Disturbance channels (module docstring); the ADD law is derived for them.
    initial_pose : array_like, optional
        Active angles ``(q1, q2)`` in rad to start from (default the thesis's ``Q0_THESIS``).
    **options
        ``amplitude``, ``omega``, ``window`` of :func:`disturbance_torque` (``amplitude`` and
        ``omega`` default to the first ``m`` entries of ``AMPLITUDE``, ``OMEGA``); ``dt`` (grid
        step, default ``DT``).

    Returns
    -------
    dict
        ``sys``, ``timepts``, ``inputs``, ``X0``, ``solve_ivp_kwargs``.

    Examples
    --------
    >>> prob = simulation_problem(t_final=1.0)
    >>> prob["sys"].nstates, prob["inputs"].shape, prob["X0"].shape
    (14, (2, 101), (14,))
    """
    t_final = T_FINAL if t_final is None else float(t_final)
    if not (np.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be finite and positive, got {t_final}")
    gamma = _check_gamma(gamma)
    disturbance = _check_disturbance(disturbance)
    dt = float(options.pop("dt", DT))
    if not (np.isfinite(dt) and 0 < dt <= t_final):
        raise ValueError(f"dt must be in (0, t_final], got {dt}")
    unknown = set(options) - {"amplitude", "omega", "window"}
    if unknown:
        raise ValueError(f"unknown options {sorted(unknown)}")
    m = CHANNELS[disturbance]
    options.setdefault("amplitude", AMPLITUDE[:m])
    options.setdefault("omega", OMEGA[:m])
    if np.size(options["amplitude"]) != m:
        raise ValueError(f"amplitude must have length {m} for disturbance={disturbance!r}, got "
                         f"{np.size(options['amplitude'])}")
    window = tuple(options.get("window", WINDOW))
    model = FiveBarModel()
    theta = FiveBarParameters().theta
    qd = QD_THESIS[:2]
    if design not in DESIGNS:
        raise ValueError(f"design must be 'add' or 'plain', got {design!r}")
    sys = robot_closed_loop(model, theta, qd, design=design, gamma=gamma,
                            name=f"robot_{design}", disturbance=disturbance)
    timepts = _timepts(t_final, dt, window)
    inputs = disturbance_torque(timepts, **options)
    at_rest = np.concatenate([qd, [0.0, 0.0], theta])
    if at_set_point:
        X0 = at_rest
    else:
        X0 = np.concatenate([_initial_pose(initial_pose), [0.0, 0.0], THETA0_THESIS])
    rate = float(np.abs(np.linalg.eigvals(reduced_linearization(sys, at_rest).A)).max())
    method = "Radau" if rate > STIFF_RATE else "RK45"
    return {"sys": sys, "timepts": timepts, "inputs": inputs, "X0": X0,
            "solve_ivp_kwargs": {"method": method, **SOLVE_IVP_KWARGS}}


def _compiled(prob: dict[str, Any], runs: int = 1):
    """The problem's loop compiled once, on the engine of ``$ADAPTCTL_ENGINE`` as
    :func:`adaptctl.analysis.simulate` chooses it.  ``runs > 1`` (the scenario simulates loops of
    this structure again and again, and they share one compiled module) counts as a long run for
    ``auto``; one run is weighed by its expected evaluations."""
    if "compiled" not in prob:
        engine = os.environ.get("ADAPTCTL_ENGINE", "compiled")
        calls = None if runs > 1 else expected_evaluations(prob["timepts"],
                                                             prob["solve_ivp_kwargs"], False)
        prob["compiled"] = compile_system(prob["sys"], engine=engine, evaluations=calls)
    return prob["compiled"]


def _solve(prob: dict[str, Any], inputs: np.ndarray | None = None) -> control.TimeResponseData:
    return simulate_five_bar(_compiled(prob), prob["timepts"],
                             prob["inputs"] if inputs is None else inputs, prob["X0"],
                             states=(0, 1), return_states=True,
                             solve_ivp_kwargs=prob["solve_ivp_kwargs"])


def simulate(t_final: float | None = None, design: str = "add",
             gamma: float = THESIS_ROBOT_GAINS["gamma"], at_set_point: bool = False,
             **options: Any) -> control.TimeResponseData:
    """Simulate one closed loop of the scenario (see :func:`simulation_problem`).

    Outputs ``q1..q4, dq1, dq2, tau1, tau2, z1_1, z1_2``; a singular pose raises
    :class:`~adaptctl.analysis.errors.SingularConfigurationError` (:func:`adaptctl.plants.five_bar.
    simulate_five_bar`).

    Examples
    --------
    >>> res = simulate(t_final=0.2, design="plain")
    >>> res.outputs.shape
    (10, 21)
    """
    return _solve(simulation_problem(t_final, design, gamma, at_set_point, **options))


def _rms(t: np.ndarray, z: np.ndarray) -> float:
    if t.size < 2 or not t[-1] > t[0]:
        raise ValueError(f"an RMS needs an interval of positive length, got the samples {t}")
    return float(np.sqrt(trapezoid(np.sum(z**2, axis=0), t) / (t[-1] - t[0])))


def l2_evidence(
    design: str = "add",
    gamma: float = THESIS_ROBOT_GAINS["gamma"],
    t_final: float | None = None,
    **options: Any,
) -> dict[str, Any]:
    """Worst-case L2 gain ``d -> z_1`` of one design from zero storage (module docstring).

    Parameters
    ----------
    design, gamma, t_final, **options
        As for :func:`simulation_problem` (``disturbance``, ``amplitude``, ``omega``,
        ``window``, ``dt``); every member of the family spans ``[0, t_final]``, on a grid of
        step ``L2_DT`` (or ``dt`` if larger) with the tolerances ``L2_TOLERANCES``.

    Returns
    -------
    dict
        ``l2_gain`` (the largest ratio), ``l2_gain_by_signal``, ``worst_signal``,
        ``l2_gain_linearized`` (certified H-infinity bound of the linearisation),
        ``l2_gain_linearized_lower`` (its attained lower bound) and ``omega_peak`` (rad/s).

    Examples
    --------
    >>> ev = l2_evidence("plain", t_final=0.5, window=(0.1, 0.4))
    >>> sorted(ev["l2_gain_by_signal"])
    ['chirp', 'noise', 'sines', 'steps', 'worst_direction']
    >>> bool(ev["l2_gain"] <= ev["l2_gain_linearized"] * 1.05)
    True
    """
    options["dt"] = max(L2_DT, float(options.get("dt", DT)))
    prob = simulation_problem(t_final, design, gamma, at_set_point=True, **options)
    prob["solve_ivp_kwargs"].update(L2_TOLERANCES)
    t, sines = prob["timepts"], prob["inputs"]
    lin = reduced_linearization(prob["sys"], prob["X0"], outputs=["z1_1", "z1_2"])
    bound = hinf_bound(lin)
    # the peak frequency of the linearisation (0: a constant in the worst direction); a peak
    # at infinity (the feedthrough) is approached by the top of the chirp band
    omega = float(bound.omega_peak) if np.isfinite(bound.omega_peak) else CHIRP_BAND[1]
    amp = np.abs(np.asarray(sines_amplitude(options, sines.shape[0]), dtype=float))
    family = {"sines": sines, **disturbance_family(t, amp, seed=NOISE_SEED),
              "worst_direction": worst_direction_signal(lin, omega, t, float(amp.max()))}
    _compiled(prob, runs=len(family))
    ratios = {}
    for name, d in family.items():
        if not np.any(d):
            continue                      # e.g. the sines' window lies beyond the horizon
        res = _solve(prob, d)
        ratios[name] = l2_gain(res.time, d, res.outputs[8:10])
    worst = max(ratios, key=ratios.get)
    return {"l2_gain": ratios[worst], "l2_gain_by_signal": ratios, "worst_signal": worst,
            "l2_gain_linearized": float(bound.gamma),
            "l2_gain_linearized_lower": float(bound.gamma_lower), "omega_peak": omega}


def sines_amplitude(options: dict[str, Any], m: int) -> tuple[float, ...]:
    """Channel amplitudes of the scenario's sines: ``options["amplitude"]`` or ``AMPLITUDE[:m]``.

    Examples
    --------
    >>> sines_amplitude({}, 2)
    (1.0, 0.8)
    """
    return tuple(float(a) for a in options.get("amplitude", AMPLITUDE[:m]))


def is_bounded(response: control.TimeResponseData) -> bool:
    """True if the run's states and outputs are finite and its torques within ``TORQUE_LIMIT``.

    Examples
    --------
    >>> res = simulate(t_final=0.1, design="plain")
    >>> is_bounded(res)
    True
    """
    return bool(np.all(np.isfinite(response.states)) and np.all(np.isfinite(response.outputs))
                and np.abs(response.outputs[6:8]).max() <= TORQUE_LIMIT)


def verdicts(add: dict[str, Any], gamma: float) -> dict[str, bool]:
    """The checks of ADD's metrics against ``gamma``; none passes unless the run is bounded.

    Examples
    --------
    >>> m = {"bounded": False, "l2_gain": 0.0, "l2_gain_linearized": 0.0,
    ...      "dissipation": {"slack": 1.0}}
    >>> any(verdicts(m, 0.1).values())
    False
    """
    ok = bool(add["bounded"])
    return {
        "add_bounded": ok,
        "add_l2_gain_le_gamma": ok and add["l2_gain"] <= gamma,
        "add_l2_gain_linearized_le_gamma": ok and add["l2_gain_linearized"] <= gamma,
        "add_dissipation_slack_nonnegative": ok and add["dissipation"]["slack"] >= 0.0,
    }


def _main_metrics(main: control.TimeResponseData, design: str, gamma: float,
                  window: tuple[float, float], disturbance: str) -> dict[str, Any]:
    t = main.time
    z1 = main.outputs[8:10]
    tau = main.outputs[6:8]
    d = main.inputs.reshape(-1, t.size)
    on = (t >= window[0]) & (t <= window[1])
    x0 = main.states[:, 0]
    theta = FiveBarParameters().theta
    V0 = robot_storage(FiveBarModel(), x0[:2], x0[2:4], x0[4:], theta, QD_THESIS[:2])
    int_z = float(trapezoid(np.sum(z1**2, axis=0), t))
    int_d = float(gamma**2 * trapezoid(np.sum(d**2, axis=0), t))
    max_tau = float(np.abs(tau).max())
    return {
        "rms_error": _rms(t, z1),
        "rms_error_disturbance": _rms(t[on], z1[:, on]),
        "max_abs_tau": max_tau,
        "first_abs_tau": float(np.abs(tau[:, 0]).max()),
        "bounded": is_bounded(main),
        "dissipation": {"int_z1_sq": int_z, "gamma_sq_int_d_sq": int_d, "V0": V0,
                        "slack": int_d + V0 - int_z},
    }


def _design_metrics(design: str, gamma: float, t_final: float, disturbance: str,
                    initial_pose: ArrayLike | None, options: dict[str, Any]) -> dict[str, Any]:
    window = tuple(options.get("window", WINDOW))
    prob = simulation_problem(t_final, design, gamma, disturbance=disturbance,
                              initial_pose=initial_pose, **dict(options))
    _compiled(prob, runs=2)                   # the evidence below runs the same structure
    main = _solve(prob)
    metrics = _main_metrics(main, design, gamma, window, disturbance)
    metrics.update(l2_evidence(design, gamma, t_final, disturbance=disturbance, **options))
    return {"metrics": metrics, "main": main}


def sweep_gammas(
    gammas: tuple[float, ...] = GAMMA_SWEEP,
    t_final: float = T_FINAL,
    disturbance: str = "active",
    initial_pose: ArrayLike | None = None,
    plain: dict[str, Any] | None = None,
    known: dict[float, dict[str, Any]] | None = None,
    **options: Any,
) -> dict[str, Any]:
    """ADD's worst-case evidence and torques for each ``gamma``; the plain design's once.

    ``plain`` and ``known`` (metrics by ``gamma``) reuse results already computed.

    Returns
    -------
    dict
        ``gamma`` (list); ``add``: lists ``l2_gain``, ``l2_gain_linearized``, ``max_abs_tau``,
        ``first_abs_tau``, ``bounded``, ``below_gamma`` (bounded and both gains ``<= gamma``);
        ``plain``: ``l2_gain``, ``l2_gain_linearized``, ``max_abs_tau``, ``first_abs_tau``
        (numbers: the design has no ``gamma``) and ``below_gamma`` (list).

    Examples
    --------
    >>> sw = sweep_gammas((0.002,), t_final=0.4, window=(0.1, 0.3))
    >>> sw["add"]["below_gamma"], sw["plain"]["below_gamma"]    # plain: 1/76 > 0.002
    ([True], [False])
    """
    gammas = tuple(_check_gamma(g) for g in gammas)
    known = dict(known or {})
    if plain is None:
        plain = _design_metrics("plain", gammas[0], t_final, disturbance, initial_pose,
                                options)["metrics"]
    keys = ("l2_gain", "l2_gain_linearized", "max_abs_tau", "first_abs_tau", "bounded")
    add: dict[str, list] = {k: [] for k in keys}
    for g in gammas:
        m = known.get(g) or _design_metrics("add", g, t_final, disturbance, initial_pose,
                                            options)["metrics"]
        for k in keys:
            add[k].append(m[k])
    add["below_gamma"] = [bool(b and lg <= g and ll <= g) for g, b, lg, ll in zip(
        gammas, add["bounded"], add["l2_gain"], add["l2_gain_linearized"], strict=True)]
    plain_out = {k: plain[k] for k in keys}
    plain_out["below_gamma"] = [bool(plain["bounded"] and plain["l2_gain"] <= g)
                                for g in gammas]
    return {"gamma": list(gammas), "add": add, "plain": plain_out}


def _finite(value: Any, path: str = "metrics") -> Any:
    """``value`` with every float checked finite (JSON has no NaN/inf)."""
    if isinstance(value, dict):
        return {k: _finite(v, f"{path}.{k}") for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v, f"{path}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{path} is {value}: a metric must be a finite number")
    return value


def run(t_final: float = T_FINAL, gamma: float = THESIS_ROBOT_GAINS["gamma"],
        disturbance: str = "active", gamma_sweep: bool = False,
        initial_pose: ArrayLike | None = None, **options: Any) -> ScenarioResult:
    """Run both designs (initial-pose runs and the L2 evidence), optionally the ``gamma`` sweep.

    Parameters
    ----------
    t_final : float
        Horizon of every run (s).
    gamma : float
        ADD attenuation level, in ``GAMMA_RANGE``.
    disturbance : {"active", "all"}
        Disturbance channels.
    gamma_sweep : bool
        Also run ``GAMMA_SWEEP``.
    initial_pose : array_like, optional
        Active angles (rad) of the initial-pose runs (default the thesis's).
    **options
        ``amplitude``, ``omega``, ``window``, ``dt`` (:func:`simulation_problem`).

    Examples
    --------
    >>> SCENARIO.name, SCENARIO.run is run
    ('robot-add', True)
    """
    sweep_on = bool(gamma_sweep)
    gamma = _check_gamma(gamma)
    disturbance = _check_disturbance(disturbance)
    window = tuple(options.get("window", WINDOW))
    if not t_final > window[0]:
        raise ValueError(
            f"t_final must exceed the disturbance onset {window[0]} s, got {t_final}"
        )
    results = {d: _design_metrics(d, gamma, t_final, disturbance, initial_pose, options)
               for d in DESIGNS}
    metrics = {d: r["metrics"] for d, r in results.items()}
    mains = {d: r["main"] for d, r in results.items()}
    add = metrics["add"]
    checks = verdicts(add, gamma)
    pose = _initial_pose(initial_pose)
    payload: dict[str, Any] = {
        "scenario": "robot-add", "gamma": gamma, "disturbance": disturbance,
        "initial_pose_deg": np.rad2deg(pose).tolist(), "designs": metrics, "checks": checks}
    sweep = None
    if sweep_on:
        sweep = sweep_gammas(GAMMA_SWEEP, t_final, disturbance, initial_pose,
                            plain=metrics["plain"], known={gamma: add}, **options)
        payload["sweep"] = sweep
    payload = _finite(payload)
    lines = [f"robot-add: five-bar robot, gamma = {gamma}, disturbance on the {disturbance} "
             f"joints, horizon {t_final} s, sines on {window[0]}..{window[1]} s, initial pose "
             f"{np.round(np.rad2deg(pose), 3).tolist()} deg"]
    lines.append(f"{'design':8s} {'rms_error':>11s} {'rms_err_dist':>12s} {'max|tau|':>10s} "
                 f"{'|tau(0)|':>10s} {'L2 gain':>10s} {'L2 lin':>10s} {'worst':>15s} "
                 f"{'slack':>9s} bounded")
    for design in DESIGNS:
        m = metrics[design]
        lines.append(f"{design:8s} {m['rms_error']:11.4e} {m['rms_error_disturbance']:12.4e} "
                     f"{m['max_abs_tau']:10.4g} {m['first_abs_tau']:10.4g} {m['l2_gain']:10.4e} "
                     f"{m['l2_gain_linearized']:10.4e} {m['worst_signal']:>15s} "
                     f"{m['dissipation']['slack']:9.3g} {m['bounded']}")
    if not add["bounded"]:
        lines.append(f"ADD run NOT BOUNDED (max |tau| = {add['max_abs_tau']:.3g} N m > "
                     f"{TORQUE_LIMIT:g}): no verdict")
    else:
        ok = checks["add_l2_gain_le_gamma"] and checks["add_l2_gain_linearized_le_gamma"]
        lines.append(f"ADD worst-case L2 gain {add['l2_gain']:.4g} (linearised "
                     f"{add['l2_gain_linearized']:.4g}) {'<=' if ok else '>'} gamma = {gamma}")
    if sweep is not None:
        lines.append(f"{'gamma':>8s} {'ADD L2':>10s} {'ADD lin':>10s} {'max|tau|':>10s} "
                     f"{'|tau(0)|':>10s} {'ADD<=g':>7s} {'plain<=g':>8s}")
        for k, g in enumerate(sweep["gamma"]):
            a = sweep["add"]
            lines.append(f"{g:8g} {a['l2_gain'][k]:10.3e} {a['l2_gain_linearized'][k]:10.3e} "
                         f"{a['max_abs_tau'][k]:10.3g} {a['first_abs_tau'][k]:10.3g} "
                         f"{str(a['below_gamma'][k]):>7s} "
                         f"{str(sweep['plain']['below_gamma'][k]):>8s}")
        lines.append(f"plain: L2 gain {sweep['plain']['l2_gain']:.3e} (linearised "
                     f"{sweep['plain']['l2_gain_linearized']:.3e}) at every gamma")

    def plot(outdir: Path) -> list[Path]:
        paths = _plot(mains, Path(outdir), gamma, window)
        if sweep is not None:
            paths += _plot_sweep(sweep, Path(outdir))
        return paths

    return ScenarioResult(metrics=payload, summary="\n".join(lines), plot=plot)


def _plot(mains: dict[str, control.TimeResponseData], outdir: Path, gamma: float,
          window: tuple[float, float]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    t = mains["add"].time
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for k in range(mains["add"].inputs.shape[0]):
        ax.plot(t, mains["add"].inputs[k], label=f"d{k + 1}")
    ax.set(xlabel="t [s]", ylabel="torque [N m]", title="Disturbance torques")
    ax.legend()
    ax.grid(True)
    paths.append(outdir / "robot_add_disturbance.png")
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)
    panels = (("torques", (6, 7), "tau{} [N m]", "Control torques"),
              ("errors", (8, 9), "q{} - q{}d [rad]", "Joint errors"),
              ("velocities", (4, 5), "dq{} [rad/s]", "Joint velocities"))
    styles = {"add": ("-", f"ADD (4-36), gamma={gamma}"), "plain": ("--", "plain (4-38)")}
    for key, rows, ylabel, title in panels:
        fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        for j, (ax, row) in enumerate(zip(axes, rows, strict=True)):
            for design, res in mains.items():
                ls, label = styles[design]
                ax.plot(res.time, res.outputs[row], ls, label=label)
            ax.set_ylabel(ylabel.format(j + 1, j + 1))
            ax.grid(True)
        axes[0].set_title(title)
        axes[0].legend()
        axes[1].set_xlabel("t [s]")
        paths.append(outdir / f"robot_add_{key}.png")
        fig.tight_layout()
        fig.savefig(paths[-1], dpi=100)
        # the disturbance response is tiny next to the 90-degree initial transient: zoom
        start = window[0] - 0.5
        on = t >= start
        for ax, row in zip(axes, rows, strict=True):
            lo = min(res.outputs[row][on].min() for res in mains.values())
            hi = max(res.outputs[row][on].max() for res in mains.values())
            pad = 0.1 * (hi - lo) + 1e-9
            ax.set_xlim(start, t[-1])
            ax.set_ylim(lo - pad, hi + pad)
        axes[0].set_title(f"{title} (from t = {start:g} s)")
        paths.append(outdir / f"robot_add_{key}_window.png")
        fig.savefig(paths[-1], dpi=100)
        plt.close(fig)
    return paths


def _plot_sweep(sweep: dict[str, Any], outdir: Path) -> list[Path]:
    """Gains and torques against ``gamma`` (log-log), with the line ``gain = gamma``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = np.asarray(sweep["gamma"])
    add, plain = sweep["add"], sweep["plain"]
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.loglog(g, g, "k:", label="gain = gamma")
    ax.loglog(g, add["l2_gain"], "o-", label="ADD (4-36): worst-case L2 gain")
    ax.loglog(g, add["l2_gain_linearized"], "s--", label="ADD: H-inf of the linearisation")
    ax.loglog(g, np.full(g.shape, plain["l2_gain"]), "^-", label="plain (4-38): worst-case L2")
    ax.loglog(g, np.full(g.shape, plain["l2_gain_linearized"]), "v--",
              label="plain: H-inf of the linearisation")
    ax.set(xlabel="gamma", ylabel="L2 gain d -> z_1", title="Worst-case L2 gain against gamma")
    ax.legend(fontsize="small")
    ax.grid(True, which="both")
    paths = [outdir / "robot_add_gain_vs_gamma.png"]
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.loglog(g, add["max_abs_tau"], "o-", label="ADD: peak |tau|")
    ax.loglog(g, add["first_abs_tau"], "s--", label="ADD: |tau(0)|")
    ax.loglog(g, np.full(g.shape, plain["max_abs_tau"]), "^-", label="plain: peak |tau|")
    ax.set(xlabel="gamma", ylabel="torque [N m]",
           title="Peak torque against gamma (the price of a small gamma)")
    ax.legend(fontsize="small")
    ax.grid(True, which="both")
    paths.append(outdir / "robot_add_torque_vs_gamma.png")
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)
    return paths


def _gamma_arg(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):                 # nan, inf and overflowing literals (1e999)
        raise argparse.ArgumentTypeError(f"gamma must be finite and positive, got {text}")
    try:
        return _check_gamma(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _pose_arg(text: str) -> np.ndarray:
    try:
        values = [float(v) for v in text.replace(" ", "").split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected Q1,Q2 in degrees, got {text!r}") from None
    if len(values) != 2:
        raise argparse.ArgumentTypeError(f"expected two angles Q1,Q2 in degrees, got {text!r}")
    try:
        return _initial_pose(np.deg2rad(values))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--gamma``, ``--disturbance``, ``--gamma-sweep``, ``--initial-pose``."""
    default = THESIS_ROBOT_GAINS["gamma"]
    lo, hi = GAMMA_RANGE
    parser.add_argument("--gamma", type=_gamma_arg, default=default, metavar="G",
                        help=f"ADD attenuation level in [{lo:g}, {hi:g}] (default {default:g})")
    parser.add_argument("--disturbance", choices=DISTURBANCES, default="active",
                        help="disturbance channels: the actuated joints, as in the thesis "
                             "(default), or all four joints")
    parser.add_argument("--gamma-sweep", action="store_true",
                        help=f"also run gamma in {', '.join(f'{g:g}' for g in GAMMA_SWEEP)}")
    parser.add_argument("--initial-pose", type=_pose_arg, default=None, metavar="Q1,Q2",
                        help="active angles (deg) to start from (default the thesis's 0,0)")


SCENARIO = Scenario(
    name="robot-add",
    summary="five-bar robot: adaptive almost disturbance decoupling vs plain backstepping",
    run=run,
    add_arguments=add_arguments,
    report_options={"t_final": 8.0, "gamma_sweep": True},
    papers="Abareghi (2015): Table 4-1, eqs. (4-1)-(4-4), (4-27)-(4-38), Definition 3.1",
    order=50,
)
