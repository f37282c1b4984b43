"""The numba engine on the reference loops of the scenarios, against input_output_response.

Slow: compiling a reference loop (its adaptive controller, inverse and integrators) takes tens
of seconds the first time on a machine (numba's on-disk cache then holds it); the horizons are
short. The cache test runs two fresh processes on one cache directory.
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from adaptctl.analysis import compile_system, simulate
from adaptctl.analysis.simulation.numba_codegen import NumbaSystem
from adaptctl.scenarios import aircraft_mrac

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[3]


def relative_error(a, b):
    return float(np.max(np.abs(np.asarray(a) - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize("design", ["adaptive_inverse", "no_inverse", "fixed_nominal"])
@pytest.mark.parametrize("dt", [None, 0.05])
def test_aircraft_loops_match_input_output_response(design, dt):
    """The scenario's own solver (fixed-step RK4, or exact discrete steps)."""
    prob = aircraft_mrac.simulation_problem(t_final=3.0, design=design, dt=dt)
    kw = {"solve_ivp_kwargs": prob["solve_ivp_kwargs"]} if not dt else {}
    args = prob["sys"], prob["timepts"], prob["inputs"], prob["X0"]
    fast = compile_system(prob["sys"], engine="numba")
    assert isinstance(fast, NumbaSystem)
    ref = simulate(*args, engine="python-control", return_states=True, **kw)
    got = simulate(fast, *args[1:], **kw)
    assert relative_error(got.states, ref.states) < 1e-6
    assert relative_error(got.outputs, ref.outputs) < 1e-6


def test_aircraft_loop_rk45_at_tight_tolerances():
    prob = aircraft_mrac.simulation_problem(t_final=1.0, design="no_inverse")
    args = prob["sys"], prob["timepts"], prob["inputs"], prob["X0"]
    tight = dict(rtol=1e-10, atol=1e-12)
    ref = simulate(*args, engine="python-control", return_states=True, **tight)
    got = simulate(*args, engine="numba", return_states=True, **tight)
    assert relative_error(got.states, ref.states) < 1e-6


SCRIPT = textwrap.dedent("""
    import json, time
    import control, numpy as np
    from adaptctl import blocks
    from adaptctl.analysis import compile_system
    plant = control.ss(-1.0, 1.0, 1.0, 0.0, inputs="u[0]", outputs="y", name="plant")
    dz = blocks.deadzone(1.0, 1.0, {width}, -0.1, name="dz")
    err = control.summing_junction(["r", "-y"], "v[0]")
    sys = control.interconnect([plant, dz, err], inplist="r", outlist="y", name="cache_probe")
    fast = compile_system(sys, engine="numba")
    before = fast.cached
    start = time.perf_counter()
    dx = fast.dynamics(0.0, np.array([0.5]), np.array([2.0]))
    print(json.dumps(dict(cached=before, seconds=time.perf_counter() - start,
                          hits=sum(fast._module.rhs_checked.stats.cache_hits.values()),
                          dx=dx.tolist(), path=str(fast.source_path))))
""")


def test_a_second_process_finds_the_compiled_code(tmp_path):
    import json
    env = dict(os.environ, ADAPTCTL_NUMBA_CACHE=str(tmp_path), PYTHONPATH=str(ROOT))

    def run(width):
        out = subprocess.run([sys.executable, "-c", SCRIPT.format(width=width)], env=env,
                             cwd=ROOT, capture_output=True, text=True, check=True)
        return json.loads(out.stdout.strip().splitlines()[-1])
    first, second = run(0.2), run(0.3)            # another width: same code, other params
    assert not first["cached"] and first["hits"] == 0
    assert second["cached"] and second["hits"] == 1 and second["path"] == first["path"]
    assert first["dx"] == [-0.5 + 1.0 * (1.5 - 0.2)] and second["dx"] == [-0.5 + 1.5 - 0.3]
