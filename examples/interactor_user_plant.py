"""Interactor matrix, high-frequency gain K_p and its LDU/SDU for a plant of your own.
===================================================================================

The plant is the non-diagonal 2x2 example G(s) = [[1/(s+1), 1/(s+2)], [1/(s+3), 1/(s+4)]]:
its rows have relative degree 1, but the first Markov parameter [[1, 1], [1, 1]] is singular,
so the modified left interactor xi_m(s) is not diagonal (Tao & Burkholder (2011),
eqs. (16)-(17)).  Replace ``G`` by your own square, strictly proper plant (a
``control.TransferFunction`` or ``control.StateSpace``).

Run:  python examples/interactor_user_plant.py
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

from adaptctl.analysis import interactor, relative_degrees  # noqa: E402
from adaptctl.mrac import kp_conditioning, ldu, sdu  # noqa: E402

np.set_printoptions(precision=4, suppress=True)
np.polynomial.set_default_printstyle("ascii")


def polynomial(p: np.poly1d) -> str:
    """A numpy.poly1d (highest power first) printed in s, round-off terms dropped."""
    c = np.where(np.abs(p.coeffs) < 1e-9 * max(1.0, np.abs(p.coeffs).max()), 0.0, p.coeffs)
    return str(np.polynomial.Polynomial(c[::-1], symbol="s"))


G = control.tf([[[1], [1]], [[1], [1]]], [[[1, 1], [1, 2]], [[1, 3], [1, 4]]],
               inputs=["u1", "u2"], outputs=["y1", "y2"])

print("row relative degrees:", relative_degrees(G))
xi = interactor(G, a=2.0)                       # d_i(s) = (s + 2)^(l_i)
print("interactor degrees l_i:", xi.degrees, "diagonal:", xi.is_diagonal)
for i in range(xi.M):
    print(f"row {i} of xi_m(s):", " | ".join(polynomial(p) for p in xi.row_polynomials(i)))
print("K_p =\n", xi.Kp)

L, D, U = ldu(xi.Kp)                            # eqs. (24)-(25)
S, Ds, Us = sdu(xi.Kp)                          # eqs. (26)-(27)
print("LDU: L =\n", L, "\nD* =", np.diag(D), "\nU =\n", U)
print("SDU: S =\n", S, "\nDs =", np.diag(Ds), "\nUs =\n", Us)
assert np.allclose(L @ D @ U, xi.Kp) and np.allclose(S @ Ds @ Us, xi.Kp)
print("conditioning:", kp_conditioning(xi.Kp))

# K_p is the limit of xi_m(s) G(s) as |s| grows
s = 1e5j
print("|xi_m(s) G(s) - K_p| at s = 1e5 j:", np.abs(xi(s) @ G(s) - xi.Kp).max())

# the reference model W_m = xi_m^-1 that output-tracking MRAC makes the loop follow
Wm = xi.reference_model()
t_final = 2.0 if os.environ.get("ADAPTCTL_EXAMPLE_SHORT") else 8.0
response = control.step_response(Wm, np.linspace(0.0, t_final, 400))
outdir = Path(os.environ.get("ADAPTCTL_EXAMPLE_OUTDIR") or tempfile.mkdtemp())
fig, axes = plt.subplots(2, 2, sharex=True, figsize=(8, 5))
for i in range(2):
    for j in range(2):
        y = response.outputs[i, j]
        zero = np.abs(y).max() < 1e-12  # above the diagonal: W_m is lower triangular
        axes[i, j].plot(response.time, 0 * y if zero else y)
        axes[i, j].set_title(f"step r[{j}] -> y_m[{i}]" + (" (zero)" if zero else ""))
for ax in axes[1]:
    ax.set_xlabel("t [s]")
fig.tight_layout()
fig.savefig(outdir / "reference_model_steps.png")
print("figure written to", outdir / "reference_model_steps.png")
