"""``robot-add``: five-bar robot, ADD controller (4-36) vs plain adaptive backstepping (4-38).

Reproduces the comparison of Abareghi (2015), Section 4.6: the five-bar parallel robot of
Table 4-1 starts at the thesis's pose ``Q0_THESIS`` with its estimate ``THETA0_THESIS`` and is
driven to the set point ``QD_THESIS`` (active joints, a quarter turn from the start) by

* ``add``: the adaptive almost-disturbance-decoupling controller (4-36), attenuation ``gamma``,
  and
* ``plain``: the adaptive backstepping controller (4-38) (no attenuation term),

both with the thesis's gains (:data:`mrac.disturbance_decoupling.THESIS_ROBOT_GAINS`).  The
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
continuous at both ends), acting on all four joints (on the passive joints it enters the
reduced model through ``W^T``).  All of it is a parameter of :func:`disturbance_torque`.

Metrics (per design)
--------------------
``rms_error``: ``sqrt(mean_t |q_a - q_d|^2)`` (rad) over the run; ``rms_error_disturbance``: the
same over the disturbance window; ``max_abs_tau``: the largest motor torque (N m);
``l2_gain``: ``sqrt(int |z_1|^2 / int |d|^2)`` in a second run that starts *at* the set point,
at rest, with ``Theta^(0) = Theta`` (zero storage, as Definition 3.1 requires), under the same
disturbance.  For ``add`` the theory guarantees ``l2_gain <= gamma``.

Simulation: the closed loop is one system (:func:`mrac.disturbance_decoupling.
robot_closed_loop`) whose right-hand side is the robot's lambdified closed-form terms,
integrated by :func:`analysis.simulation.simulate`; the ADD term makes it stiff for small
``gamma``, so the implicit ``Radau`` method is used for ``add`` (``RK45`` for ``plain``).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import trapezoid

from adaptctl.argtypes import positive_float
from adaptctl.scenarios import Scenario, ScenarioResult
from analysis import l2_gain
from analysis.simulation import simulate as simulate_system
from mrac.disturbance_decoupling import THESIS_ROBOT_GAINS, robot_closed_loop
from plants.five_bar import Q0_THESIS, QD_THESIS, THETA0_THESIS, FiveBarModel, FiveBarParameters

__all__ = ["SCENARIO", "disturbance_torque", "simulate", "simulation_problem", "run"]

T_FINAL = 10.0
DT = 0.01
WINDOW = (2.0, 6.0)
AMPLITUDE = (1.0, 0.8, 0.3, 0.3)
OMEGA = (2 * np.pi, np.pi, 2 * np.pi, np.pi)
DESIGNS = ("add", "plain")
#: ADD's term W^T W z_2 / (4 gamma^2) makes its loop stiff (implicit Radau); plain is not (RK45).
#: ``max_step`` keeps the solver from stepping over the onset of the (sampled) disturbance from
#: an exact equilibrium, where the error estimate is zero and the step would grow unchecked.
SOLVE_IVP_KWARGS = {"add": {"method": "Radau", "rtol": 1e-6, "atol": 1e-8, "max_step": 0.05},
                    "plain": {"method": "RK45", "rtol": 1e-6, "atol": 1e-8, "max_step": 0.05}}


def disturbance_torque(
    timepts: ArrayLike,
    amplitude: ArrayLike = AMPLITUDE,
    omega: ArrayLike = OMEGA,
    window: tuple[float, float] = WINDOW,
) -> np.ndarray:
    """Joint disturbance torques ``d1..d4`` (shape (4, N)), zero outside ``window``.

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
    if amp.shape != (4, 1) or om.shape != (4, 1):
        raise ValueError(f"amplitude and omega must have length 4, got {amp.size} and {om.size}")
    start, stop = window
    if not stop > start:
        raise ValueError(f"window must satisfy start < stop, got {window}")
    on = (t >= start) & (t <= stop)
    return np.where(on, amp * np.sin(om * (t - start)), 0.0)


def _check_gamma(gamma: float) -> float:
    gamma = float(gamma)
    if not (np.isfinite(gamma) and gamma > 0):
        raise ValueError(f"gamma must be finite and positive, got {gamma}")
    return gamma


