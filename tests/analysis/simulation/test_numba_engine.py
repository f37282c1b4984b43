"""The numba engine against control.input_output_response on small loops.

One continuous and one discrete loop (linear plant, dynamic compensator, fixed dead-zone
inverse, dead-zone) are compiled once per module; the reference loops are in
``test_numba_loops.py`` (slow: compiling the adaptive controllers takes tens of seconds).
"""

import warnings

import control
import numba
import numpy as np
import pytest

from adaptctl import blocks
from adaptctl.analysis import compile_system, rk4_options, simulate
from adaptctl.analysis.simulation.engine import EngineError, pays_to_compile
from adaptctl.analysis.simulation.kernels import Kernel, KernelError, attach_kernel
from adaptctl.analysis.simulation.numba_codegen import NumbaFallbackWarning, NumbaSystem
from adaptctl.analysis.simulation.response import _interpolator

TIGHT = dict(rtol=1e-10, atol=1e-12)


def relative_error(a, b):
    return float(np.max(np.abs(np.asarray(a) - b)) / max(np.max(np.abs(b)), 1e-300))


def small_loop(dt=0):
    plant = control.ss([[-1.0, 1.0], [0.0, -2.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]],
                       inputs="u[0]", outputs="y", name="plant")
    comp = control.ss([[-0.5]], [[1.0]], [[1.0]], [[3.0]], inputs="e", outputs="ud[0]",
                      name="comp")
    if dt:
        plant, comp = control.c2d(plant, dt), control.c2d(comp, dt)
    parts = [plant, comp, blocks.deadzone(1.2, 0.9, 0.2, -0.1, dt=dt, name="dz"),
             blocks.deadzone_inverse(1.0, 1.0, 0.15, -0.15, dt=dt, name="inv"),
             control.summing_junction(["r", "-y"], "e", dt=dt)]
    return control.interconnect(parts, inplist=["r"], outlist=["y", "u[0]"], name="small")


@pytest.fixture(scope="module")
def loop():
    sys = small_loop()
    return sys, compile_system(sys, engine="numba")


@pytest.fixture(scope="module")
def discrete_loop():
    sys = small_loop(dt=0.1)
    return sys, compile_system(sys, engine="numba")


T = np.linspace(0.0, 4.0, 41)
R = np.sin(1.3 * T) + 0.3


def test_numba_engine_builds_a_numba_system(loop):
    sys, fast = loop
    assert isinstance(fast, NumbaSystem)
    assert fast.source_path.exists()
    x, u = np.array([0.1, -0.2, 0.3]), np.array([0.7])
    python = compile_system(sys)
    np.testing.assert_allclose(fast.dynamics(0.0, x, u), sys.dynamics(0.0, x, u), rtol=1e-14)
    np.testing.assert_allclose(fast.output(0.0, x, u), python.output(0.0, x, u), rtol=1e-14)


def test_rk45_matches_input_output_response(loop):
    """The compiled Dormand-Prince with scipy's error control, at tight tolerances."""
    sys, fast = loop
    Ts, Rs = T[:21], R[:21]
    ref = control.input_output_response(sys, Ts, Rs, solve_ivp_kwargs=TIGHT, return_states=True)
    got = simulate(fast, Ts, Rs, **TIGHT)
    assert relative_error(got.states, ref.states) < 1e-6
    assert relative_error(got.outputs, ref.outputs) < 1e-6


def test_rk45_takes_the_steps_of_solve_ivp(loop):
    """At default tolerances the compiled RK45 reproduces solve_ivp on the same right-hand
    side step for step (round-off only)."""
    import scipy.integrate
    sys, fast = loop
    U = R.reshape(1, -1)
    sol = scipy.integrate.solve_ivp(fast.rhs(_interpolator(T, U)), (T[0], T[-1]),
                                    np.zeros(3), t_eval=T)
    X = fast.integrate("rk45", T, U, np.zeros(3), T, {})[0]
    assert relative_error(X, sol.y) < 1e-12


def test_rk4_matches_fixed_step_python_control(loop):
    sys, fast = loop
    opts = rk4_options(0.01)
    ref = control.input_output_response(sys, T, R, solve_ivp_kwargs=opts, return_states=True)
    got = simulate(fast, T, R, solve_ivp_kwargs=opts)
    assert relative_error(got.states, ref.states) < 1e-12
    assert relative_error(got.outputs, ref.outputs) < 1e-12


def test_other_solvers_run_solve_ivp_on_the_compiled_rhs(loop):
    sys, fast = loop
    Ts, Rs = T[:6], R[:6]
    opts = dict(method="Radau", rtol=1e-8, atol=1e-10)
    ref = control.input_output_response(sys, Ts, Rs, solve_ivp_kwargs=opts, return_states=True)
    got = simulate(fast, Ts, Rs, **opts)
    assert relative_error(got.states, ref.states) < 1e-6


