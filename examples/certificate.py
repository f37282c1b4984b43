"""Certify the disturbance gain of a design (bounded-real lemma), then check it by simulation.
===========================================================================================

Design: the 747 lateral dynamics (``y = [phi, psi]``) under the nominal output-tracking state
feedback ``u = K1^T x + K2 r`` that makes ``y = W_m r`` (Tao & Burkholder (2011), eqs. (56)-(57)).
Question: how much does a disturbance ``d`` added to the two actuator commands move the
outputs?  ``adaptctl.analysis.hinf_bound`` certifies ``||G_dy||_inf < gamma`` with a cvxpy witness
``P`` (bounded-real lemma), ``adaptctl.analysis.lyapunov_certificate`` certifies the loop stable,
and a simulation with a disturbance pulse gives an empirical L2 gain that must stay below ``gamma``.

Run:  python examples/certificate.py
Set ADAPTCTL_EXAMPLE_SHORT=1 for a short simulation horizon; the figure goes to a temporary
directory (or to ADAPTCTL_EXAMPLE_OUTDIR).
"""

import os
import tempfile
from pathlib import Path

import control
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from adaptctl.analysis import hinf_bound, l2_gain, lyapunov_certificate, simulate  # noqa: E402
from adaptctl.mrac import output_tracking_gains  # noqa: E402
from adaptctl.plants import aircraft_lateral  # noqa: E402

plant = aircraft_lateral(outputs=("phi", "psi"))
K1, K2 = output_tracking_gains(plant)            # W_m = diag(1/(s+1)^2)
A_cl = plant.A + plant.B @ K1.T
G_dy = control.ss(A_cl, plant.B, plant.C, 0, name="disturbance_to_output",
                  inputs=["d[0]", "d[1]"], outputs=["phi", "psi"], states=plant.state_labels)

lyap = lyapunov_certificate(G_dy)                # P A_cl + A_cl^T P = -Q, P > 0
print(f"closed loop stable: Lyapunov P > 0 with min eig {lyap.min_eig:.3g}, "
      f"residual {lyap.residual:.1e} ({lyap.solver}, {lyap.status})")

bound = hinf_bound(G_dy)                         # bounded-real LMI, minimise gamma
print(f"||G_dy||_inf < gamma = {bound.gamma:.6g} (attained lower bound {bound.gamma_lower:.6g} "
      f"at {bound.omega_peak:.3g} rad/s; {bound.solver}, {bound.status})")
print(f"python-control linfnorm for comparison: {control.linfnorm(G_dy)[0]:.6g}")

# empirical L2 gain of one disturbance: a 2 s pulse on the rudder channel
t_final = 15.0 if os.environ.get("ADAPTCTL_EXAMPLE_SHORT") else 60.0
t = np.linspace(0.0, t_final, 3001)
d = np.vstack([0.05 * ((t > 1.0) & (t < 3.0)), np.zeros_like(t)])
response = simulate(G_dy, t, d, rtol=1e-9, atol=1e-12, engine="auto")  # same interpolation
gain = l2_gain(t, d, response.outputs)
print(f"empirical L2 gain of the pulse over {t_final:g} s: {gain:.4g} "
      f"(below gamma: {gain <= bound.gamma})")
assert gain <= bound.gamma

outdir = Path(os.environ.get("ADAPTCTL_EXAMPLE_OUTDIR") or tempfile.mkdtemp())
fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
ax1.plot(t, d[0], label="d[0] (rudder)")
ax1.set_ylabel("disturbance [rad]")
ax1.legend()
for i, name in enumerate(G_dy.output_labels):
    ax2.plot(t, response.outputs[i], label=name)
ax2.set_ylabel("output [rad]")
ax2.set_xlabel("t [s]")
ax2.legend()
ax1.set_title(f"empirical L2 gain {gain:.3g} < certified gamma {bound.gamma:.3g}")
fig.tight_layout()
fig.savefig(outdir / "certificate_disturbance.png")
print("figure written to", outdir / "certificate_disturbance.png")
