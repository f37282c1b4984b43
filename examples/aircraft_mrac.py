"""747 lateral MRAC: dead-zone actuators, adaptive dead-zone inverse, LDU-based adaptive control.
==============================================================================================

A block diagram of python-control systems wired by signal name (Tao & Burkholder (2011),
Section III): reference model ``W_m = xi_m^-1`` -> LDU adaptive controller (eqs. (66), (75)-(93))
-> adaptive dead-zone inverse (eqs. (7)-(9)) -> dead-zone actuators (eq. (5)) -> aircraft (eq. (1)).
The controller knows the signs of ``d*_i`` in ``K_p = L D* U`` and a nominal model with 10 % less
control effectiveness; it knows nothing of the dead-zones (0.05 rad on both surfaces).  Settings
follow the ``aircraft-mrac`` reference scenario (its docstring gives the reasons).

Run:  python examples/aircraft_mrac.py   (ADAPTCTL_EXAMPLE_SHORT=1: 20 s instead of 80 s; the
figure goes to a temporary directory, or to ADAPTCTL_EXAMPLE_OUTDIR)
"""

import os
import tempfile

import control
import matplotlib.pyplot as plt
import numpy as np

from analysis import interactor
from blocks import adaptive_deadzone_inverse, deadzone
from mrac import closed_loop, ldu_adaptive_controller, ldu_parameters, simulate_loop
from plants import aircraft_lateral

plant = aircraft_lateral(outputs=("psi", "phi"))              # rudder -> yaw, aileron -> roll
xi = interactor(plant, a=0.5)                                 # W_m = diag(1/(s + 0.5)^2)
nominal = control.ss(plant.A, 0.9 * plant.B, plant.C, 0)      # the designer's model: 10 % off
start = ldu_parameters(nominal, xi, theta_n=[[1, 0, 1, 0]] * 2)  # the inverse starts as identity
gains = [np.r_[np.full(4, 1e3), np.ones(q - 4)] for q in start.structure.sizes]
controller = ldu_adaptive_controller(
    xi, plant.nstates, signs=np.sign(start.d), initial=start, gamma_theta=gains,
    theta_n_bounds=([0.5, 0, 0.5, -0.3], [2, 0.3, 2, 0]), filters=[[1, 10, 25]] * 2)
loop = closed_loop(plant, controller, xi.reference_model(),
                   nonlinearity=deadzone([1, 1], [1, 1], [0.05, 0.05], [-0.05, -0.05]),
                   inverse=adaptive_deadzone_inverse(2))
t = np.arange(0, 20 if os.environ.get("ADAPTCTL_EXAMPLE_SHORT") else 80, 0.05)
r = 0.02 * (1 - np.exp(-t / 3)) ** 2 * np.vstack([np.sin(0.4 * t), np.sin(0.3 * t)])
res = simulate_loop(loop, t, r, step=0.02)                    # fixed-step RK4
panels = [["y[0]", "y_m[0]"], ["y[1]", "y_m[1]"], ["v[0]", "v[1]"]]  # yaw, roll, surfaces
fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(8, 7))
for ax, names in zip(axes, panels, strict=True):
    ax.plot(t, res.outputs[[loop.output_labels.index(s) for s in names]].T, label=names)
    ax.legend(loc="upper right")
axes[-1].set_xlabel("t [s]")
path = os.path.join(os.environ.get("ADAPTCTL_EXAMPLE_OUTDIR") or tempfile.mkdtemp(), "mrac.png")
fig.savefig(path)
e = res.outputs[[loop.output_labels.index(f"e[{i}]") for i in range(2)]]
print(f"tracking error RMS {np.sqrt(np.mean(e**2)):.3g} rad; figure: {path}")
