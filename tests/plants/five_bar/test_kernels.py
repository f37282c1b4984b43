"""numba kernels of the five-bar robot against its Python functions.

Slow: compiling the closed-form terms takes tens of seconds on a cold numba cache. Where the
Python function raises SingularConfigurationError (the loop cannot close, links 3 and 4
aligned) the kernel returns NaN, and the engine raises the named error (last tests).
"""

import re

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from adaptctl.analysis import compile_system, simulate
from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.plants.five_bar import (
    FiveBarModel,
    FiveBarParameters,
    five_bar_robot,
    simulate_five_bar,
)
from adaptctl.plants.five_bar.kernels import passive
from adaptctl.plants.five_bar.kinematics import _passive

pytestmark = pytest.mark.slow

P = FiveBarParameters()
ROBOTS = {"all": five_bar_robot(), "active": five_bar_robot(disturbance="active"),
          "matrix": five_bar_robot(disturbance=[[1.0, 0.5], [0.0, 1.0], [0.3, 0.0], [0.0, -2.0]]),
          "mirror": five_bar_robot(branch=-1)}
angle = st.floats(-np.pi, np.pi, allow_nan=False)
rate = st.floats(-5.0, 5.0, allow_nan=False)
torque = st.floats(-20.0, 20.0, allow_nan=False)


def python_or_none(fn, *args):
    try:
        return fn(*args)
    except SingularConfigurationError:
        return None


@settings(max_examples=200, deadline=None)
@given(angle, angle, st.sampled_from([1, -1]))
def test_passive_angles_equal_the_closed_form_or_nan_where_it_raises(q1, q2, branch):
    ref = python_or_none(_passive, q1, q2, P, branch)
    got = passive(q1, q2, np.asarray(P.l, dtype=float), P.d, float(branch))
    if ref is None:
        assert np.isnan(got).all()
    else:
        np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-13)


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(sorted(ROBOTS)), angle, angle, rate, rate,
       st.lists(torque, min_size=6, max_size=6))
def test_robot_kernel_equals_the_python_block(which, q1, q2, w1, w2, u):
    robot = ROBOTS[which]
    k = kernel_of(robot)
    x = np.array([q1, q2, w1, w2])
    u = np.array(u[:robot.ninputs])
    ref = python_or_none(robot.dynamics, 0.0, x, u)
    got = k.update(0.0, x, u, k.params)
    y = k.output(0.0, x, u, k.params)
    if ref is None:
        assert np.isnan(got).all() and np.isnan(y).all()
        return
    scale = max(np.abs(ref).max(), 1.0)
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-11 * scale)
    np.testing.assert_allclose(y, robot.output(0.0, x, u), rtol=1e-11, atol=1e-11)
    assert not k.feedthrough


@settings(max_examples=150, deadline=None)
@given(angle, angle, rate, rate, rate, rate, rate, rate, st.booleans())
def test_model_terms_equal_the_python_model(q1, q2, w1, w2, a1, a2, b1, b2, with_theta):
    model = FiveBarModel()
    fn, p = model.numba_terms()
    qa, dqa, a, b = np.array([q1, q2]), np.array([w1, w2]), np.array([a1, a2]), \
        np.array([b1, b2])
    theta = P.theta if with_theta else None
    ref = python_or_none(model.terms, qa, dqa, a, b, theta)
    got = fn(qa, dqa, a, b, P.theta if with_theta else np.zeros(10), p)
    if ref is None:
        assert np.isnan(got[0][2:]).all() and all(np.isnan(v).all() for v in got[1:])
        return
    assume(abs(np.sin(q1 + ref.q[2] - q2 - ref.q[3])) > 1e-3)   # well conditioned W
    for g, r in zip(got, (ref.q, ref.W, ref.Y), strict=False):
        np.testing.assert_allclose(g, r, rtol=1e-9, atol=1e-9 * max(np.abs(r).max(), 1.0))
    if with_theta:
        for g, r in zip(got[3:], (ref.Mr, ref.Cr, ref.Gr), strict=True):
            np.testing.assert_allclose(g, r, rtol=1e-9, atol=1e-9 * max(np.abs(r).max(), 1.0))


