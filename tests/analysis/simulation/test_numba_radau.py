"""The compiled Radau of the numba engine against scipy's Radau and input_output_response.

A stiff loop (poles at -2000 and -0.5) through a dead-zone that stays on its right branch, so
that the right-hand side is smooth: across a kink of the dead-zone both Radau runs are only
as accurate as the error control (1e-4 here) and a round-off difference may take either of
them to another step sequence. The robot loop (smooth, nonlinear) is checked in
``tests/mrac/disturbance_decoupling/test_robot_kernels.py`` (slow).
"""

import control
import numpy as np
import pytest
import scipy.integrate

from adaptctl import blocks
from adaptctl.analysis import compile_system, simulate
from adaptctl.analysis.simulation.response import _interpolator


def stiff_loop():
    plant = control.ss([[-2000.0, 1.0], [-3.0, -0.5]], [[2000.0], [1.0]], [[0.1, 0.1]],
                       [[0.0]], inputs="u[0]", outputs="y", name="plant")
    parts = [plant, blocks.deadzone(1.2, 0.9, 0.2, -0.1, name="dz"),
             control.summing_junction(["r", "-y"], "v[0]")]
    return control.interconnect(parts, inplist=["r"], outlist=["y", "u[0]"], name="stiff")


@pytest.fixture(scope="module")
def loop():
    sys = stiff_loop()
    return sys, compile_system(sys, engine="numba")


T = np.linspace(0.0, 1.5, 16)
R = np.full(T.shape, 3.0)          # constant: the interpolated input has no kinks
OPTIONS = dict(method="Radau", rtol=1e-6, atol=1e-9, max_step=0.2)


def test_compiled_radau_repeats_scipy_radau_to_round_off(loop):
    sys, fast = loop
    x0 = np.array([0.3, -0.2])
    ref = scipy.integrate.solve_ivp(fast.rhs(_interpolator(T, R.reshape(1, -1))), (T[0], T[-1]),
                                    x0, t_eval=T, **OPTIONS)
    X, Y, status, t_stop, k = fast.integrate("radau", T, R.reshape(1, -1), x0, T,
                                             {k: v for k, v in OPTIONS.items() if k != "method"})
    assert status == 0 and k == T.size and t_stop == T[-1]
    assert np.abs(X - ref.y).max() <= 1e-11 * np.abs(ref.y).max()


def test_simulate_runs_radau_compiled_as_input_output_response(loop):
    sys, fast = loop
    tight = dict(OPTIONS, rtol=1e-10, atol=1e-12)
    ref = control.input_output_response(sys, T, R, [0.3, -0.2], solve_ivp_kwargs=tight)
    res = simulate(fast, T, R, [0.3, -0.2], solve_ivp_kwargs=tight)
    assert np.abs(res.outputs - ref.outputs).max() <= 1e-6 * np.abs(ref.outputs).max()
