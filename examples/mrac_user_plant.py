"""MRAC for your own plant: ``design_mrac`` on a 2x2 process model that is not the 747.
====================================================================================

A coupled two-tank-like model ``x' = A x + B u``, ``y = x`` with backlash in both valves.  The
design (reference model, LDU adaptive controller, adaptive backlash inverse, gains, filters and
projection bounds) comes from the nominal model only; it is then run on a plant with 20 % model
error (:func:`adaptctl.plants.perturbed_plant`) and asymmetric backlash, next to the same adaptive
controller without inverse.  ``adaptctl design plant.json --nonlinearity backlash`` does the
same from the command line.

Run:  python examples/mrac_user_plant.py   (ADAPTCTL_EXAMPLE_SHORT=1: 20 s instead of 60 s;
the figure goes to a temporary directory, or to ADAPTCTL_EXAMPLE_OUTDIR)
"""

import os
import tempfile

import control
import matplotlib.pyplot as plt
import numpy as np

from adaptctl.blocks import backlash
from adaptctl.commands.design import design_report
from adaptctl.mrac import design_mrac, simulate_loop
from adaptctl.plants import perturbed_plant

nominal = control.ss([[-1.0, 0.3], [0.2, -2.0]], [[1.0, 0.4], [0.2, 1.5]], np.eye(2), 0,
                     states=["h1", "h2"], inputs=["q1", "q2"], outputs=["h1", "h2"])
adaptive = design_mrac(nominal, nonlinearity="backlash")
print(design_report(adaptive))
plain = design_mrac(nominal)                                  # no inverse
true = perturbed_plant(nominal, 0.2, seed=4)
t = np.arange(0, 20 if os.environ.get("ADAPTCTL_EXAMPLE_SHORT") else 60, 0.02)
r = adaptive.a * (1 - np.exp(-t / 2)) ** 2 * np.vstack([np.sin(0.5 * t) + 0.5 * np.sin(1.3 * t),
                                                         np.sin(0.7 * t + 1)])
fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
for name, design in (("adaptive backlash inverse", adaptive), ("no inverse", plain)):
    valves = backlash([0.85, 1.2], [0.2, 0.25], [-0.15, -0.2])
    loop = design.closed_loop(true, valves)
    res = simulate_loop(loop, t, r, step=0.02, engine="auto")
    e = res.outputs[[loop.output_labels.index(f"e[{i}]") for i in range(2)]]
    tail = e[:, int(0.75 * t.size):]
    print(f"{name:26s} final-quarter RMS error {np.sqrt(np.mean(np.sum(tail**2, 0))):.3g}")
    for i, ax in enumerate(axes):
        ax.plot(t, e[i], label=name)
for i, ax in enumerate(axes):
    ax.set_ylabel(f"e[{i}]")
    ax.legend(loc="upper right")
axes[-1].set_xlabel("t [s]")
path = os.path.join(os.environ.get("ADAPTCTL_EXAMPLE_OUTDIR") or tempfile.mkdtemp(),
                    "mrac_user_plant.png")
fig.savefig(path)
print(f"figure: {path}")
