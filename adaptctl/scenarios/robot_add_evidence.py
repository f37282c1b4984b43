"""Evidence of the ``robot-add`` scenario: metrics, worst-case L2 evidence, verdicts, gamma sweep.

Each design's initial-pose run gives the metrics of :func:`design_metrics` (RMS errors, torques,
the dissipation inequality that (4-37) guarantees for ADD); :func:`l2_evidence` measures the
worst-case L2 gain ``d -> z_1`` from zero storage (Definition 3.1) over the disturbance family of
:mod:`adaptctl.mrac.disturbance_decoupling.evidence` and bounds the linearisation's
H-infinity norm; :func:`verdicts` checks ADD against ``gamma`` and :func:`sweep_gammas` repeats
the evidence over ``GAMMA_SWEEP``.  The quantities are described in
:mod:`adaptctl.scenarios.robot_add`.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import trapezoid

from adaptctl.analysis import hinf_bound, l2_gain
from adaptctl.mrac.disturbance_decoupling import THESIS_ROBOT_GAINS, robot_storage
from adaptctl.mrac.disturbance_decoupling.evidence import (
    CHIRP_BAND,
    disturbance_family,
    reduced_linearization,
    worst_direction_signal,
)
from adaptctl.mrac.disturbance_decoupling.robot import check_gamma
from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel, FiveBarParameters
from adaptctl.scenarios.robot_add_problem import (
    DT,
    T_FINAL,
    WINDOW,
    compiled_loop,
    simulation_problem,
    sines_amplitude,
    solve,
)

__all__ = ["GAMMA_SWEEP", "TORQUE_LIMIT", "NOISE_SEED", "L2_DT", "L2_TOLERANCES",
           "l2_evidence", "is_bounded", "verdicts", "design_metrics", "sweep_gammas"]

#: attenuation levels of ``--gamma-sweep``
GAMMA_SWEEP = (0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002)
#: a run whose torques exceed this (N m) is reported as not bounded
TORQUE_LIMIT = 1e9
#: seed of the band-limited noise of the L2 family
NOISE_SEED = 2015
#: the L2 family: grid step (s) and tolerances (the ratios need about three digits; the errors
#: z_1 are ~1e-3 rad for 1 N m)
L2_DT = 0.02
L2_TOLERANCES = {"rtol": 1e-5, "atol": 1e-8}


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
    """Worst-case L2 gain ``d -> z_1`` of one design from zero storage (Definition 3.1).

    Parameters
    ----------
    design, gamma, t_final, **options
        As for :func:`~adaptctl.scenarios.robot_add_problem.simulation_problem`
        (``disturbance``, ``amplitude``, ``omega``, ``window``, ``dt``); every member of the
        family spans ``[0, t_final]``, on a grid of step ``L2_DT`` (or ``dt`` if larger) with
        the tolerances ``L2_TOLERANCES``.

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
    compiled_loop(prob, reused=True)          # one compiled loop for every member
    ratios = {}
    for name, d in family.items():
        if not np.any(d):
            continue                      # e.g. the sines' window lies beyond the horizon
        res = solve(prob, d)
        ratios[name] = l2_gain(res.time, d, res.outputs[8:10])
    worst = max(ratios, key=ratios.get)
    return {"l2_gain": ratios[worst], "l2_gain_by_signal": ratios, "worst_signal": worst,
            "l2_gain_linearized": float(bound.gamma),
            "l2_gain_linearized_lower": float(bound.gamma_lower), "omega_peak": omega}


def is_bounded(response: control.TimeResponseData) -> bool:
    """True if the run's states and outputs are finite and its torques within ``TORQUE_LIMIT``.

    Examples
    --------
    >>> from adaptctl.scenarios.robot_add_problem import simulate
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


def _main_metrics(main: control.TimeResponseData, gamma: float,
                  window: tuple[float, float]) -> dict[str, Any]:
    """Metrics of an initial-pose run; ``dissipation`` holds the terms of (4-37) integrated,
    with the storage ``V(0)`` (4-32)."""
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


def design_metrics(design: str, gamma: float, t_final: float, disturbance: str,
                   initial_pose: ArrayLike | None, options: dict[str, Any]) -> dict[str, Any]:
    """One design's initial-pose run and its metrics, with its :func:`l2_evidence`.

    Returns
    -------
    dict
        ``metrics`` (the payload of the design) and ``main`` (the initial-pose response).

    Examples
    --------
    >>> r = design_metrics("plain", 0.1, 0.4, "active", None, {"window": (0.1, 0.3)})
    >>> r["metrics"]["bounded"], r["main"].outputs.shape
    (True, (10, 41))
    """
    window = tuple(options.get("window", WINDOW))
    prob = simulation_problem(t_final, design, gamma, disturbance=disturbance,
                              initial_pose=initial_pose, **dict(options))
    compiled_loop(prob, reused=True)          # the evidence below runs the same structure
    main = solve(prob)
    metrics = _main_metrics(main, gamma, window)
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
    gammas = tuple(check_gamma(g) for g in gammas)
    known = dict(known or {})
    if plain is None:
        plain = design_metrics("plain", gammas[0], t_final, disturbance, initial_pose,
                               options)["metrics"]
    keys = ("l2_gain", "l2_gain_linearized", "max_abs_tau", "first_abs_tau", "bounded")
    add: dict[str, list] = {k: [] for k in keys}
    for g in gammas:
        m = known.get(g) or design_metrics("add", g, t_final, disturbance, initial_pose,
                                           options)["metrics"]
        for k in keys:
            add[k].append(m[k])
    add["below_gamma"] = [bool(b and lg <= g and ll <= g) for g, b, lg, ll in zip(
        gammas, add["bounded"], add["l2_gain"], add["l2_gain_linearized"], strict=True)]
    plain_out = {k: plain[k] for k in keys}
    plain_out["below_gamma"] = [bool(plain["bounded"] and plain["l2_gain"] <= g)
                                for g in gammas]
    return {"gamma": list(gammas), "add": add, "plain": plain_out}
