"""Figures of the ``robot-add`` scenario: the runs of both designs and the ``gamma`` sweep.

:func:`plot_runs` draws the disturbance torques and, for both designs, the control torques,
joint errors and velocities (each once over the run and once zoomed on the disturbance window);
:func:`plot_sweep` draws the worst-case L2 gains and the torques against ``gamma``.  Both write
PNG files into ``outdir`` and return their paths; matplotlib is imported only when they run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import control
import numpy as np

__all__ = ["plot_runs", "plot_sweep"]


def plot_runs(mains: dict[str, control.TimeResponseData], outdir: Path, gamma: float,
              window: tuple[float, float]) -> list[Path]:
    """The disturbance and, per panel, both designs' torques, errors and velocities.

    Parameters
    ----------
    mains : dict
        The initial-pose responses by design (``"add"``, ``"plain"``), outputs ``q1..q4, dq1,
        dq2, tau1, tau2, z1_1, z1_2``.
    outdir : Path
        Existing folder for the PNG files.
    gamma : float
        ADD's attenuation level (for the legend).
    window : (float, float)
        The disturbance window; the ``*_window.png`` figures start half a second before it.

    Returns
    -------
    list of Path

    Examples
    --------
    >>> from adaptctl.scenarios.robot_add_problem import simulate
    >>> mains = {d: simulate(t_final=0.2, design=d) for d in ("add", "plain")}
    >>> [p.name for p in plot_runs(mains, Path("."), 0.1, (0.1, 0.2))][:2]
    ['robot_add_disturbance.png', 'robot_add_torques.png']
    """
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


def plot_sweep(sweep: dict[str, Any], outdir: Path) -> list[Path]:
    """Gains and torques against ``gamma`` (log-log), with the line ``gain = gamma``.

    ``sweep`` is the result of :func:`adaptctl.scenarios.robot_add_evidence.sweep_gammas`.

    Examples
    --------
    >>> sweep = {"gamma": [0.1, 0.01],
    ...          "add": {"l2_gain": [0.01, 1e-4], "l2_gain_linearized": [0.01, 1e-4],
    ...                  "max_abs_tau": [1e3, 1e5], "first_abs_tau": [1e3, 1e5]},
    ...          "plain": {"l2_gain": 0.013, "l2_gain_linearized": 0.013, "max_abs_tau": 200.0}}
    >>> [p.name for p in plot_sweep(sweep, Path("."))]
    ['robot_add_gain_vs_gamma.png', 'robot_add_torque_vs_gamma.png']
    """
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
