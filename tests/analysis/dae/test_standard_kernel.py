"""numba kernel of the standardized DAE in ``x`` (the regular feedback and the index-one
model) against its Python functions, and a short run on the numba engine."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis import compile_system, rk4_options, simulate
from adaptctl.analysis.dae import cartesian_pendulum, standardize
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.analysis.simulation.numba_codegen import NumbaFallbackWarning

POINT = np.array([0.3, -0.95, 0.0, 0.0])
small = st.floats(-1.0, 1.0, allow_nan=False)


@pytest.fixture(scope="module")
def system():
    std = standardize(cartesian_pendulum(), point=POINT)
    return std, std.to_iosystem(theta=[0.5], coordinates="x")


@settings(max_examples=60, deadline=None)
@given(st.lists(small, min_size=4, max_size=4), small, small)
def test_kernel_equals_the_python_model(system, x, v, w):
    std, sys = system
    k = kernel_of(sys)
    x = std.regularization.consistent_state(POINT + 0.2 * np.array(x))
    u = np.array([v, w])
    ref = sys.dynamics(0.0, x, u)
    np.testing.assert_allclose(k.update(0.0, x, u, k.params), ref, rtol=1e-10,
                               atol=1e-12 * max(np.abs(ref).max(), 1.0))
    np.testing.assert_allclose(k.output(0.0, x, u, k.params), sys.output(0.0, x, u),
                               rtol=1e-12, atol=1e-14)


def test_run_on_the_numba_engine_equals_the_python_engine(system):
    std, sys = system
    T = np.linspace(0.0, 0.5, 26)
    U = np.vstack([-0.5 * np.ones_like(T), 0.2 * np.sin(3 * T)])
    x0 = std.regularization.consistent_state(POINT)
    steps = rk4_options(0.01)
    ref = simulate(sys, T, U, x0, solve_ivp_kwargs=steps, engine="python")
    with warnings.catch_warnings():
        warnings.simplefilter("error", NumbaFallbackWarning)
        res = simulate(compile_system(sys, engine="numba"), T, U, x0, solve_ivp_kwargs=steps)
    assert np.abs(res.outputs - ref.outputs).max() <= 1e-9


@pytest.fixture(scope="module")
def zeta_system():
    std = standardize(cartesian_pendulum(), point=POINT)
    return std, std.to_iosystem(theta=[0.5])


@settings(max_examples=40, deadline=None)
@given(st.lists(small, min_size=2, max_size=2), small, small)
def test_zeta_kernel_equals_the_python_model(zeta_system, s, v, w):
    std, sys = zeta_system
    k = kernel_of(sys)
    s = std.transform(POINT) + 0.3 * np.array(s)
    u = np.array([v, w])
    ref = sys.dynamics(0.0, s, u)
    np.testing.assert_allclose(k.update(0.0, s, u, k.params), ref, rtol=1e-9,
                               atol=1e-10 * max(np.abs(ref).max(), 1.0))
    np.testing.assert_allclose(k.output(0.0, s, u, k.params), sys.output(0.0, s, u),
                               rtol=1e-12, atol=1e-13)


def test_zeta_run_on_the_numba_engine_equals_the_python_engine(zeta_system):
    std, sys = zeta_system
    T = np.linspace(0.0, 0.5, 26)
    U = np.vstack([-0.5 * np.ones_like(T), 0.2 * np.sin(3 * T)])
    s0 = std.transform(POINT)
    steps = rk4_options(0.01)
    ref = simulate(sys, T, U, s0, solve_ivp_kwargs=steps, engine="python")
    with warnings.catch_warnings():
        warnings.simplefilter("error", NumbaFallbackWarning)
        res = simulate(compile_system(sys, engine="numba"), T, U, s0, solve_ivp_kwargs=steps)
    assert np.abs(res.outputs - ref.outputs).max() <= 1e-9
