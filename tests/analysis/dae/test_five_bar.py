"""The DAE toolkit on the five-bar parallel robot (Abareghi (2015), Chapter 4).

The robot DAE of :func:`adaptctl.plants.five_bar.five_bar_dae` (states ``q, q'``, algebraic
variables the two Lagrange multipliers, inputs the motor torques, disturbances the four joint
torques) is compared with an independent transcription of the model equations, and the results of
the algorithms are checked against the numeric robot functions of :mod:`adaptctl.plants.five_bar`
(the reduced model in the active coordinates, an independent implementation).
"""

import control
import numpy as np
import pytest
import scipy.integrate
import sympy as sp

from adaptctl.analysis.dae import SemiExplicitDAE, differential_index, regularize, standardize
from adaptctl.plants import five_bar as fb

D_BASE, GRAV = 0.4240, 9.81


def spec_five_bar_dae() -> SemiExplicitDAE:
    """The five-bar DAE transcribed from the model equations (nominal Table 4-1 parameters)."""
    T = fb.FiveBarParameters().theta
    length = fb.FiveBarParameters().l
    q = sp.symbols("q1:5", real=True)
    dq = sp.symbols("dq1:5", real=True)
    lam = sp.symbols("lam1:3", real=True)
    tau = sp.symbols("tau1:3", real=True)
    dist = sp.symbols("d1:5", real=True)
    Mq, C, G = sp.zeros(4, 4), sp.zeros(4, 4), sp.zeros(4, 1)
    for a, p, (t1, t3, t5, t7, t9) in ((0, 2, T[[0, 2, 4, 6, 8]]), (1, 3, T[[1, 3, 5, 7, 9]])):
        Mq[a, a] = t1 + t3 + 2 * t5 * sp.cos(q[p])
        Mq[a, p] = Mq[p, a] = t3 + t5 * sp.cos(q[p])
        Mq[p, p] = t3
        h = t5 * sp.sin(q[p])
        C[a, a], C[a, p], C[p, a] = -h * dq[p], -h * (dq[a] + dq[p]), h * dq[a]
        G[a] = t7 * sp.cos(q[a]) + t9 * sp.cos(q[a] + q[p])
        G[p] = t9 * sp.cos(q[a] + q[p])
    l1, l2, l3, l4 = length
    Phi = sp.Matrix([
        l1 * sp.cos(q[0]) + l3 * sp.cos(q[0] + q[2]) - D_BASE - l2 * sp.cos(q[1])
        - l4 * sp.cos(q[1] + q[3]),
        l1 * sp.sin(q[0]) + l3 * sp.sin(q[0] + q[2]) - l2 * sp.sin(q[1])
        - l4 * sp.sin(q[1] + q[3])])
    Jq = Phi.jacobian(sp.Matrix(q))
    Minv = sp.zeros(4, 4)
    for a, p in ((0, 2), (1, 3)):  # M is block diagonal over (q1, q3) and (q2, q4)
        det = Mq[a, a] * Mq[p, p] - Mq[a, p] ** 2
        Minv[a, a], Minv[p, p] = Mq[p, p] / det, Mq[a, a] / det
        Minv[a, p] = Minv[p, a] = -Mq[a, p] / det
    force = (sp.Matrix([tau[0], tau[1], 0, 0]) + Jq.T * sp.Matrix(lam) + sp.Matrix(dist)
             - C * sp.Matrix(dq) - G)
    return SemiExplicitDAE(list(q) + list(dq), lam, list(dq) + list(Minv * force), list(Phi),
                           u=tau, y=[q[0], q[1]], w=dist, name="five_bar",
                           output_names=["q1", "q2"])


X0 = np.concatenate([fb.Q0_THESIS, np.zeros(4)])


@pytest.fixture(scope="module")
def robot_dae():
    return fb.five_bar_dae()


@pytest.fixture(scope="module")
def robot_std(robot_dae):
    # standardize with respect to the active joint angles (two outputs for two torques)
    dae = robot_dae.with_outputs(list(robot_dae.h[:2]), ["q1", "q2"])
    return standardize(regularize(dae, point=X0), point=X0)


def consistent_state(qa, dqa):
    q, dq = fb.full_state(qa, dqa)
    return np.concatenate([q, dq])


def test_five_bar_index_three(robot_dae):
    assert differential_index(robot_dae, point=X0) == 3