def test_discrete_steps_match(discrete_loop):
    sys, fast = discrete_loop
    Td = np.arange(0.0, 4.0 + 1e-9, 0.1)
    r = np.cos(Td)
    ref = control.input_output_response(sys, Td, r, return_states=True)
    got = simulate(fast, Td, r)
    assert relative_error(got.states, ref.states) < 1e-12
    assert relative_error(got.outputs, ref.outputs) < 1e-12


def test_parameters_are_arguments_not_constants(loop):
    """Another dead-zone width shares the generated module and its compiled code."""
    sys, fast = loop
    parts = list(sys.syslist)
    parts[2] = blocks.deadzone(1.2, 0.9, 0.35, -0.3, name="dz")
    other_sys = control.interconnect(parts, inplist=["r"], outlist=["y", "u[0]"],
                                     name="small")
    other = compile_system(other_sys, engine="numba")
    assert other.source_path == fast.source_path
    x, u = np.array([0.0, 0.1, 0.3]), np.array([0.4])
    np.testing.assert_allclose(other.dynamics(0.0, x, u), other_sys.dynamics(0.0, x, u),
                               rtol=1e-14)


def test_block_without_kernel_falls_back_with_a_warning():
    sat = control.nlsys(None, lambda t, x, u, p: np.tanh(u), inputs="e", outputs="u",
                        name="saturation")
    plant = control.ss(-1.0, 1.0, 1.0, 0.0, inputs="u", outputs="y", name="p")
    sys = control.interconnect([plant, sat, control.summing_junction(["r", "-y"], "e")],
                               inplist="r", outlist="y")
    with pytest.warns(NumbaFallbackWarning, match="saturation"):
        fast = compile_system(sys, engine="numba")
    assert not isinstance(fast, NumbaSystem)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not isinstance(compile_system(sys, engine="auto"), NumbaSystem)


@numba.njit(cache=True)
def _saturation_output(t, x, u, p):
    """A kernel in the allocating form only (no ``output_into``)."""
    return p[0] * np.tanh(u / p[0])


def test_allocating_and_in_place_kernels_work_side_by_side():
    """A kernel without the optional in-place form is called as before, next to the
    in-place dead-zone kernel; both give the Python blocks' values."""
    sat = control.nlsys(None, lambda t, x, u, p: 0.8 * np.tanh(u / 0.8), inputs="e",
                        outputs="v[0]", name="saturation")
    attach_kernel(sat, lambda: Kernel(_saturation_output, None, [0.8]))
    plant = control.ss(-1.0, 1.0, 1.0, 0.0, inputs="u[0]", outputs="y", name="p")
    sys = control.interconnect(
        [plant, sat, blocks.deadzone(1.2, 0.9, 0.2, -0.1, name="dz"),
         control.summing_junction(["r", "-y"], "e")], inplist="r", outlist=["y", "u[0]"])
    fast = compile_system(sys, engine="numba")
    source = fast.source_path.read_text()
    assert "_o0(t" in source and "_oi1(t" in source and "_oi0(t" not in source
    python = compile_system(sys)
    for x, u in ((np.array([0.3]), np.array([1.5])), (np.array([-0.2]), np.array([0.1]))):
        np.testing.assert_allclose(fast.dynamics(0.0, x, u), python.dynamics(0.0, x, u),
                                   rtol=1e-14)
        np.testing.assert_allclose(fast.output(0.0, x, u), python.output(0.0, x, u),
                                   rtol=1e-14)


def test_kernel_scratch_size_must_be_a_non_negative_integer():
    with pytest.raises(KernelError, match="-1"):
        Kernel(None, None, work_size=-1)


def test_auto_weighs_run_length_against_compile_time(loop):
    sys, _ = loop
    python = compile_system(sys)
    assert not pays_to_compile(python, 10, cached=True)
    assert pays_to_compile(python, 1e9, cached=False)
    assert pays_to_compile(python, None, cached=False)
    assert pays_to_compile(python, 10, cached=True, loaded=True)     # nothing left to pay
    fast = compile_system(sys, engine="numba")
    fast.warm_up()                        # the fixture's code is loaded: auto takes it
    assert isinstance(compile_system(sys, engine="auto", evaluations=10), NumbaSystem)
    assert isinstance(compile_system(sys, engine="auto", evaluations=1e9), NumbaSystem)


def test_unknown_engine_is_refused(loop):
    sys, _ = loop
    with pytest.raises(EngineError, match="'jax'"):
        compile_system(sys, engine="jax")
    with pytest.raises(ValueError, match="'jax'"):
        simulate(sys, T, R, engine="jax")


def test_default_engine_comes_from_the_environment(loop, monkeypatch):
    sys, _ = loop
    monkeypatch.setenv("ADAPTCTL_ENGINE", "jax")
    with pytest.raises(ValueError, match="'jax'"):
        simulate(sys, T, R)
    monkeypatch.setenv("ADAPTCTL_ENGINE", "python-control")
    ref = control.input_output_response(sys, T, R)
    np.testing.assert_array_equal(simulate(sys, T, R).outputs, ref.outputs)
