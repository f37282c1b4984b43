"""Every closed loop of the aircraft scenarios on the numba engine, against the Python engine.

``aircraft-mrac`` (continuous), ``aircraft-mrac-discrete`` and ``aircraft-state-tracking``, each
with every ``--nonlinearity`` and every design of it: the loop compiles with a kernel for
every block (no :class:`NumbaFallbackWarning`) and its 2 s trajectory agrees with the Python
engine's. Slow: compiling a loop takes tens of seconds the first time on a machine (numba's
on-disk cache then holds it); ``tests/blocks/test_numba_memory_kernels.py`` and
``tests/mrac/test_state_tracking_kernels.py`` check the kernels themselves in the default suite.
"""

import warnings

import numpy as np
import pytest

from adaptctl.analysis import compile_system, simulate
from adaptctl.analysis.simulation.numba_codegen import NumbaFallbackWarning, NumbaSystem
from adaptctl.scenarios import aircraft_mrac, aircraft_mrac_discrete, aircraft_state_tracking

pytestmark = pytest.mark.slow

NONLINEARITIES = ("deadzone", "backlash", "hysteresis", "none")


def _cases():
    out = []
    for nl in NONLINEARITIES:
        for design in aircraft_mrac.designs_for(nl):
            out.append(("aircraft-mrac", nl, design))
            out.append(("aircraft-mrac-discrete", nl, design))
        for design in aircraft_state_tracking.designs(nl):
            out.append(("aircraft-state-tracking", nl, design))
    return out


MODULES = {"aircraft-mrac": aircraft_mrac, "aircraft-mrac-discrete": aircraft_mrac_discrete,
           "aircraft-state-tracking": aircraft_state_tracking}


def relative_error(a, b):
    return float(np.max(np.abs(np.asarray(a) - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize(("scenario", "nonlinearity", "design"), _cases(),
                         ids=lambda v: str(v))
def test_loop_on_numba_matches_python(scenario, nonlinearity, design):
    prob = MODULES[scenario].simulation_problem(t_final=2.0, design=design,
                                                nonlinearity=nonlinearity)
    sys = prob["sys"]
    kw = {"solve_ivp_kwargs": prob["solve_ivp_kwargs"]} if not sys.dt else {}
    args = prob["timepts"], prob["inputs"], prob["X0"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", NumbaFallbackWarning)
        fast = compile_system(sys, engine="numba")
    assert isinstance(fast, NumbaSystem)
    ref = simulate(sys, *args, engine="python", return_states=True, **kw)
    got = simulate(fast, *args, return_states=True, **kw)
    assert np.max(np.abs(ref.states)) > 0.0
    assert relative_error(got.states, ref.states) < 1e-6
    assert relative_error(got.outputs, ref.outputs) < 1e-6
