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
engine the library chooses (:func:`adaptctl.analysis.compile_system` with ``engine=None``, the
default of :func:`adaptctl.analysis.simulate`; the numba engine, or ``auto`` when the runs repay
the compilation, integrates with the compiled RK45 and Radau over the kernels of
:mod:`adaptctl.mrac.disturbance_decoupling.kernels`): the scenario describes its runs and never
picks an engine itself.

``gamma`` is accepted in ``GAMMA_RANGE`` (``[1e-4, 1e3]``), by the library's one check
:func:`adaptctl.mrac.disturbance_decoupling.robot.check_gamma`, here and in ``--gamma`` alike.

Modules
-------
This module is the entry point (:func:`run` and the command-line arguments); the parts are
:mod:`~adaptctl.scenarios.robot_add_problem` (set-up: plant, controller, disturbance, time grid,
initial pose, :func:`simulation_problem`, :func:`simulate`),
:mod:`~adaptctl.scenarios.robot_add_evidence` (metrics, L2 evidence, verdicts, the ``gamma``
sweep) and :mod:`~adaptctl.scenarios.robot_add_plots` (figures).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from adaptctl.mrac.disturbance_decoupling import THESIS_ROBOT_GAINS
from adaptctl.mrac.disturbance_decoupling.robot import GAMMA_RANGE, check_gamma
from adaptctl.scenarios import Scenario, ScenarioResult
from adaptctl.scenarios.robot_add_evidence import (
    GAMMA_SWEEP,
    TORQUE_LIMIT,
    design_metrics,
    is_bounded,
    l2_evidence,
    sweep_gammas,
    verdicts,
)
from adaptctl.scenarios.robot_add_plots import plot_runs, plot_sweep
from adaptctl.scenarios.robot_add_problem import (
    DESIGNS,
    DISTURBANCES,
    T_FINAL,
    WINDOW,
    check_disturbance,
    checked_initial_pose,
    disturbance_torque,
    simulate,
    simulation_problem,
)

__all__ = ["SCENARIO", "GAMMA_SWEEP", "disturbance_torque", "simulate", "simulation_problem",
           "l2_evidence", "sweep_gammas", "is_bounded", "verdicts", "run"]


def _finite(value: Any, path: str = "metrics") -> Any:
    """``value`` with every float checked finite (JSON has no NaN/inf)."""
    if isinstance(value, dict):
        return {k: _finite(v, f"{path}.{k}") for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v, f"{path}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{path} is {value}: a metric must be a finite number")
    return value


def _summary(payload: dict[str, Any], t_final: float, window: tuple[float, float],
             pose: np.ndarray) -> str:
    """The text of ``adaptctl run robot-add``: one line per design, the verdict, the sweep."""
    gamma, disturbance = payload["gamma"], payload["disturbance"]
    metrics, checks, sweep = payload["designs"], payload["checks"], payload.get("sweep")
    add = metrics["add"]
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
    return "\n".join(lines)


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
    gamma = check_gamma(gamma)
    disturbance = check_disturbance(disturbance)
    window = tuple(options.get("window", WINDOW))
    if not t_final > window[0]:
        raise ValueError(
            f"t_final must exceed the disturbance onset {window[0]} s, got {t_final}"
        )
    results = {d: design_metrics(d, gamma, t_final, disturbance, initial_pose, options)
               for d in DESIGNS}
    metrics = {d: r["metrics"] for d, r in results.items()}
    mains = {d: r["main"] for d, r in results.items()}
    checks = verdicts(metrics["add"], gamma)
    pose = checked_initial_pose(initial_pose)
    payload: dict[str, Any] = {
        "scenario": "robot-add", "gamma": gamma, "disturbance": disturbance,
        "initial_pose_deg": np.rad2deg(pose).tolist(), "designs": metrics, "checks": checks}
    sweep = None
    if sweep_on:
        sweep = sweep_gammas(GAMMA_SWEEP, t_final, disturbance, initial_pose,
                             plain=metrics["plain"], known={gamma: metrics["add"]}, **options)
        payload["sweep"] = sweep
    payload = _finite(payload)

    def plot(outdir: Path) -> list[Path]:
        paths = plot_runs(mains, Path(outdir), gamma, window)
        if sweep is not None:
            paths += plot_sweep(sweep, Path(outdir))
        return paths

    return ScenarioResult(metrics=payload, summary=_summary(payload, t_final, window, pose),
                          plot=plot)


def _gamma_arg(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):                 # nan, inf and overflowing literals (1e999)
        raise argparse.ArgumentTypeError(f"gamma must be finite and positive, got {text}")
    try:
        return check_gamma(value)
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
        return checked_initial_pose(np.deg2rad(values))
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
