"""numba kernels of the sympy-derived backstepping blocks (plant, tuning-function controller,
closed loop) against their Python functions, and the loops on the numba engine."""

import warnings

import control
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.simulation import simulate
from adaptctl.analysis.simulation.engine import compile_system
from adaptctl.analysis.simulation.fixed_step import rk4_options
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.analysis.simulation.numba_codegen import NumbaFallbackWarning
from adaptctl.mrac.disturbance_decoupling import LowerTriangularSystem, design_add_backstepping

x1, x2, x3, x4 = sp.symbols("x1 x2 x3 x4")
th1, th2, w1, w2 = sp.symbols("theta1 theta2 w1 w2")
THETA = np.array([-0.7, 1.2])
small = st.floats(-1.0, 1.0, allow_nan=False)


@pytest.fixture(scope="module")
def design():
    sys = LowerTriangularSystem(
        [[x1, x2], [x3, x4]],
        [[[x1, 0], [0, x1 * x3]], [[0, sp.sin(x1)], [x2 * x3, 0]]],
        [[[sp.Rational(1, 2), 0], [0, x2]], [[0, sp.Rational(3, 10)], [x4 / 5, 0]]],
        [th1, th2], [w1, w2])
    return design_add_backstepping(sys, 0.5, c=[[1.0, 1.5], [1.0, 1.5]], adaptation_gain=1.0)


@pytest.fixture(scope="module")
def blocks(design):
    return {"plant": design.system.plant(THETA), "controller": design.controller,
            "loop": design.closed_loop(THETA)}


def close(got, ref):
    ref = np.asarray(ref, dtype=float)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * max(np.abs(ref).max(), 1.0))


@pytest.mark.parametrize("kind", ["plant", "controller", "loop"])
@settings(max_examples=40, deadline=None)
@given(values=st.lists(small, min_size=8, max_size=8))
def test_kernel_equals_the_python_block(blocks, kind, values):
    sys = blocks[kind]
    k = kernel_of(sys)
    v = 2.0 * np.array(values)
    x, u = v[:sys.nstates], v[sys.nstates:sys.nstates + sys.ninputs]
    close(k.update(0.0, x, u, k.params), sys.dynamics(0.0, x, u))
    close(k.output(0.0, x, u, k.params), sys.output(0.0, x, u))


def test_feedthrough_is_read_from_the_output_expressions(blocks):
    assert not kernel_of(blocks["plant"]).feedthrough
    assert kernel_of(blocks["controller"]).feedthrough
    assert not kernel_of(blocks["loop"]).feedthrough


@pytest.mark.parametrize("kind", ["interconnected", "joint"])
def test_loops_on_the_numba_engine_equal_the_python_engine(design, blocks, kind):
    loop = blocks["loop"] if kind == "joint" else control.interconnect(
        [blocks["plant"], blocks["controller"]], inplist=["w1", "w2"], inputs=["w1", "w2"],
        outlist=["x1", "x3"], outputs=["y1", "y2"])
    X0 = np.array([0.3, -0.2, 0.1, 0.2, 0.0, 0.0])
    T = np.linspace(0.0, 0.5, 26)
    U = np.vstack([0.3 * np.sin(4 * T), 0.2 * np.cos(3 * T)])
    steps = rk4_options(0.01)                  # the same steps on both engines
    ref = simulate(loop, T, U, X0, solve_ivp_kwargs=steps, engine="python")
    with warnings.catch_warnings():
        warnings.simplefilter("error", NumbaFallbackWarning)
        fast = compile_system(loop, engine="numba")
        res = simulate(fast, T, U, X0, solve_ivp_kwargs=steps)
    assert np.abs(res.outputs - ref.outputs).max() <= 1e-9
