"""Time the DAE structure algorithms on the five-bar parallel robot (Abareghi (2015), Ch. 4).

Regularization (Algorithm 2) and standardization (Algorithm 3) of the robot DAE with the two
Lagrange multipliers as algebraic variables must take well under 30 s on one core.  The script
prints the time of every stage and the total; it asserts nothing (run it with ``make bench``).
"""

from __future__ import annotations

import time

import numpy as np

from adaptctl.analysis.dae import differential_index, regularize, standardize
from adaptctl.plants.five_bar import Q0_THESIS, five_bar_dae

BUDGET_S = 30.0


def main() -> None:
    stages = []

    def timed(label, fun):
        t0 = time.perf_counter()
        out = fun()
        stages.append((label, time.perf_counter() - t0))
        return out

    full = timed("state the DAE (plants.five_bar_dae)", five_bar_dae)
    # standardize with respect to the active joint angles: two outputs for two torques
    dae = full.with_outputs(list(full.h[:2]), ["q1", "q2"])
    x0 = np.concatenate([Q0_THESIS, np.zeros(4)])
    index = timed("differential index", lambda: differential_index(dae, point=x0))
    reg = timed("regularize (Algorithm 2)", lambda: regularize(dae, point=x0))
    std = timed("standardize (Algorithm 3)", lambda: standardize(reg, point=x0))
    timed("symbolic feedback alpha, beta", lambda: (std.alpha, std.beta))
    timed("symbolic lower-triangular form", lambda: std.lower_triangular)
    violations = timed("check_triangular", std.check_triangular)

    print(f"five-bar DAE: n = {dae.n}, algebraic variables = {len(dae.z)}, "
          f"inputs = {len(dae.u)}, disturbances = {len(dae.w)}")
    print(f"index = {index}, hidden constraints = {len(reg.hidden_labels)}, regular rows = "
          f"{reg.regular.m}, characteristic numbers = {std.characteristic_numbers}, "
          f"complementary coordinates = {len(std.eta)}, triangular violations = "
          f"{len(violations)}")
    for label, sec in stages:
        print(f"  {label:<40s} {sec:8.3f} s")
    core = sum(sec for label, sec in stages if "Algorithm" in label)
    total = sum(sec for _, sec in stages)
    print(f"regularize + standardize: {core:.3f} s (budget {BUDGET_S:.0f} s, ratio "
          f"{core / BUDGET_S:.3f}); all stages: {total:.3f} s")


if __name__ == "__main__":
    main()