def test_plant_dae_matches_independent_transcription(robot_dae):
    ref = spec_five_bar_dae()
    assert [str(s) for s in robot_dae.x] == [str(s) for s in ref.x]
    args_p = robot_dae.x + robot_dae.z + robot_dae.u + robot_dae.w
    args_r = ref.x + ref.z + ref.u + ref.w
    fp = sp.lambdify(args_p, list(robot_dae.xdot) + list(robot_dae.constraint))
    fr = sp.lambdify(args_r, list(ref.xdot) + list(ref.constraint))
    rng = np.random.default_rng(11)
    for _ in range(5):
        vals = rng.uniform(-1.5, 1.5, len(args_p))
        np.testing.assert_allclose(fp(*vals), fr(*vals), rtol=1e-12, atol=1e-12)


def test_five_bar_regularization_matches_robot_functions(robot_std):
    reg = robot_std.regularization
    assert reg.index == 3
    assert len(reg.hidden_labels) == 4 and reg.regular.m == 2  # Phi, Phi_q q'; (4-10)
    rng = np.random.default_rng(5)
    for _ in range(3):
        x = consistent_state(rng.uniform(0.2, 1.2, 2), rng.uniform(-1, 1, 2))
        q, dq = x[:4], x[4:]
        np.testing.assert_allclose(reg.hidden_residual(x), 0.0, atol=1e-9)
        # the regular algebraic equation is d/dt(Phi_q q') = Phi_q q'' + Phi_q' q' = 0 with
        # q'' from M q'' = tau + Phi_q^T lam + d - C q' - G (plants' numeric functions)
        tau, lam, d = rng.normal(size=2), rng.normal(size=2), rng.normal(size=4)
        Jq = fb.constraint_jacobian(q)
        acc = np.linalg.solve(fb.inertia_matrix(q), np.concatenate([tau, [0, 0]]) + Jq.T @ lam
                              + d - fb.coriolis_matrix(q, dq) @ dq - fb.gravity_vector(q))
        expected = Jq @ acc + fb.constraint_jacobian_rate(q, dq) @ dq
        res = reg.numeric.residual(x, tau, lam, [], d)
        np.testing.assert_allclose(res, expected, rtol=1e-9, atol=1e-9)


def test_five_bar_standardization_structure(robot_std):
    assert robot_std.characteristic_numbers == [2, 2]
    assert robot_std.eta.shape[0] == 0  # 8 states = 4 output coordinates + 4 hidden
    assert robot_std.check_triangular() == []
    # the symbolic regular feedback equals the numeric one; q_a'' = v on the robot of plants
    x = consistent_state([0.4, 0.9], [0.3, -0.2])
    X = list(robot_std.dae.x)
    alpha = sp.lambdify([X], robot_std.alpha, cse=True)(x)
    beta = sp.lambdify([X], robot_std.beta, cse=True)(x)
    v = np.array([0.7, -1.1])
    tau = np.asarray(alpha, float).ravel() + np.asarray(beta, float) @ v
    np.testing.assert_allclose(tau, robot_std.feedback(x, v), rtol=1e-9, atol=1e-9)
    robot = fb.five_bar_robot()
    xdot = robot.updfcn(0.0, np.concatenate([x[:2], x[4:6]]),
                        np.concatenate([tau, np.zeros(4)]), {})
    np.testing.assert_allclose(xdot[2:], v, atol=1e-8)


@pytest.mark.slow
def test_five_bar_standardized_model_matches_reduced_robot(robot_std):
    """Robot of plants.five_bar under u = alpha + beta v vs the standardized ODE."""
    robot = fb.five_bar_robot()
    t = np.linspace(0.0, 1.0, 21)
    v = np.vstack([0.8 * np.cos(3 * t), -0.5 * np.sin(2 * t)])
    dist = np.vstack([0.05 * np.sin(t), -0.04 * np.ones_like(t), 0.02 * t, 0.0 * t])

    def rhs(tt, xa):
        full = robot.output(tt, xa, np.zeros(6))
        vv = np.array([np.interp(tt, t, row) for row in v])
        dd = np.array([np.interp(tt, t, row) for row in dist])
        tau = robot_std.feedback(full, vv)
        return robot.updfcn(tt, xa, np.concatenate([tau, dd]), {})

    xa0 = np.array([0.0, 0.0, 0.1, -0.1])
    ref = scipy.integrate.solve_ivp(rhs, (0, 1), xa0, t_eval=t, method="DOP853", rtol=1e-10,
                                    atol=1e-12)
    sys = robot_std.to_iosystem()
    x0 = consistent_state(xa0[:2], xa0[2:])
    resp = control.input_output_response(sys, t, np.vstack([v, dist]), robot_std.transform(x0),
                                         solve_ivp_method="DOP853",
                                         solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
    np.testing.assert_allclose(resp.outputs, ref.y[:2], atol=1e-6)
