"""Robot controllers (4-36)/(4-38): dissipation along simulations, convergence, bad input."""

import dataclasses

import control
import numpy as np
import pytest

from adaptctl.analysis.simulation import initial_state, simulate
from adaptctl.mrac.disturbance_decoupling import (
    THESIS_ROBOT_GAINS,
    RobotGains,
    RobotLawValues,
    SingleLinkModel,
    robot_add_controller,
    robot_backstepping_law,
    robot_closed_loop,
    robot_dissipation_identity,
    robot_plain_controller,
    robot_storage,
)
from adaptctl.mrac.disturbance_decoupling.robot import (
    GAMMA_RANGE,
    GammaRangeError,
    check_gamma,
    disturbance_matrix,
)
from adaptctl.plants.five_bar import (
    Q0_THESIS,
    QD_THESIS,
    THETA0_THESIS,
    FiveBarModel,
    FiveBarParameters,
    five_bar_robot,
    inertia_matrix,
    velocity_map_rate,
)

MODEL = FiveBarModel()
THETA = FiveBarParameters().theta
QD = QD_THESIS[:2]
X0 = np.concatenate([Q0_THESIS[:2], [0.0, 0.0], THETA0_THESIS])
# the ADD term W^T W z2 / (4 gamma^2) makes the loop stiff: implicit solver
SOLVER = {"solve_ivp_method": "Radau", "solve_ivp_kwargs": {"rtol": 1e-7, "atol": 1e-9}}
SOLVER_PLAIN = {"solve_ivp_kwargs": {"rtol": 1e-7, "atol": 1e-9}}


def _disturbance(T, start=0.3, stop=1.5, amp=1.0):
    on = (T >= start) & (T <= stop)
    return np.vstack([amp * on * np.sin(2 * np.pi * (T - start)),
                      amp * on * np.sin(np.pi * (T - start)),
                      0.5 * amp * on * np.sin(3 * (T - start)),
                      -0.3 * amp * on * np.ones_like(T)])


def _inertia_rate(q, dq, theta):
    """Exact dM/dt of the four-joint model (M depends on q3, q4 through cos)."""
    Md = np.zeros((4, 4))
    for a, p, k in ((0, 2, 0), (1, 3, 1)):
        r = -theta[k + 4] * np.sin(q[p]) * dq[p]
        Md[a, a] = 2 * r
        Md[a, p] = Md[p, a] = r
    return Md


def _storage_rate(x, d, gains, disturbance="all"):
    """V' by the chain rule along the closed-loop vector field (no skew-symmetry used); the
    joint torques are ``B d``."""
    q = MODEL.full_configuration(x[:2])
    dqa, theta_hat = x[2:4], x[4:]
    Mr, Cr, Gr, W = MODEL.reduced_dynamics(q, dqa, THETA)
    law = robot_backstepping_law(MODEL, x[:2], dqa, theta_hat, QD, gains,
                                 disturbance=disturbance)
    z1, z2 = law.z1, law.z2
    B = disturbance_matrix(MODEL, disturbance)
    acc = np.linalg.solve(Mr, law.tau + W.T @ (B @ d) - Cr @ dqa - Gr)
    dq = W @ dqa
    Wd = velocity_map_rate(q, dq)
    M = inertia_matrix(q, THETA)
    Mr_dot = Wd.T @ M @ W + W.T @ _inertia_rate(q, dq, THETA) @ W + W.T @ M @ Wd
    z1_dot = dqa
    z2_dot = acc + gains.c1 * dqa
    err = THETA - theta_hat
    return (z1 @ z1_dot + z2 @ Mr @ z2_dot + 0.5 * z2 @ Mr_dot @ z2
            - err @ (law.theta_hat_rate / gains.adaptation_gain)), z1, z2, W


@pytest.mark.parametrize("gamma,disturbance", [(0.1, "all"), (0.05, "all"), (0.1, "active"),
                                               (0.05, "active")])
