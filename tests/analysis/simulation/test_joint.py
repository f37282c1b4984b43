"""Blocks with one joint update/output law: python-control semantics, evaluated once compiled."""

import control
import numpy as np
import pytest

from adaptctl.analysis import JointIOSystem, compile_system, joint_nlsys, simulate
from adaptctl.mrac.disturbance_decoupling import robot_add_controller
from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel


def adaptive_gain(calls=None, dt=0, name="gain"):
    """y = k u, k' = -g u (y - y_m) (Euler step in discrete time), counting law evaluations."""
    def law(t, x, u, params):
        if calls is not None:
            calls.append(t)
        y = x[0] * u[0]
        rate = -params["g"] * u[0] * (y - u[1])
        return (x + dt * rate if dt else np.array([rate])), np.array([y])
    return joint_nlsys(law, inputs=["u", "ym"], outputs=["y"], states=["k"], params={"g": 2.0},
                       name=name, dt=dt)


def loop(calls=None):
    plant = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="y", outputs="yp",
                       name="plant")
    model = control.ss([[-2.0]], [[2.0]], [[1.0]], [[0.0]], inputs="r", outputs="ym",
                       name="model")
    err = control.summing_junction(["r", "-yp"], "u", name="err")
    return control.interconnect([plant, model, err, adaptive_gain(calls)], inplist="r",
                                outlist=["yp", "ym", "y"], name="loop")


def test_joint_block_is_an_ordinary_python_control_system():
    block = adaptive_gain()
    assert isinstance(block, control.NonlinearIOSystem) and isinstance(block, JointIOSystem)
    x, u = np.array([0.7]), np.array([0.3, 0.1])
    dx, y = block.law(0.0, x, u, block.params)
    np.testing.assert_array_equal(block.output(0.0, x, u), y)
    np.testing.assert_array_equal(block.dynamics(0.0, x, u), dx)
    assert block.input_labels == ["u", "ym"] and block.state_labels == ["k"]


def test_compiled_loop_evaluates_the_law_once_per_right_hand_side():
    calls = []
    sys = loop(calls)
    rhs = compile_system(sys).rhs(lambda t: np.array([1.0]))
    rhs(0.0, np.array([0.1, 0.2, 0.5]))
    assert len(calls) == 1
    calls.clear()
    sys.dynamics(0.0, np.array([0.1, 0.2, 0.5]), [1.0])
    assert len(calls) > 1                       # python-control evaluates output and update apart


