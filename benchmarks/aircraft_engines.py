"""Wall time of the Python and numba engines on every loop of the aircraft scenarios.

For ``aircraft-mrac``, ``aircraft-mrac-discrete`` and ``aircraft-state-tracking`` with every
``--nonlinearity`` (deadzone, backlash, hysteresis, none), all the designs of the scenario
are simulated with ``adaptctl.analysis.simulate`` on the Python engine and on the numba engine
(compiled beforehand, so a warm cache; the compile or cache-load time is printed apart), same
solver settings, best of ``REPEATS``, interleaved. Per scenario and nonlinearity the line
``speedup <scenario>/<nonlinearity> X`` is the Python time over the numba time summed over the
designs (what ``adaptctl run`` simulates), with the largest relative state difference; the
last line ``speedup X`` is the minimum. A loop that falls back to Python is reported.
Run: ``PYTHONPATH=. python benchmarks/aircraft_engines.py [T_FINAL]`` (default 20 s).
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np

from adaptctl.analysis import compile_system, simulate
from adaptctl.analysis.simulation.numba_codegen import NumbaSystem
from adaptctl.blocks import FAMILIES
from adaptctl.scenarios import aircraft_mrac, aircraft_mrac_discrete, aircraft_state_tracking

REPEATS = 2
SCENARIOS = {"aircraft-mrac": (aircraft_mrac, aircraft_mrac.designs_for),
             "aircraft-mrac-discrete": (aircraft_mrac_discrete, aircraft_mrac.designs_for),
             "aircraft-state-tracking": (aircraft_state_tracking, aircraft_state_tracking.designs)}
NONLINEARITIES = (*FAMILIES, "none")


def loop_times(prob):
    """Best Python and numba times of one loop, compile time, relative state difference."""
    sys_, T, U, X0 = prob["sys"], prob["timepts"], prob["inputs"], prob["X0"]
    kw = {"solve_ivp_kwargs": prob["solve_ivp_kwargs"]} if not sys_.dt else {}
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fast = compile_system(sys_, engine="numba")
    simulate(fast, T, U, X0, **kw)                        # compiles (or loads) the integrator
    t_compile = time.perf_counter() - start
    if caught or not isinstance(fast, NumbaSystem):
        print(f"    fell back: {caught[0].message if caught else type(fast).__name__}")
    best = {"python": np.inf, "numba": np.inf}
    res = {}
    for _ in range(REPEATS):
        for name, run in (("python", lambda: simulate(sys_, T, U, X0, engine="python",
                                                      return_states=True, **kw)),
                          ("numba", lambda: simulate(fast, T, U, X0, return_states=True,
                                                     **kw))):
            start = time.perf_counter()
            res[name] = run()
            best[name] = min(best[name], time.perf_counter() - start)
    ref = res["python"].states
    diff = float(np.max(np.abs(res["numba"].states - ref)) / max(np.max(np.abs(ref)), 1e-300))
    return best["python"], best["numba"], t_compile, diff


def main() -> None:
    t_final = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
    ratios = []
    for label, (module, designs) in SCENARIOS.items():
        for nl in NONLINEARITIES:
            tp = tn = 0.0
            worst = 0.0
            for design in designs(nl):
                prob = module.simulation_problem(t_final=t_final, design=design,
                                                 nonlinearity=nl)
                p, n, c, d = loop_times(prob)
                print(f"  {label}/{nl}/{design}: python {p:.3f} s, numba {n:.4f} s "
                      f"(ratio {p / n:.1f}), compile/load {c:.2f} s, state difference {d:.1e}")
                tp, tn, worst = tp + p, tn + n, max(worst, d)
            ratios.append(tp / tn)
            print(f"speedup {label}/{nl} {tp / tn:.1f} (python {tp:.2f} s, numba {tn:.3f} s, "
                  f"horizon {t_final:g} s, state difference {worst:.1e})")
    print(f"speedup {min(ratios):.1f}")


if __name__ == "__main__":
    main()