def test_add_dissipation_inequality_pointwise(gamma, disturbance):
    loop = robot_closed_loop(MODEL, THETA, QD, design="add", gamma=gamma,
                             disturbance=disturbance)
    T = np.linspace(0.0, 1.6, 161)
    d = _disturbance(T)[:loop.ninputs]
    res = simulate(loop, T, d, X0, return_x=True, **SOLVER)
    gains = RobotGains.build(2, 10, gamma=gamma)
    worst = -np.inf
    for k in range(T.size):
        vdot, z1, z2, W = _storage_rate(res.states[:, k], d[:, k], gains, disturbance)
        x = res.states[:, k]
        identity = robot_dissipation_identity(MODEL, x[:2], x[2:4], d[:, k], QD, gamma,
                                              disturbance=disturbance)
        assert abs(vdot - identity) <= 1e-8 * max(1.0, abs(vdot))
        worst = max(worst, vdot + z1 @ z1 - gamma**2 * d[:, k] @ d[:, k])
    assert worst <= 1e-8


def test_plain_storage_rate_has_unattenuated_disturbance_term():
    loop = robot_closed_loop(MODEL, THETA, QD, design="plain", disturbance="all")
    T = np.linspace(0.0, 1.6, 81)
    d = _disturbance(T)
    res = simulate(loop, T, d, X0, return_x=True, **SOLVER_PLAIN)
    gains = RobotGains.build(2, 10, gamma=None)
    for k in range(T.size):
        vdot, z1, z2, W = _storage_rate(res.states[:, k], d[:, k], gains)
        expected = -z1 @ (gains.c1 * z1) - z2 @ (gains.c2 * z2) + z2 @ W.T @ d[:, k]
        assert abs(vdot - expected) <= 1e-8 * max(1.0, abs(vdot))


def test_fused_loop_matches_interconnection_of_plant_and_controller():
    robot = five_bar_robot()
    for design, ctrl in (("add", robot_add_controller(MODEL, QD, disturbance="all")),
                         ("plain", robot_plain_controller(MODEL, QD))):
        inter = control.interconnect([robot, ctrl], inplist=["d1", "d2", "d3", "d4"],
                                     outlist=["q1", "q2", "tau1", "tau2"], check_unused=False)
        fused = robot_closed_loop(MODEL, THETA, QD, design=design, disturbance="all")
        # the fused loop starts where the interconnection of its blocks starts: the thesis pose
        np.testing.assert_array_equal(fused.x0, initial_state(inter))
        np.testing.assert_array_equal(fused.x0, X0)
        T = np.linspace(0.0, 0.2, 21)
        d = _disturbance(T, start=0.05, stop=0.15)
        r1 = control.input_output_response(inter, T, d, initial_state(inter), **SOLVER_PLAIN)
        r2 = control.input_output_response(fused, T, d, fused.x0, **SOLVER_PLAIN)
        np.testing.assert_allclose(r1.outputs[:2], r2.outputs[:2], atol=1e-6)
        np.testing.assert_allclose(r1.outputs[2:], r2.outputs[6:8], atol=1e-4)


@pytest.mark.parametrize("design", ["add", "plain"])
def test_reaches_set_point_without_disturbance(design):
    loop = robot_closed_loop(MODEL, THETA, QD, design=design)
    T = np.linspace(0.0, 4.0, 81)
    res = simulate(loop, T, np.zeros((2, T.size)), X0, return_x=True,
                                        **(SOLVER if design == "add" else SOLVER_PLAIN))
    z1 = res.outputs[-2:]
    assert np.abs(z1[:, 0]).max() > 1.5       # starts 90 degrees away
    assert np.abs(z1[:, -1]).max() < 1e-3
    assert np.abs(res.states[2:4, -1]).max() < 1e-2
    # the storage function decreases along the undisturbed motion (V' <= -z'cz)
    V = [robot_storage(MODEL, x[:2], x[2:4], x[4:], THETA, QD) for x in res.states.T]
    assert np.all(np.diff(V) <= 1e-9)


def test_controller_signals_and_initial_estimate():
    ctrl = robot_add_controller(MODEL, QD)
    assert ctrl.input_labels == ["q1", "q2", "dq1", "dq2"]
    assert ctrl.output_labels == ["tau1", "tau2"]
    np.testing.assert_array_equal(ctrl.x0, THETA0_THESIS)
    assert THESIS_ROBOT_GAINS["gamma"] == 0.1
    # at rest at the set point with the true parameters, the torque is gravity compensation
    q = MODEL.full_configuration(QD)
    tau = ctrl.output(0.0, THETA, np.concatenate([QD, [0.0, 0.0]]))
    np.testing.assert_allclose(tau, MODEL.reduced_dynamics(q, [0.0, 0.0], THETA)[2], atol=1e-12)


