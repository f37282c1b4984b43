"""The five-bar robot system and DAE (Abareghi (2015), Ch. 4): simulation, signals, index."""

import control
import numpy as np
import pytest

from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.plants.five_bar import (
    FIVE_BAR_INPUTS,
    FIVE_BAR_OUTPUTS,
    QD_THESIS,
    FiveBarModel,
    FiveBarParameters,
    constraint,
    constraint_jacobian,
    constraint_jacobian_rate,
    coriolis_matrix,
    five_bar_dae,
    five_bar_robot,
    full_state,
    gravity_vector,
    inertia_matrix,
    passive_angles,
    reduced_dynamics,
    reduced_terms,
    regressor,
    velocity_map,
    velocity_map_rate,
)

PARAMS = FiveBarParameters()
THETA = PARAMS.theta


def _pd_gravity_loop(robot):
    """The robot under PD + gravity compensation, as one system (inputs d1..d4)."""
    kp, kd = 20.0, 4.0
    qd = QD_THESIS[:2]

    def torque(x):
        q = np.concatenate([x[:2], passive_angles(x[:2])])
        return reduced_terms(q, x[2:4], x[2:4], x[2:4], THETA).Gr - kp * (x[:2] - qd) \
            - kd * x[2:4]

    def upd(t, x, u, prm):
        return robot.updfcn(t, x, np.concatenate([torque(x), u]), prm)

    def out(t, x, u, prm):
        return np.concatenate([robot.outfcn(t, x, u, prm), torque(x)])

    return control.nlsys(upd, out, name="pd_loop", states=robot.state_labels,
                         inputs=["d1", "d2", "d3", "d4"],
                         outputs=list(FIVE_BAR_OUTPUTS) + ["tau1", "tau2"])


def test_loop_closure_along_ten_second_simulation():
    robot = five_bar_robot()
    loop = _pd_gravity_loop(robot)
    T = np.linspace(0.0, 10.0, 501)
    d = np.vstack([0.3 * np.sin(2 * T), 0.2 * np.cos(3 * T), 0.1 * np.sin(T), 0 * T])
    res = control.input_output_response(loop, T, d, [0, 0, 0, 0],
                                        solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-10})
    q, dq, tau = res.outputs[:4], res.outputs[4:8], res.outputs[8:10]
    worst_pos = max(np.abs(constraint(q[:, k])).max() for k in range(T.size))
    worst_vel = max(np.abs(constraint_jacobian(q[:, k]) @ dq[:, k]).max() for k in range(T.size))
    assert worst_pos < 1e-9
    assert worst_vel < 1e-9
    # passive velocities are the time derivatives of the passive angles (after the fast
    # initial transient, which the 20 ms grid does not resolve for finite differences)
    np.testing.assert_allclose(np.gradient(q[2:], T, axis=1)[:, 10:-1], dq[2:, 10:-1],
                               rtol=2e-2, atol=2e-3)
    # the reduced acceleration satisfies the differentiated constraint with multipliers:
    for k in range(0, T.size, 25):
        x = np.concatenate([q[:2, k], dq[:2, k]])
        u = np.concatenate([tau[:, k], d[:, k]])
        acc_a = robot._rhs(T[k], x, u)[2:]
        acc = velocity_map(q[:, k]) @ acc_a + velocity_map_rate(q[:, k], dq[:, k]) @ dq[:2, k]
        J = constraint_jacobian(q[:, k])
        assert np.abs(J @ acc + constraint_jacobian_rate(q[:, k], dq[:, k]) @ dq[:, k]).max() < 1e-9
        lhs = (inertia_matrix(q[:, k]) @ acc + coriolis_matrix(q[:, k], dq[:, k]) @ dq[:, k]
               + gravity_vector(q[:, k]) - np.array([u[0], u[1], 0, 0]) - u[2:])
        lam, *_ = np.linalg.lstsq(J.T, lhs, rcond=None)
        assert np.abs(J.T @ lam - lhs).max() < 1e-9
    # it reached the commanded set point up to the PD offset of the persistent disturbance
    np.testing.assert_allclose(q[:2, -1], QD_THESIS[:2], atol=0.03)


def test_system_signals_and_model_interface():
    robot = five_bar_robot()
    assert robot.input_labels == list(FIVE_BAR_INPUTS)
    assert robot.state_labels == ["q1", "q2", "dq1", "dq2"]
    assert robot.output_labels == list(FIVE_BAR_OUTPUTS)
    model = FiveBarModel()
    q = model.full_configuration([0.5, 0.9])
    np.testing.assert_allclose(model.regressor(q, [0.1, 0.2], [0.3, 0.4], [0.5, 0.6]),
                               regressor(q, [0.1, 0.2], [0.3, 0.4], [0.5, 0.6]))
    # the mirror working mode also closes the loop
    q_mirror = np.concatenate([[0.5, 0.9], passive_angles([0.5, 0.9], branch=-1)])
    assert np.abs(constraint(q_mirror)).max() < 1e-14
    assert not np.allclose(q_mirror, q)


