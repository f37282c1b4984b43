"""Open-loop identification of a hysteresis through the adaptive inverse's regressor.

The adaptive hysteresis inverse (:func:`blocks.adaptive_hysteresis_inverse`) writes an inner
segment as ``u_d = theta_4 v + q_hat`` with regressor ``omega = [0, 0, 0, v]``.  Entering the band
at ``v_e``, the true output is ``u = u_e + m_t (v - v_e)``, so even with the line parameters
exact ``u - u_d = -(theta_4 - m_t) (v - v_e)`` while the regressor claims ``-(theta_4 - m_t) v``:
``d_N`` holds ``(theta_4 - m_t) v_e``, a parameter error times a signal, and the normalised
gradient on ``theta_4`` is biased (on a traversal from a peak ``v_e > 0`` towards the other line,
``v (v - v_e) < 0``: the anti-gradient).

This script runs the inverse in series with a true hysteresis (no plant, ``u_d`` two sinusoids)
and adapts ``theta`` with the normalised gradient ``theta' = g omega (u - u_d) / (1 + omega^T
omega)`` from the identity-like nominal ``[1, 0, 0, 0.5]``, for two regressors on the inner
segments: the block's ``[0, 0, 0, v]`` and the anchored ``[v_a, -lambda, -(1 - lambda), v - v_a]``
(``v_a`` the point where the estimated inner line meets the line last reached, ``lambda = 1``
after the lower line, 0 after the upper one), which makes ``d_N = (m - m_t)(v_e - v_a)``.
It prints the final estimates against the truth: with the block's regressor the line
parameters converge and the inner slope ends near the outer one (0.86 for a true 0.3); the
anchored regressor converges towards 0.3.  (In the closed loop of ``aircraft-mrac`` the
anchored form did not help: the rudder channel's slope estimates drifted to the faces of their
box, so it is not used by the library.)

Run:  python benchmarks/hysteresis_inner_slope_bias.py   (about 20 s)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from blocks import Hysteresis  # noqa: E402
from blocks.hysteresis_model import hysteresis_inverse_regressor  # noqa: E402

M_MIN = 1e-3


def anchored(ud, q_hat, side, theta):
    """Inverse output and memory of the block, with the anchored inner-segment regressor."""
    v, omega, _, q_new = hysteresis_inverse_regressor(ud, q_hat, theta, M_MIN)
    chi_r, chi_l = -omega[1], -omega[2]
    if chi_r + chi_l == 0.0:
        lam = 0.5 * (1.0 + side)
        k = max(max(theta[0], M_MIN) - max(theta[3], M_MIN), M_MIN)
        v_a = (q_hat + lam * theta[1] + (1.0 - lam) * theta[2]) / k
        omega = np.array([v_a, -lam, lam - 1.0, v - v_a])
    else:
        side = chi_r - chi_l
    return v, omega, q_new, side


def identify(which: str, truth: Hysteresis, gain: float = 2.0, t_final: float = 800.0,
             h: float = 0.01) -> np.ndarray:
    theta = np.array([1.0, 0.0, 0.0, 0.5])
    q = q_hat = side = 0.0
    for k in range(int(t_final / h)):
        t = k * h
        ud = 0.2 * np.sin(0.4 * t) + 0.1 * np.sin(1.3 * t + 1.0)
        if which == "block":
            v, omega, _, q_hat = hysteresis_inverse_regressor(ud, q_hat, theta, M_MIN)
        else:
            v, omega, q_hat, side = anchored(ud, q_hat, side, theta)
        u = float(truth.step(v, q))
        q = float(truth.memory(v, q))
        theta = theta + gain * h * omega * (u - ud) / (1.0 + omega @ omega)
        theta[0] = max(theta[0], 0.1)
        theta[3] = min(max(theta[3], 0.01), theta[0] - 0.01)     # keep m_t < m
    return theta


def main() -> None:
    truth = Hysteresis(0.9, 0.3, 0.05, -0.035)
    print(f"{'regressor':10s} {'m':>7s} {'m c_r':>7s} {'m c_l':>7s} {'m_t':>7s}")
    print(f"{'truth':10s} " + " ".join(f"{x:7.4f}" for x in truth.theta))
    for which in ("block", "anchored"):
        th = identify(which, truth)
        print(f"{which:10s} " + " ".join(f"{x:7.4f}" for x in th), flush=True)


if __name__ == "__main__":
    main()
