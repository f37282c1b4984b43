"""numba kernels of the robot controllers (4-36)/(4-38) and of robot_closed_loop against the
Python laws.

Compiling the five-bar terms and the laws takes tens of seconds on a cold numba cache: the
default suite runs the scenario's loop on the engine (RK45; Radau is slow); the hypothesis
comparisons and the longer runs are slow tests.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis import compile_system, simulate
from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.mrac.disturbance_decoupling import (
    SingleLinkModel,
    robot_add_controller,
    robot_closed_loop,
    robot_plain_controller,
)
from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel, FiveBarParameters

MODEL, THETA, QD = FiveBarModel(), FiveBarParameters().theta, QD_THESIS[:2]
B3 = [[1.0, 0.0, 0.5], [0.0, 1.0, 0.0], [0.2, 0.0, 1.0], [0.0, -1.0, 0.0]]
CONTROLLERS = {
    "add": robot_add_controller(MODEL, QD), "add-all": robot_add_controller(
        MODEL, QD, gamma=0.01, disturbance="all"),
    "add-matrix": robot_add_controller(MODEL, QD, gamma=0.05, disturbance=B3),
    "plain": robot_plain_controller(MODEL, QD)}
LOOPS = {"add": robot_closed_loop(MODEL, THETA, QD),
         "add-all": robot_closed_loop(MODEL, THETA, QD, gamma=0.02, disturbance="all"),
         "add-matrix": robot_closed_loop(MODEL, THETA, QD, gamma=0.05, disturbance=B3),
         "plain": robot_closed_loop(MODEL, THETA, QD, design="plain", disturbance="all")}
angle = st.floats(-0.5, 2.5, allow_nan=False)
small = st.floats(-3.0, 3.0, allow_nan=False)


def python_or_none(fn, *args):
    try:
        return fn(*args)
    except SingularConfigurationError:
        return None


def close(got, ref):
    scale = max(np.abs(ref).max(), 1.0)
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-10 * scale)


@settings(max_examples=120, deadline=None)
@given(st.sampled_from(sorted(CONTROLLERS)), angle, angle, small, small,
       st.lists(small, min_size=10, max_size=10))
@pytest.mark.slow
def test_controller_kernels_equal_the_python_laws(which, q1, q2, w1, w2, dtheta):
    ctrl = CONTROLLERS[which]
    k = kernel_of(ctrl)
    u, x = np.array([q1, q2, w1, w2]), MODEL.theta0 + np.array(dtheta)
    ref_y = python_or_none(ctrl.output, 0.0, x, u)
    got_y, got_dx = k.output(0.0, x, u, k.params), k.update(0.0, x, u, k.params)
    if ref_y is None:
        assert np.isnan(got_y).all() and np.isnan(got_dx).all()
        return
    close(got_y, ref_y)
    close(got_dx, ctrl.dynamics(0.0, x, u))


@settings(max_examples=120, deadline=None)
@given(st.sampled_from(sorted(LOOPS)), angle, angle, small, small,
       st.lists(small, min_size=10, max_size=10), st.lists(small, min_size=4, max_size=4))
@pytest.mark.slow
def test_closed_loop_kernels_equal_the_python_loop(which, q1, q2, w1, w2, dtheta, d):
    loop = LOOPS[which]
    k = kernel_of(loop)
    x = np.concatenate([[q1, q2, w1, w2], MODEL.theta0 + np.array(dtheta)])
    u = np.array(d[:loop.ninputs])
    ref = python_or_none(loop.dynamics, 0.0, x, u)
    got = k.update(0.0, x, u, k.params)
    if ref is None:
        assert np.isnan(got).all()
        return
    close(got, ref)
    close(k.output(0.0, x, u, k.params), loop.output(0.0, x, u))
    assert not k.feedthrough


def test_a_model_without_compiled_terms_has_no_kernel():
    model = SingleLinkModel()
    assert kernel_of(robot_add_controller(model, [0.5], adaptation_gain=1.0)) is None
    assert kernel_of(robot_closed_loop(model, model.theta_nominal, [0.5],
                                       adaptation_gain=1.0)) is None


@pytest.mark.slow
def test_composed_loop_on_the_numba_engine_equals_python_control():
    import control

    from adaptctl.plants.five_bar import five_bar_robot
    plant, ctrl = five_bar_robot(disturbance="active"), CONTROLLERS["add"]
    loop = control.interconnect([plant, ctrl], inplist=["d1", "d2"],
                                outlist=list(plant.output_labels) + ["tau1", "tau2"])
    T = np.linspace(0.0, 0.3, 31)
    U = np.vstack([np.sin(3 * T), np.cos(2 * T)])
    x0 = np.concatenate([[0.1, 0.2, 0.0, 0.0], MODEL.theta0])
    tight = dict(rtol=1e-10, atol=1e-12)
    ref = simulate(loop, T, U, x0, engine="python-control", solve_ivp_kwargs=tight)
    res = simulate(compile_system(loop, engine="numba"), T, U, x0, solve_ivp_kwargs=tight)
    assert np.abs(res.outputs - ref.outputs).max() <= 1e-6 * np.abs(ref.outputs).max()


@pytest.mark.parametrize("gamma", [0.1, pytest.param(0.01, marks=pytest.mark.slow)])  # RK45, Radau
def test_scenario_loop_on_the_numba_engine_equals_input_output_response(gamma):
    import control

    from adaptctl.scenarios import robot_add
    prob = robot_add.simulation_problem(t_final=0.5, gamma=gamma)
    sys, T, U, X0 = prob["sys"], prob["timepts"], prob["inputs"], prob["X0"]
    opts = dict(prob["solve_ivp_kwargs"], rtol=1e-10, atol=1e-12)
    ref = control.input_output_response(sys, T, U, X0, solve_ivp_kwargs=opts,
                                        return_states=True)
    fast = compile_system(sys, engine="numba")
    res = simulate(fast, T, U, X0, solve_ivp_kwargs=opts, return_states=True)
    assert np.abs(res.states - ref.states).max() <= 1e-6 * np.abs(ref.states).max()
    assert np.abs(res.outputs - ref.outputs).max() <= 1e-6 * np.abs(ref.outputs).max()


@pytest.mark.slow
def test_compiled_radau_repeats_scipy_radau_on_the_stiff_robot_loop():
    import scipy.integrate

    from adaptctl.analysis.simulation.response import _interpolator
    from adaptctl.scenarios import robot_add
    prob = robot_add.simulation_problem(t_final=1.0, gamma=0.01)
    T, U, X0, opts = prob["timepts"], prob["inputs"], prob["X0"], prob["solve_ivp_kwargs"]
    assert opts["method"] == "Radau"
    fast = compile_system(prob["sys"], engine="numba")
    ref = scipy.integrate.solve_ivp(fast.rhs(_interpolator(T, U)), (T[0], T[-1]), X0,
                                    t_eval=T, **opts)
    X = fast.integrate("radau", T, U, X0, T, {k: v for k, v in opts.items() if k != "method"})[0]
    assert np.abs(X - ref.y).max() <= 1e-10 * np.abs(ref.y).max()


@pytest.mark.slow
def test_robot_add_scenario_on_the_numba_engine_keeps_its_numbers(monkeypatch):
    """The engine changes the metrics only at the solvers' tolerance (a round-off difference
    of the kernels may flip a step's acceptance): 1e-5 relative, the verdicts unchanged."""
    from adaptctl.analysis.simulation.numba_codegen import NumbaSystem
    from adaptctl.scenarios import robot_add
    from adaptctl.scenarios.robot_add_problem import compiled_loop

    def metrics(engine):
        monkeypatch.setenv("ADAPTCTL_ENGINE", engine)
        return robot_add.run(t_final=3.0).metrics
    python, numba = metrics("compiled"), metrics("numba")
    prob = robot_add.simulation_problem(t_final=0.1)
    assert isinstance(compiled_loop(prob), NumbaSystem)

    def compare(a, b, path="$"):
        if isinstance(b, dict):
            for k in b:
                compare(a[k], b[k], f"{path}.{k}")
        elif isinstance(b, list):
            for i, (x, y) in enumerate(zip(a, b, strict=True)):
                compare(x, y, f"{path}[{i}]")
        elif isinstance(b, float):
            assert a == pytest.approx(b, rel=1e-5, abs=1e-12), path
        else:
            assert a == b, path
    compare(numba, python)