@pytest.mark.parametrize("horizon", [
    1.5, pytest.param(5.0, marks=pytest.mark.slow, id="full-5s")])
def test_dae_regularizes_with_index_three_and_matches_reduced_robot(horizon):
    """Cross-check with the DAE toolkit: index 3, and the index-reduced DAE (multipliers solved
    from the twice-differentiated constraint) reproduces the closed-form reduced robot."""
    from adaptctl.analysis.dae import regularize

    dae = five_bar_dae()
    q0, dq0 = full_state([0.1, -0.1], [0.2, -0.3])
    x0 = np.concatenate([q0, dq0])
    reg = regularize(dae, point=x0)
    assert reg.index == 3
    assert len(reg.hidden_labels) == 4  # Phi = 0 and Phi_q q' = 0
    np.testing.assert_allclose(reg.hidden_residual(x0), 0.0, atol=1e-12)
    dae_sys = reg.to_iosystem()
    robot = five_bar_robot()
    kp, kd, qd = 20.0, 4.0, QD_THESIS[:2]

    def torque(qa, dqa):
        q = np.concatenate([qa, passive_angles(qa)])
        return reduced_terms(q, dqa, dqa, dqa, THETA).Gr - kp * (qa - qd) - kd * dqa

    def loop(sys, active):
        def upd(t, x, u, prm):
            qa, dqa = x[active[:2]], x[active[2:]]
            return sys.updfcn(t, x, np.concatenate([torque(qa, dqa), u]), prm)

        return control.nlsys(upd, lambda t, x, u, prm: x[active], states=sys.state_labels,
                             inputs=["d1", "d2", "d3", "d4"],
                             outputs=["q1", "q2", "dq1", "dq2"], name=f"{sys.name}_pd")

    T = np.linspace(0.0, horizon, int(20 * horizon) + 1)
    d = np.vstack([0.3 * np.sin(2 * T), 0.2 * np.cos(3 * T), 0.1 * np.sin(T), 0.05 * T])
    kw = {"solve_ivp_method": "DOP853", "solve_ivp_kwargs": {"rtol": 1e-9, "atol": 1e-11}}
    r_dae = control.input_output_response(loop(dae_sys, [0, 1, 4, 5]), T, d, x0,
                                          return_x=True, **kw)
    r_robot = control.input_output_response(loop(robot, [0, 1, 2, 3]), T, d,
                                            np.concatenate([q0[:2], dq0[:2]]), **kw)
    np.testing.assert_allclose(r_dae.outputs, r_robot.outputs, atol=1e-6)
    # the passive angles of the DAE state stay on the closed-form branch
    drift = max(np.abs(reg.hidden_residual(x)).max() for x in r_dae.states.T)
    assert drift < 1e-6


def test_robot_system_checks_branch_and_reports_singular_poses():
    with pytest.raises(ValueError, match="branch must be 1 or -1, got 2"):
        five_bar_robot(branch=2)
    # the mirror working mode: the loop closes and the dynamics match the reduced model
    mirror = five_bar_robot(branch=-1)
    x, u = [0.5, 0.9, 0.3, -0.2], np.array([0.1, -0.2, 0.0, 0.0, 0.05, 0.0])
    q = mirror.output(0.0, x, u)[:4]
    np.testing.assert_allclose(constraint(q), 0.0, atol=1e-12)
    Mr, Cr, Gr, W = reduced_dynamics(q, x[2:4])
    acc = np.linalg.solve(Mr, u[:2] + W.T @ u[2:] - Cr @ x[2:4] - Gr)
    np.testing.assert_allclose(mirror.dynamics(0.0, x, u), np.concatenate([x[2:4], acc]),
                               rtol=1e-10)
    # plain lists are accepted, as by the model functions
    np.testing.assert_allclose(mirror.updfcn(0.0, x, list(u), {}), mirror.dynamics(0.0, x, u))
    # poses where the loop is singular or cannot close, reached through the system's functions
    from scipy.optimize import brentq

    def gap(q2):
        ax, ay = 0.46 * np.cos(np.pi), 0.46 * np.sin(np.pi)
        return np.hypot(0.424 + 0.46 * np.cos(q2) - ax, 0.46 * np.sin(q2) - ay) - 0.92

    stretched = brentq(gap, 1.0, 2.5, xtol=1e-15)     # elbows exactly l3 + l4 apart
    robot = five_bar_robot()
    for q2 in (stretched, 0.0):
        for fn in (robot.dynamics, robot.output):
            with pytest.raises(SingularConfigurationError, match="aligned|cannot close"):
                fn(0.0, [np.pi, q2, 0.0, 0.0], np.zeros(6))
