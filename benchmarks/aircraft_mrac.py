"""Time the ``aircraft-mrac`` closed loops simulated with ``control.input_output_response``.

The baseline for the performance work: the python-control ``InterconnectedSystem`` of
:func:`adaptctl.mrac.closed_loop` (plant, dead-zones, adaptive dead-zone inverse, LDU adaptive
controller, reference model, error junction) integrated with the scenario's fixed-step RK4 (20 ms),
and the discrete-time loop stepped by python-control.  Prints the wall time per simulated second for
each design; asserts nothing (run it with ``make bench``).
"""

from __future__ import annotations

import time

import control

from adaptctl.scenarios import aircraft_mrac, aircraft_mrac_discrete

T_SIM = 20.0


def _time(problem: dict) -> float:
    kwargs = {"solve_ivp_kwargs": problem["solve_ivp_kwargs"]} if "solve_ivp_kwargs" in problem \
        else {}
    t0 = time.perf_counter()
    control.input_output_response(problem["sys"], problem["timepts"], problem["inputs"],
                                  problem["X0"], **kwargs)
    return time.perf_counter() - t0


def main() -> None:
    print(f"aircraft-mrac closed loops, {T_SIM:g} s simulated, control.input_output_response")
    print(f"{'scenario':24s} {'design':18s} {'states':>6s} {'wall [s]':>9s} {'wall/sim s':>11s}")
    for name, module in (("aircraft-mrac", aircraft_mrac),
                         ("aircraft-mrac-discrete", aircraft_mrac_discrete)):
        for design in aircraft_mrac.DESIGNS:
            prob = module.simulation_problem(t_final=T_SIM, design=design)
            wall = _time(prob)
            print(f"{name:24s} {design:18s} {prob['sys'].nstates:6d} {wall:9.3f} "
                  f"{wall / T_SIM:11.4f}")


if __name__ == "__main__":
    main()