def test_thesis_channels_give_the_add_term_z2_over_4_gamma_squared():
    """With d on the actuated joints (the thesis's d = [d1, d2, 0, 0]) W^T B = I: the ADD term
    is z2 / (4 gamma^2); with d on all joints it is W^T W z2 / (4 gamma^2)."""
    gamma = 0.05
    x = X0 + np.concatenate([[0.3, -0.2, 0.4, 0.1], 0.01 * np.ones(10)])
    add = RobotGains.build(2, 10, gamma=gamma)
    plain = RobotGains.build(2, 10, gamma=None)
    base = robot_backstepping_law(MODEL, x[:2], x[2:4], x[4:], QD, plain)
    active = robot_backstepping_law(MODEL, x[:2], x[2:4], x[4:], QD, add)
    every = robot_backstepping_law(MODEL, x[:2], x[2:4], x[4:], QD, add, disturbance="all")
    z2, W = base.z2, base.terms.W
    np.testing.assert_allclose(base.tau - active.tau, z2 / (4 * gamma**2), rtol=1e-12)
    np.testing.assert_allclose(base.tau - every.tau, W.T @ W @ z2 / (4 * gamma**2), rtol=1e-12)
    np.testing.assert_array_equal(disturbance_matrix(MODEL), np.eye(4, 2))
    # a custom channel: a torque on the passive joint q3 only
    B = np.array([[0.0], [0.0], [1.0], [0.0]])
    custom = robot_backstepping_law(MODEL, x[:2], x[2:4], x[4:], QD, add, disturbance=B)
    np.testing.assert_allclose(base.tau - custom.tau, W.T @ B @ B.T @ W @ z2 / (4 * gamma**2),
                               rtol=1e-12)
    loop = robot_closed_loop(MODEL, THETA, QD, disturbance=B)
    assert loop.input_labels == ["d1"]
    # the robot's disturbance input matrix: "active" feeds d1, d2 to the actuated joints
    u = np.array([0.3, -0.2, 0.7, -0.4])
    full = np.array([0.3, -0.2, 0.7, -0.4, 0.0, 0.0])
    xr = [0.5, 0.9, 0.3, -0.2]
    np.testing.assert_array_equal(five_bar_robot(disturbance="active").dynamics(0.0, xr, u),
                                  five_bar_robot().dynamics(0.0, xr, full))
    np.testing.assert_array_equal(
        five_bar_robot(disturbance=B).dynamics(0.0, xr, [0.3, -0.2, 0.5]),
        five_bar_robot().dynamics(0.0, xr, [0.3, -0.2, 0.0, 0.0, 0.5, 0.0]))
    with pytest.raises(ValueError, match="disturbance must be 'active', 'all'"):
        disturbance_matrix(MODEL, "passive")
    with pytest.raises(ValueError, match=r"must have shape \(4, m\)"):
        robot_closed_loop(MODEL, THETA, QD, disturbance=np.ones((3, 2)))
    with pytest.raises(ValueError, match="disturbance must be 'all', 'active'"):
        five_bar_robot(disturbance="some")


def test_gamma_out_of_the_documented_range_is_refused():
    for gamma in (1e300, 1e-200, 1e-5, 1.5e3):
        with pytest.raises(GammaRangeError, match="is outside the range"):
            robot_add_controller(MODEL, QD, gamma=gamma)
    with pytest.raises(GammaRangeError, match="is outside the range"):
        robot_dissipation_identity(MODEL, QD, [0.0, 0.0], [0.0, 0.0], QD, gamma=1e200)


@pytest.mark.parametrize("gamma", [1e-4, 0.1, 1e3])
def test_gamma_range_is_closed(gamma):
    assert check_gamma(gamma) == gamma
    assert RobotGains.build(2, 10, gamma=gamma).gamma == gamma
    assert GAMMA_RANGE == (1e-4, 1e3)


@pytest.mark.parametrize("gamma", ["small", None, 1j, float("nan"), -float("inf"), 0.0])
def test_check_gamma_names_a_bad_value(gamma):
    with pytest.raises(GammaRangeError, match="gamma must be") as exc:
        check_gamma(gamma)
    assert str(gamma) in str(exc.value) or repr(gamma) in str(exc.value)


