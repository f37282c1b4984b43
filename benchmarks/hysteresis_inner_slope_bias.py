"""Open-loop identification of a hysteresis through the adaptive inverse's regressor.

With the memory kept as ``q_hat``
(:func:`adaptctl.blocks.hysteresis.hysteresis_inverse_regressor`)
an inner segment reads ``u_d = theta_4 v + q_hat`` with regressor ``[0, 0, 0, v]``.  Entering
the band at ``v_e``, the true output is ``u = u_e + m_t (v - v_e)``, so even with the line
parameters exact ``u - u_d = -(theta_4 - m_t) (v - v_e)`` while the regressor claims ``-(theta_4 -
m_t) v``: ``d_N`` holds ``(theta_4 - m_t) v_e``, a parameter error times a signal, and the
normalised gradient on ``theta_4`` is biased.  The adaptive inverse of the library
(:func:`adaptctl.blocks.adaptive_hysteresis_inverse`) keeps the anchored memory ``(v_r, lambda)``
instead (:func:`adaptctl.blocks.hysteresis.hysteresis_anchored_inverse_regressor`), with
regressor ``[v_r, -lambda, -(1 - lambda), v - v_r]`` on inner segments and no estimate in the
memory.

This script runs the inverse in series with a true hysteresis (no plant, ``u_d`` two sinusoids)
and adapts ``theta`` with the normalised gradient ``theta' = g omega (u - u_d) / (1 + omega^T
omega)`` from the identity-like nominal ``[1, 0, 0, 0.5]`` for both memories and prints the final
estimates against the truth: with the ``q_hat`` memory the line parameters converge and the
inner slope ends near the outer one (0.86 for a true 0.3); with the anchored memory it falls
towards 0.3 (0.39 after 800 s, still falling).  With a gain ``g = 5`` instead of 2 the anchored
band estimate widens (``m c_r`` 0.095 for 0.045, ``m_t`` 0.81): the samples where the truth
runs on a line while the inverse is on an inner segment (estimated band too wide) push the
gradient to widen it.

Run:  python benchmarks/hysteresis_inner_slope_bias.py   (about 30 s)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from adaptctl.blocks import Hysteresis  # noqa: E402
from adaptctl.blocks.hysteresis import (  # noqa: E402
    hysteresis_anchored_inverse_regressor,
    hysteresis_inverse_regressor,
)

M_MIN = 1e-3


def identify(which: str, truth: Hysteresis, gain: float = 2.0, t_final: float = 800.0,
             h: float = 0.01) -> np.ndarray:
    theta = np.array([1.0, 0.0, 0.0, 0.5])
    q = q_hat = anchor = 0.0
    side = 0.5
    for k in range(int(t_final / h)):
        t = k * h
        ud = 0.2 * np.sin(0.4 * t) + 0.1 * np.sin(1.3 * t + 1.0)
        if which == "q_hat":
            v, omega, _, q_hat = hysteresis_inverse_regressor(ud, q_hat, theta, M_MIN)
        else:
            v, omega, _, anchor, side = hysteresis_anchored_inverse_regressor(
                ud, anchor, side, theta, M_MIN)
        u = float(truth.step(v, q))
        q = float(truth.memory(v, q))
        theta = theta + gain * h * omega * (u - ud) / (1.0 + omega @ omega)
        theta[0] = max(theta[0], 0.1)
        theta[3] = min(max(theta[3], 0.01), theta[0] - 0.01)     # keep m_t < m
    return theta


def main() -> None:
    truth = Hysteresis(0.9, 0.3, 0.05, -0.035)
    print(f"{'memory':14s} {'m':>7s} {'m c_r':>7s} {'m c_l':>7s} {'m_t':>7s}")
    print(f"{'truth':14s} " + " ".join(f"{x:7.4f}" for x in truth.theta))
    for which, gain in (("q_hat", 2.0), ("anchored", 2.0), ("anchored", 5.0)):
        th = identify(which, truth, gain)
        print(f"{which + f' g={gain:g}':14s} " + " ".join(f"{x:7.4f}" for x in th), flush=True)


if __name__ == "__main__":
    main()