class _TermsOnly:
    """The five-bar model offering only the allocating compiled terms."""

    n_params = MODEL.n_params

    def numba_terms(self):
        return MODEL.numba_terms()


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(LOOPS)), angle, angle, small, small,
       st.lists(small, min_size=10, max_size=10), st.lists(small, min_size=4, max_size=4),
       st.floats(-1e6, 1e6))
@pytest.mark.slow
def test_in_place_loop_forms_equal_the_allocating_ones_exactly(which, q1, q2, w1, w2, dtheta,
                                                                d, junk):
    k = kernel_of(LOOPS[which])
    x = np.concatenate([[q1, q2, w1, w2], MODEL.theta0 + np.array(dtheta)])
    u = np.array(d[:LOOPS[which].ninputs])
    dx, y = k.update(0.0, x, u, k.params), k.output(0.0, x, u, k.params)
    for fill in (junk, np.nan):
        work = np.full(k.work_size, fill)
        out = np.full(dx.size, fill)
        assert k.update_into(0.0, x, u, k.params, out, work) is out
        np.testing.assert_array_equal(out, dx)
        out = np.full(y.size, fill)
        k.output_into(0.0, x, u, k.params, out, np.full(k.work_size, fill))
        np.testing.assert_array_equal(out, y)


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(CONTROLLERS)), angle, angle, small, small, st.floats(-1e6, 1e6))
def test_in_place_controller_forms_equal_the_allocating_ones_exactly(which, q1, q2, w1, w2,
                                                                      junk):
    k = kernel_of(CONTROLLERS[which])
    u, x = np.array([q1, q2, w1, w2]), MODEL.theta0
    y, dx = k.output(0.0, x, u, k.params), k.update(0.0, x, u, k.params)
    out = np.full(y.size, junk)
    k.output_into(0.0, x, u, k.params, out, np.full(k.work_size, junk))
    np.testing.assert_array_equal(out, y)
    out = np.full(dx.size, junk)
    k.update_into(0.0, x, u, k.params, out, np.full(k.work_size, junk))
    np.testing.assert_array_equal(out, dx)