def test_bad_input():
    with pytest.raises(ValueError, match="gamma must be finite and positive, got 0.0"):
        robot_add_controller(MODEL, QD, gamma=0.0)
    with pytest.raises(ValueError, match="gamma must be finite and positive, got -0.1"):
        robot_closed_loop(MODEL, THETA, QD, gamma=-0.1)
    with pytest.raises(ValueError, match="c1 must be finite and positive"):
        robot_add_controller(MODEL, QD, c1=(5.0, -1.0))
    with pytest.warns(UserWarning, match="L2-gain bound from d to z_1"):
        robot_add_controller(MODEL, QD, c1=(0.5, 5.0))
    with pytest.raises(ValueError, match="c2 must be finite and positive"):
        robot_plain_controller(MODEL, QD, c2=0.0)
    with pytest.raises(ValueError, match="adaptation_gain must have length 10"):
        robot_add_controller(MODEL, QD, adaptation_gain=np.ones(9))
    with pytest.raises(ValueError, match="theta0 must have length 10"):
        robot_add_controller(MODEL, QD, theta0=np.ones(11))
    with pytest.raises(ValueError, match="q_d must have length 2"):
        robot_add_controller(MODEL, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="design must be 'add' or 'plain'"):
        robot_closed_loop(MODEL, THETA, QD, design="robust")


def test_single_link_model_add_dissipation_and_l2_gain():
    """The controllers are generic in the model: on one link, V' by the chain rule (V = z1^2/2
    + J z2^2/2 + ...) obeys V' + z1^2 - gamma^2 d^2 <= 0 and the L2 gain is at most gamma."""
    from adaptctl.analysis import l2_gain

    model = SingleLinkModel(inertia=0.2, gravity_torque=1.5)
    theta = np.array([0.25, 1.8])  # true values differ from the estimate's start
    gamma = 0.2
    gains = RobotGains.build(1, 2, 1.0, 2.0, [2.0, 2.0], gamma)
    loop = robot_closed_loop(model, theta, [0.5], gamma=gamma, c1=1.0, c2=2.0,
                             adaptation_gain=[2.0, 2.0])
    T = np.linspace(0.0, 6.0, 301)
    d = np.sin(3 * T)[np.newaxis] * (T < 4)
    res = simulate(loop, T, d, [0.0, 0.0, 0.2, 1.5], return_x=True,
                                        **SOLVER)
    for k in range(T.size):
        q, dq, th_hat = res.states[0, k], res.states[1, k], res.states[2:, k]
        law = robot_backstepping_law(model, [q], [dq], th_hat, [0.5], gains)
        z1, z2 = law.z1, law.z2
        acc = (law.tau[0] + d[0, k] - theta[1] * np.cos(q)) / theta[0]
        vdot = (z1[0] * dq + z2[0] * theta[0] * (acc + dq)
                - (theta - th_hat) @ (law.theta_hat_rate / 2.0))
        assert vdot + z1[0] ** 2 - gamma**2 * d[0, k] ** 2 <= 1e-8
    start = simulate(loop, T, d, [0.5, 0.0, *theta], **SOLVER)
    assert l2_gain(T, d, start.outputs[-1]) <= gamma
    with pytest.raises(ValueError,
                       match="adaptation_gain is required for a model with 2 parameters"):
        robot_add_controller(model, [0.5])


def test_gains_and_law_values_are_frozen_named_records():
    gains = RobotGains.build(2, 10)
    np.testing.assert_array_equal(gains.adaptation_gain, THESIS_ROBOT_GAINS["adaptation_gain"])
    with pytest.raises(dataclasses.FrozenInstanceError):
        gains.gamma = 1.0
    x = X0 + 0.01
    law = robot_backstepping_law(MODEL, x[:2], x[2:4], x[4:], QD, gains)
    assert isinstance(law, RobotLawValues)
    np.testing.assert_allclose(law.z1, x[:2] - QD)
    np.testing.assert_allclose(law.z2, x[2:4] + gains.c1 * law.z1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        law.tau = np.zeros(2)
    ctrl = robot_add_controller(MODEL, QD, theta0=THETA)
    np.testing.assert_array_equal(ctrl.law(0.0, THETA, np.concatenate([x[:2], x[2:4]]), {})[1],
                                  robot_backstepping_law(MODEL, x[:2], x[2:4], THETA, QD,
                                                         gains).tau)