def test_numba_engine_simulates_the_robot_as_python_does():
    robot = ROBOTS["all"]
    T = np.linspace(0.0, 0.2, 21)
    U = np.vstack([2.0 * np.ones_like(T), -1.0 * np.ones_like(T), np.sin(T)[None].repeat(4, 0)])
    x0 = [0.0, 0.0, 0.1, -0.1]
    tight = dict(rtol=1e-10, atol=1e-12)
    ref = simulate(robot, T, U, x0, engine="python-control", solve_ivp_kwargs=tight)
    fast = compile_system(robot, engine="numba")
    res = simulate(fast, T, U, x0, solve_ivp_kwargs=tight)
    scale = np.abs(ref.outputs).max()
    assert np.abs(res.outputs - ref.outputs).max() <= 1e-6 * scale


NUMBER = re.compile(r"-?\d+\.?\d*(?:e-?\d+)?")


def singular_message(fn, **kw):
    with pytest.raises(SingularConfigurationError) as info:
        fn(ROBOTS["all"], [0.0, 2.0], 0.0, [0.0] * 4, **kw)
    return str(info.value)


@pytest.mark.parametrize("method", ["RK45", "Radau"])
def test_a_singular_pose_still_raises_the_named_error(method):
    # no torque: the arms fall into a singular pose; the message names the same pose (a
    # solver's trial stage beyond the workspace, equal to the solver's round-off)
    for fn in (simulate, simulate_five_bar):
        python = singular_message(fn, method=method, engine="python")
        numba = singular_message(fn, method=method, engine="numba")
        assert NUMBER.sub("#", numba) == NUMBER.sub("#", python)
        np.testing.assert_allclose([float(v) for v in NUMBER.findall(numba)],
                                   [float(v) for v in NUMBER.findall(python)], rtol=1e-4)
    assert "the loop cannot close at qa=" in singular_message(simulate, method=method,
                                                               engine="numba")


@pytest.mark.parametrize("method", ["RK45", "Radau"])
def test_simulate_five_bar_of_a_numba_system_stops_as_python_does(method):
    # the compiled run without the event fails or comes near the singular pose: it is
    # repeated with the event, so the error names the same pose and time
    fast = compile_system(ROBOTS["all"], engine="numba")
    with pytest.raises(SingularConfigurationError) as info:
        simulate_five_bar(fast, [0.0, 2.0], 0.0, [0.0] * 4, method=method)
    python = singular_message(simulate_five_bar, method=method, engine="python")
    assert NUMBER.sub("#", str(info.value)) == NUMBER.sub("#", python)


def test_simulate_five_bar_of_a_numba_system_far_from_singular_poses():
    from adaptctl.scenarios import robot_add
    prob = robot_add.simulation_problem(t_final=0.5)
    fast = compile_system(prob["sys"], engine="numba")
    args = (prob["timepts"], prob["inputs"], prob["X0"])
    kw = dict(states=(0, 1), solve_ivp_kwargs=prob["solve_ivp_kwargs"])
    res = simulate_five_bar(fast, *args, **kw)
    ref = simulate_five_bar(prob["sys"], *args, engine="python", **kw)
    assert np.abs(res.outputs - ref.outputs).max() <= 1e-6 * np.abs(ref.outputs).max()


@settings(max_examples=60, deadline=None)
@given(angle, angle, rate, rate, rate, rate, st.booleans(), st.floats(-1e6, 1e6))
def test_model_terms_into_ignores_its_scratch_and_equals_model_terms(q1, q2, w1, w2, a1, b1,
                                                                     with_theta, junk):
    fn, p, nwork = FiveBarModel().numba_terms_into()
    args = (np.array([q1, q2]), np.array([w1, w2]), np.array([a1, -a1]), np.array([b1, 0.5]),
            P.theta if with_theta else np.zeros(10), p)
    ref = FiveBarModel().numba_terms()[0](*args)
    for fill in (junk, np.nan):
        w = np.full(nwork + 3, fill)
        got = fn(*args, w)
        for g, r in zip(got, ref, strict=True):
            np.testing.assert_array_equal(g, r.ravel())      # matrices flat
        np.testing.assert_array_equal(w[nwork:], fill)      # nothing beyond its scratch