@pytest.mark.slow
def test_a_model_with_only_allocating_terms_gives_the_same_kernel_values():
    from adaptctl.mrac.disturbance_decoupling import RobotGains
    from adaptctl.mrac.disturbance_decoupling.kernels import closed_loop_kernel, controller_kernel
    gains, B = RobotGains.build(2, 10), np.eye(4, 2)
    x = np.concatenate([[0.3, 1.2, 0.1, -0.2], MODEL.theta0 + 0.1])
    u = np.array([0.5, -0.5])
    for make in (lambda m: closed_loop_kernel(m, THETA, QD, gains, B),
                 lambda m: controller_kernel(m, QD, gains, B)):
        k, ref = make(_TermsOnly()), make(MODEL)
        xx, uu = (x, u) if ref.feedthrough is False else (x[4:], x[:4])
        for f in ("update", "output"):
            np.testing.assert_array_equal(getattr(k, f)(0.0, xx, uu, k.params),
                                          getattr(ref, f)(0.0, xx, uu, ref.params))
        work = np.full(k.work_size, 7.0)
        out = np.full(ref.update(0.0, xx, uu, ref.params).size, 7.0)
        k.update_into(0.0, xx, uu, k.params, out, work)
        np.testing.assert_array_equal(out, ref.update(0.0, xx, uu, ref.params))
