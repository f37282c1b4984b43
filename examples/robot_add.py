"""Five-bar parallel robot: adaptive almost disturbance decoupling vs plain adaptive backstepping.
===============================================================================================

The robot (``adaptctl.plants.five_bar.five_bar_robot``, Abareghi (2015), Ch. 4) and each controller
(the ADD controller (4-36) with attenuation ``gamma`` and the plain adaptive backstepping controller
(4-38)) are separate python-control systems; ``control.interconnect`` wires them by signal name
(``q1, q2, dq1, dq2`` to the controller, ``tau1, tau2`` back to the robot).  Both loops start at
rest at the set point with the exact parameter estimate (zero storage, as the L2-gain definition
requires) and receive the same disturbance torque on the actuated joints (the thesis's
``d = [d1, d2, 0, 0]``: robot and controllers built with ``disturbance="active"``, for which the
ADD term is ``z_2 / (4 gamma^2)``); the empirical L2 gain from the disturbance to the joint error
``z_1 = q_a - q_d`` must stay below ``gamma`` for ADD (Abareghi (2015), eq. (4-37)).  One signal
only bounds the gain from below: ``adaptctl run robot-add`` reports the worst case over a family
of disturbances and the H-infinity norm of the linearisation.  ``adaptctl.analysis.simulate``
integrates each interconnection.

Run:  python examples/robot_add.py
Set ADAPTCTL_EXAMPLE_SHORT=1 for a short simulation horizon; the figure goes to a temporary
directory (or to ADAPTCTL_EXAMPLE_OUTDIR).
"""

import os
import tempfile
from pathlib import Path

import control
import numpy as np
from matplotlib.figure import Figure

from adaptctl.analysis import l2_gain, simulate
from adaptctl.mrac.disturbance_decoupling import robot_add_controller, robot_plain_controller
from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel, FiveBarParameters, five_bar_robot

GAMMA = 0.1
short = bool(os.environ.get("ADAPTCTL_EXAMPLE_SHORT"))
t_final, t_on, t_off = (1.5, 0.25, 1.25) if short else (8.0, 1.0, 5.0)
t = np.linspace(0.0, t_final, int(t_final / 0.01) + 1)
# disturbance torque on the two actuated joints (N m), switched on for t_on <= t <= t_off
window = (t >= t_on) & (t <= t_off)
d = np.array([[1.0], [0.8]]) * np.sin(2 * np.pi * (t - t_on)) * window

model, theta, qd = FiveBarModel(), FiveBarParameters().theta, QD_THESIS[:2]
controllers = {
    f"ADD (4-36), gamma = {GAMMA}": robot_add_controller(model, qd, gamma=GAMMA),
    "plain backstepping (4-38)": robot_plain_controller(model, qd),
}
results = {}
for label, controller in controllers.items():
    loop = control.interconnect(
        [five_bar_robot(disturbance="active"), controller], inplist=["d1", "d2"],
        outlist=["q1", "q2", "tau1", "tau2"], ignore_outputs=["q3", "q4", "dq3", "dq4"],
        name="robot_loop",
    )
    X0 = np.concatenate([qd, [0.0, 0.0], theta])  # robot at rest at q_d, then Theta^ = Theta
    response = simulate(loop, t, d, X0, method="Radau", rtol=1e-6, atol=1e-8,
                        engine="auto")
    z1 = response.outputs[:2] - qd[:, None]
    results[label] = (z1, response.outputs[2:4])
    gain = l2_gain(t, d, z1)
    if label.startswith("ADD"):
        assert gain <= GAMMA, f"ADD exceeded its L2-gain bound: {gain} > {GAMMA}"
    print(f"{label}: empirical L2 gain d -> z_1 = {gain:.4g} (gamma = {GAMMA}), "
          f"max |tau| = {np.abs(response.outputs[2:4]).max():.3g} N m")

outdir = Path(os.environ.get("ADAPTCTL_EXAMPLE_OUTDIR") or tempfile.mkdtemp())
fig = Figure(figsize=(8, 6))
ax1, ax2 = fig.subplots(2, 1, sharex=True)
for label, (z1, tau) in results.items():
    ax1.plot(t, np.rad2deg(np.linalg.norm(z1, axis=0)), label=label)
    ax2.plot(t, tau[0], label=f"tau1, {label}")
ax1.set_ylabel("|q_a - q_d| [deg]")
ax1.legend()
ax2.set_ylabel("motor torque [N m]")
ax2.set_xlabel("t [s]")
ax2.legend(fontsize="small")
fig.tight_layout()
fig.savefig(outdir / "robot_add.png")
print("figure written to", outdir / "robot_add.png")