def simulation_problem(
    t_final: float | None = None,
    design: str = "add",
    gamma: float = THESIS_ROBOT_GAINS["gamma"],
    at_set_point: bool = False,
    **options: Any,
) -> dict[str, Any]:
    """Arguments of :func:`analysis.simulation.simulate` for one closed loop of the scenario.

    Parameters
    ----------
    t_final : float, optional
        Horizon in seconds (default ``T_FINAL``).
    design : {"add", "plain"}
    gamma : float
        Attenuation level of the ADD controller.
    at_set_point : bool
        Start at rest at the set point with ``Theta^(0) = Theta`` (the L2-gain run) instead of
        the thesis's initial pose and estimate.
    **options
        ``amplitude``, ``omega``, ``window`` of :func:`disturbance_torque`; ``dt`` (grid step,
        default ``DT``).

    Returns
    -------
    dict
        ``sys``, ``timepts``, ``inputs``, ``X0``, ``solve_ivp_kwargs``.

    Examples
    --------
    >>> prob = simulation_problem(t_final=1.0)
    >>> prob["sys"].nstates, prob["inputs"].shape, prob["X0"].shape
    (14, (4, 101), (14,))
    """
    t_final = T_FINAL if t_final is None else float(t_final)
    if not (np.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be finite and positive, got {t_final}")
    gamma = _check_gamma(gamma)
    dt = float(options.pop("dt", DT))
    unknown = set(options) - {"amplitude", "omega", "window"}
    if unknown:
        raise ValueError(f"unknown options {sorted(unknown)}")
    model = FiveBarModel()
    theta = FiveBarParameters().theta
    qd = QD_THESIS[:2]
    if design not in DESIGNS:
        raise ValueError(f"design must be 'add' or 'plain', got {design!r}")
    sys = robot_closed_loop(model, theta, qd, design=design, gamma=gamma,
                            name=f"robot_{design}")
    timepts = np.linspace(0.0, t_final, int(round(t_final / dt)) + 1)
    inputs = disturbance_torque(timepts, **options)
    if at_set_point:
        X0 = np.concatenate([qd, [0.0, 0.0], theta])
    else:
        X0 = np.concatenate([Q0_THESIS[:2], [0.0, 0.0], THETA0_THESIS])
    return {"sys": sys, "timepts": timepts, "inputs": inputs, "X0": X0,
            "solve_ivp_kwargs": dict(SOLVE_IVP_KWARGS[design])}


def simulate(t_final: float | None = None, design: str = "add",
             gamma: float = THESIS_ROBOT_GAINS["gamma"], at_set_point: bool = False,
             **options: Any) -> control.TimeResponseData:
    """Simulate one closed loop of the scenario (see :func:`simulation_problem`).

    Examples
    --------
    >>> res = simulate(t_final=0.2, design="plain")
    >>> res.outputs.shape
    (10, 21)
    """
    prob = simulation_problem(t_final, design, gamma, at_set_point, **options)
    return simulate_system(prob["sys"], prob["timepts"], prob["inputs"], prob["X0"],
                           return_states=True, solve_ivp_kwargs=prob["solve_ivp_kwargs"])


def _rms(t: np.ndarray, z: np.ndarray) -> float:
    if t.size < 2:
        return float("nan")
    return float(np.sqrt(trapezoid(np.sum(z**2, axis=0), t) / (t[-1] - t[0])))


def _metrics(main: control.TimeResponseData, l2run: control.TimeResponseData,
             window: tuple[float, float]) -> dict[str, float]:
    t = main.time
    z1 = main.outputs[8:10]
    on = (t >= window[0]) & (t <= window[1])
    return {
        "rms_error": _rms(t, z1),
        "rms_error_disturbance": _rms(t[on], z1[:, on]),
        "max_abs_tau": float(np.abs(main.outputs[6:8]).max()),
        "l2_gain": l2_gain(l2run.time, l2run.inputs, l2run.outputs[8:10]),
    }


def run(t_final: float = T_FINAL, gamma: float = THESIS_ROBOT_GAINS["gamma"],
        **options: Any) -> ScenarioResult:
    """Run both designs, the L2-gain runs, and collect metrics and plots.

    Examples
    --------
    >>> SCENARIO.name, SCENARIO.run is run
    ('robot-add', True)
    """
    gamma = _check_gamma(gamma)
    window = tuple(options.get("window", WINDOW))
    if not t_final > window[0]:
        raise ValueError(
            f"t_final must exceed the disturbance onset {window[0]} s, got {t_final}"
        )
    mains, metrics = {}, {}
    for design in DESIGNS:
        main = simulate(t_final, design, gamma, **options)
        l2run = simulate(t_final, design, gamma, at_set_point=True, **options)
        mains[design] = main
        metrics[design] = _metrics(main, l2run, window)
    payload = {"scenario": "robot-add", "gamma": gamma, "designs": metrics}
    lines = [f"robot-add: five-bar robot, gamma = {gamma}, horizon {t_final} s, "
             f"disturbance on {window[0]}..{window[1]} s"]
    lines.append(f"{'design':8s} {'rms_error':>12s} {'rms_err_dist':>12s} "
                 f"{'max|tau|':>10s} {'L2 gain':>10s} {'final |z1|':>11s}")
    for design in DESIGNS:
        m = metrics[design]
        final = float(np.abs(mains[design].outputs[8:10, -1]).max())
        lines.append(f"{design:8s} {m['rms_error']:12.4e} {m['rms_error_disturbance']:12.4e} "
                     f"{m['max_abs_tau']:10.4f} {m['l2_gain']:10.4e} {final:11.3e}")
    verdict = "<=" if metrics["add"]["l2_gain"] <= gamma else ">"
    lines.append(f"ADD empirical L2 gain {metrics['add']['l2_gain']:.4g} {verdict} "
                 f"gamma = {gamma}")

    def plot(outdir: Path) -> list[Path]:
        return _plot(mains, Path(outdir), gamma, window)

    return ScenarioResult(metrics=payload, summary="\n".join(lines), plot=plot)


def _plot(mains: dict[str, control.TimeResponseData], outdir: Path, gamma: float,
          window: tuple[float, float]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    t = mains["add"].time
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for k in range(4):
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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--gamma G``: attenuation level of the ADD controller."""
    default = THESIS_ROBOT_GAINS["gamma"]
    parser.add_argument("--gamma", type=positive_float, default=default, metavar="G",
                        help=f"ADD attenuation level gamma > 0 (default {default:g})")


SCENARIO = Scenario(
    name="robot-add",
    summary="five-bar robot: adaptive almost disturbance decoupling vs plain backstepping",
    run=run,
    add_arguments=add_arguments,
    report_options={"t_final": 8.0},
    papers="Abareghi (2015): Table 4-1, eqs. (4-1)-(4-4), (4-27)-(4-38), Definition 3.1",
    order=50,
)
