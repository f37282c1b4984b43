"""Wall time to a singular pose: the terminal event of simulate_five_bar vs the bare solver.

The plain adaptive backstepping loop of the five-bar robot (thesis gains) is driven towards a
set point where links 3 and 4 are aligned.  :func:`adaptctl.plants.five_bar.simulate_five_bar` stops
at the singularity event and raises; :func:`adaptctl.analysis.simulation.simulate` without the event
crawls on as the velocity map grows, so it is given the same solver settings and a wall-time
budget (a terminal event on the wall clock) and the line reports how far it got.  The last
line is ``ratio <X>``: simulated seconds per wall second of the bare solver near the singular
pose divided by those of the run with the event, i.e. how much the stall costs.

Run: ``python benchmarks/five_bar_singularity.py``.
"""

from __future__ import annotations

import time

import numpy as np

from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.analysis.simulation import simulate
from adaptctl.mrac.disturbance_decoupling import robot_closed_loop
from adaptctl.plants.five_bar import (
    THETA0_THESIS,
    FiveBarModel,
    FiveBarParameters,
    simulate_five_bar,
)

ALIGNED = np.array([-1.0918212587096674, -2.049770306769485])  # |sin(q1+q3-q2-q4)| ~ 7e-7
BUDGET = 20.0  # wall seconds given to the bare solver
SOLVER = {"rtol": 1e-6, "atol": 1e-8}


def main() -> None:
    loop = robot_closed_loop(FiveBarModel(), FiveBarParameters().theta, ALIGNED, design="plain")
    x0 = np.concatenate([[0.0, 0.0, 0.0, 0.0], THETA0_THESIS])
    T = np.linspace(0.0, 10.0, 201)
    loop.dynamics(0.0, x0, np.zeros(2))      # compile the closed-form terms outside the clock
    start = time.perf_counter()
    try:
        simulate_five_bar(loop, T, 0.0, x0, solve_ivp_kwargs=SOLVER)
        raise SystemExit("the loop did not reach the singular pose")
    except SingularConfigurationError as exc:
        with_event = time.perf_counter() - start
        message = str(exc)
        t_event = float(message.split("t = ")[1].split(" s")[0])
    print(f"simulate_five_bar: SingularConfigurationError after {with_event:.3f} s wall "
          f"(simulated t = {t_event:.4f} s)\n  {message}")
    deadline = time.perf_counter() + BUDGET

    def wall(t, x):
        """+1 until the budget is spent; then a root at the time the solver had reached."""
        if wall.cut is None and time.perf_counter() > deadline:
            wall.cut = t
        return 1.0 if wall.cut is None else wall.cut - t

    wall.cut = None
    wall.terminal = True
    start = time.perf_counter()
    try:
        res = simulate(loop, T, 0.0, x0, events=[wall], **SOLVER)
        reached, note = float(res.time[-1]), ""
    except SingularConfigurationError as exc:
        reached, note = float("nan"), f" (the model refused a pose: {exc})"
    bare = time.perf_counter() - start
    print(f"adaptctl.analysis.simulate without the event: {bare:.3f} s wall, "
          f"reached t = {reached:.4f} s "
          f"of {T[-1]:g} s{note}")
    rate_event = t_event / with_event
    rate_bare = reached / bare if np.isfinite(reached) else float("nan")
    print(f"ratio {rate_event / rate_bare:.3g}" if np.isfinite(rate_bare) else "ratio n/a")


if __name__ == "__main__":
    main()
