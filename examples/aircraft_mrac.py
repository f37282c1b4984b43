"""747 lateral MRAC designed from a nominal model, run on a different (perturbed) aircraft.
========================================================================================

:func:`adaptctl.mrac.design_mrac` builds the LDU adaptive controller (Tao & Burkholder (2011), eqs.
(66), (75)-(93)), the adaptive dead-zone inverse (eqs. (7)-(9)), reference model ``W_m = xi_m^-1``,
gains, filters and projection bounds from the nominal model only; the true plant (20 % model
error, :func:`adaptctl.plants.perturbed_plant`) and the true asymmetric dead-zones enter in
``design.closed_loop``.  Python-control systems wired by signal name.

Run:  python examples/aircraft_mrac.py   (ADAPTCTL_EXAMPLE_SHORT=1: 20 s instead of 80 s; the
figure goes to a temporary directory, or to ADAPTCTL_EXAMPLE_OUTDIR)
"""

import os
import tempfile

import matplotlib.pyplot as plt
import numpy as np

from adaptctl.blocks import deadzone
from adaptctl.mrac import design_mrac, simulate_loop
from adaptctl.plants import aircraft_lateral, perturbed_plant

nominal = aircraft_lateral(outputs=("phi", "psi"))           # the designer's model
design = design_mrac(nominal, nonlinearity="deadzone", output_order="auto",  # -> [psi, phi]
                     signal_scale=0.08)                      # outputs of about 0.08 rad
true = perturbed_plant(nominal, 0.2, seed=1, fixed_states=("phi", "psi"))  # never seen above
actuator = deadzone([0.8, 1.2], [1.15, 0.85], [0.04, 0.06], [-0.06, -0.035])  # asymmetric
loop = design.closed_loop(true, actuator)                    # checks degrees, signs, zeros
t = np.arange(0, 20 if os.environ.get("ADAPTCTL_EXAMPLE_SHORT") else 80, 0.05)
r = design.a**2 * 0.08 * (1 - np.exp(-t / 3)) ** 2 * np.vstack([np.sin(0.4 * t),
                                                                np.sin(0.3 * t)])
res = simulate_loop(loop, t, r, step=0.02, engine="auto")  # fixed-step RK4, numba if it pays
panels = [["y[0]", "y_m[0]"], ["y[1]", "y_m[1]"], ["v[0]", "v[1]"]]  # yaw, roll, surfaces
fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(8, 7))
for ax, names in zip(axes, panels, strict=True):
    ax.plot(t, res.outputs[[loop.output_labels.index(s) for s in names]].T, label=names)
    ax.legend(loc="upper right")
axes[-1].set_xlabel("t [s]")
path = os.path.join(os.environ.get("ADAPTCTL_EXAMPLE_OUTDIR") or tempfile.mkdtemp(), "mrac.png")
fig.savefig(path)
e = res.outputs[[loop.output_labels.index(f"e[{i}]") for i in range(2)]]
print(f"outputs {design.output_names}; tracking error RMS {np.sqrt(np.mean(e**2)):.3g} rad; "
      f"figure: {path}")