def test_compiled_joint_loop_matches_input_output_response():
    sys = loop()
    T = np.linspace(0.0, 8.0, 161)
    R = np.sign(np.sin(0.8 * T))
    opts = dict(rtol=1e-10, atol=1e-12)
    ref = control.input_output_response(sys, T, R, [0.0, 0.0, 0.2], solve_ivp_kwargs=opts)
    fast = simulate(sys, T, R, [0.0, 0.0, 0.2], **opts)
    np.testing.assert_allclose(fast.states, ref.states, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(fast.outputs, ref.outputs, rtol=1e-6, atol=1e-9)
    fast_rhs = compile_system(sys)
    x = np.array([0.3, -0.2, 0.9])
    np.testing.assert_allclose(fast_rhs.dynamics(0.1, x, [0.4]), sys.dynamics(0.1, x, [0.4]))


def test_joint_block_in_a_structural_loop_and_in_discrete_time():
    # y_m = 0.5 y feeds the gain's own input: a structural loop (y does not depend on y_m),
    # settled by sweeps with the plain output function
    gain = adaptive_gain()
    half = control.ss([], [], [], [[0.5]], inputs="y", outputs="ym", name="half")
    sys = control.interconnect([gain, half], inplist="u", outlist="y", name="loop")
    fast = compile_system(sys)
    assert fast.loops == [["gain"]]
    x, u = np.array([0.4]), [1.0]
    np.testing.assert_allclose(fast.dynamics(0.0, x, u), sys.dynamics(0.0, x, u))
    T = np.linspace(0, 3, 31)
    opts = dict(rtol=1e-10, atol=1e-12)
    ref = control.input_output_response(sys, T, 1.0, [0.4], solve_ivp_kwargs=opts)
    np.testing.assert_allclose(simulate(sys, T, 1.0, [0.4], **opts).outputs, ref.outputs,
                               rtol=1e-6, atol=1e-9)

    dgain = adaptive_gain(dt=0.1)
    dplant = control.ss([[0.9]], [[0.1]], [[1.0]], [[0.0]], inputs="y", outputs="yp", dt=0.1,
                        name="plant")
    derr = control.summing_junction(["r", "-yp"], "u", name="err", dt=0.1)
    dym = control.ss([], [], [], [[1.0]], inputs="r", outputs="ym", dt=0.1, name="ym")
    dsys = control.interconnect([dplant, derr, dgain, dym], inplist="r", outlist="yp", dt=0.1)
    T = np.arange(0, 40) * 0.1
    ref = control.input_output_response(dsys, T, 1.0, [0.0, 0.5])
    np.testing.assert_allclose(simulate(dsys, T, 1.0, [0.0, 0.5]).states, ref.states,
                               rtol=1e-12, atol=1e-14)


def test_robot_controller_is_a_joint_block_with_the_law_of_4_36():
    ctrl = robot_add_controller(FiveBarModel(), QD_THESIS[:2])
    assert isinstance(ctrl, JointIOSystem)
    x = ctrl.x0 + 0.01
    u = np.array([0.2, 0.3, -0.1, 0.4])
    dx, tau = ctrl.law(0.0, x, u, {})
    np.testing.assert_array_equal(ctrl.output(0.0, x, u), tau)
    np.testing.assert_array_equal(ctrl.dynamics(0.0, x, u), dx)


def test_law_must_be_callable():
    with pytest.raises(ValueError, match="law must be callable"):
        joint_nlsys(3.0, inputs=1, outputs=1, states=1)


def test_joint_blocks_in_every_position_of_a_diagram_match_python_control():
    """Output not needed by the RHS, downstream of a loop group, nested, and stateless."""
    # (a) a joint block whose output is only a system output: its update runs through updfcn
    watcher = adaptive_gain(name="watcher")
    # (b) a structural loop group feeding a joint block downstream
    looped = adaptive_gain()
    half = control.ss([], [], [], [[0.5]], inputs="y", outputs="ym", name="half")
    group = control.interconnect([looped, half], inplist="u", outlist="y", outputs="yg",
                                 name="group")
    downstream = joint_nlsys(lambda t, x, u, p: (-x + u, np.tanh(x + u)), inputs="yg",
                             outputs="w", states="s", name="down")
    # (c) nested: the two inside an interconnection used as a subsystem
    inner = control.interconnect([group, downstream], inplist="u", outlist="w", outputs="w",
                                 name="inner")
    # (d) a stateless joint block
    square = joint_nlsys(lambda t, x, u, p: (np.zeros(0), u**2), inputs="w", outputs="w2",
                         states=0, name="square")
    route = control.ss([], [], [], [[1.0], [0.0]], inputs="w2", outputs=["u", "ym"],
                       name="route")
    sys = control.interconnect([inner, square, route, watcher], inplist="u",
                               outlist=["w", "w2", "y"], name="diagram")
    fast = compile_system(sys)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x, u = rng.normal(size=sys.nstates), rng.normal(size=1)
        np.testing.assert_allclose(fast.dynamics(0.2, x, u), sys.dynamics(0.2, x, u),
                                   rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(fast.output(0.2, x, u), sys.output(0.2, x, u),
                                   rtol=1e-13, atol=1e-14)
        rhs = fast.rhs(lambda t, u=u: u)
        np.testing.assert_allclose(rhs(0.2, x), sys.dynamics(0.2, x, u), rtol=1e-13,
                                   atol=1e-14)
    T = np.linspace(0.0, 2.0, 41)
    opts = dict(rtol=1e-10, atol=1e-12)
    ref = control.input_output_response(sys, T, np.sin(3 * T), 0.3, solve_ivp_kwargs=opts)
    res = simulate(sys, T, np.sin(3 * T), 0.3, **opts)
    np.testing.assert_allclose(res.outputs, ref.outputs, rtol=1e-6, atol=1e-9)
