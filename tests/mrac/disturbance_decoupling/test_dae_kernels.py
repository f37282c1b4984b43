"""numba kernels of the index-reduced DAE model and of the DAE ADD controller against their
Python functions, and the dae-add loop on the numba engine.

Slow: compiling the sympy-derived laws takes tens of seconds on a cold numba cache.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis import compile_system, simulate
from adaptctl.analysis.dae import cartesian_pendulum
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.mrac.disturbance_decoupling import design_add

pytestmark = pytest.mark.slow

DESIGN = design_add(cartesian_pendulum(), gamma=0.2, point=[0.3, -0.95, 0.0, 0.0])
PLANT = DESIGN.regularization.to_iosystem(theta=[0.5], stabilization="baumgarte", alpha=10.0,
                                          include_states=True)
small = st.floats(-1.0, 1.0, allow_nan=False)


def close(got, ref):
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-10 * max(np.abs(ref).max(), 1.0))


@settings(max_examples=80, deadline=None)
@given(st.lists(small, min_size=4, max_size=4), small, small)
def test_reduced_dae_kernel_equals_the_python_model(x, u, w):
    k = kernel_of(PLANT)
    x = np.array([0.3, -0.95, 0.0, 0.0]) + 0.2 * np.array(x)
    u = np.array([u, w])
    close(k.update(0.0, x, u, k.params), PLANT.dynamics(0.0, x, u))
    close(k.output(0.0, x, u, k.params), PLANT.output(0.0, x, u))


@settings(max_examples=80, deadline=None)
@given(st.lists(small, min_size=4, max_size=4), small, small)
def test_dae_controller_kernel_equals_the_python_law(x, theta_hat, r):
    ctrl = DESIGN.controller
    k = kernel_of(ctrl)
    inp = np.concatenate([np.array([0.3, -0.95, 0.0, 0.0]) + 0.2 * np.array(x), [0.3 + 0.1 * r]])
    xhat = np.array([theta_hat])
    close(k.output(0.0, xhat, inp, k.params), ctrl.output(0.0, xhat, inp))
    close(k.update(0.0, xhat, inp, k.params), ctrl.dynamics(0.0, xhat, inp))


def test_dae_closed_loop_on_the_numba_engine_equals_the_python_engine():
    loop = DESIGN.closed_loop([0.5], theta_hat0=[0.1])
    x0 = DESIGN.regularization.consistent_state([0.3, -0.95, 0.0, 0.0], fixed=["px", "vx"])
    T = np.linspace(0.0, 1.0, 51)
    U = np.vstack([np.full_like(T, 0.35), 0.2 * np.sin(3 * T)])
    X0 = np.concatenate([x0, [0.1]])
    tight = dict(rtol=1e-10, atol=1e-12)
    # (input_output_response sweeps the controller at x = 0, where its feedback is singular)
    ref = simulate(loop, T, U, X0, solve_ivp_kwargs=tight, engine="python")
    fast = compile_system(loop, engine="numba")
    res = simulate(fast, T, U, X0, solve_ivp_kwargs=tight)
    assert np.abs(res.outputs - ref.outputs).max() <= 1e-6 * np.abs(ref.outputs).max()


@settings(max_examples=60, deadline=None)
@given(st.lists(small, min_size=2, max_size=2), small, small)
def test_standardized_law_kernel_equals_the_python_law(zeta, theta_hat, r):
    loop = DESIGN.standardized_closed_loop([0.5], theta_hat0=[0.1])
    law = loop.syslist[1]
    k = kernel_of(law)
    inp = np.array([0.3 + 0.3 * zeta[0], 0.3 * zeta[1], 0.3 + 0.1 * r])  # zeta, then r
    xhat = np.array([theta_hat])
    close(k.output(0.0, xhat, inp, k.params), law.output(0.0, xhat, inp))
    close(k.update(0.0, xhat, inp, k.params), law.dynamics(0.0, xhat, inp))


def test_standardized_loop_on_the_numba_engine_equals_the_python_engine():
    import warnings

    from adaptctl.analysis import rk4_options
    from adaptctl.analysis.simulation.numba_codegen import NumbaFallbackWarning
    loop = DESIGN.standardized_closed_loop([0.5], theta_hat0=[0.1])
    T = np.linspace(0.0, 1.0, 51)
    U = np.vstack([np.full_like(T, 0.35), 0.2 * np.sin(3 * T)])
    X0 = np.concatenate([DESIGN.standardization.transform([0.3, -0.95, 0.0, 0.0]), [0.1]])
    steps = rk4_options(0.01)
    ref = simulate(loop, T, U, X0, solve_ivp_kwargs=steps, engine="python")
    with warnings.catch_warnings():
        warnings.simplefilter("error", NumbaFallbackWarning)
        res = simulate(compile_system(loop, engine="numba"), T, U, X0, solve_ivp_kwargs=steps)
    assert np.abs(res.outputs - ref.outputs).max() <= 1e-9
