"""Five-bar robot dynamics (Abareghi (2015), Ch. 4): regressor, skew-symmetry, reduction."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.plants.five_bar import (
    FiveBarParameters,
    constraint,
    constraint_jacobian,
    constraint_jacobian_rate,
    coriolis_matrix,
    five_bar_robot,
    full_regressor,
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

angle = st.floats(-0.6, 0.6)
rate = st.floats(-2.0, 2.0)
vec2 = st.tuples(rate, rate)


def _full_dae_acceleration(q, dq, tau4, d):
    """Solve the index-1 form [M -Phi_q^T; Phi_q 0] [q''; lam] = [...] of the full DAE."""
    M = inertia_matrix(q, THETA)
    J = constraint_jacobian(q)
    Jd = constraint_jacobian_rate(q, dq)
    K = np.block([[M, -J.T], [J, np.zeros((2, 2))]])
    rhs = np.concatenate([tau4 + d - coriolis_matrix(q, dq, THETA) @ dq - gravity_vector(q, THETA),
                          -Jd @ dq])
    sol = np.linalg.solve(K, rhs)
    return sol[:4], sol[4:]


@settings(max_examples=40, deadline=None)
@given(angle, angle, vec2, vec2, vec2, st.integers(0, 2**31 - 1))
def test_reduced_regressor_reproduces_dynamics(pose, d1, d2, dqa, a, b, seed):
    q = pose(d1, d2)
    theta = np.random.default_rng(seed).uniform(0.01, 2.0, 10)  # linear in any Theta
    Mr, Cr, Gr, W = reduced_dynamics(q, dqa, theta)
    Y = regressor(q, dqa, a, b)
    np.testing.assert_allclose(Mr @ a + Cr @ b + Gr, Y @ theta, atol=1e-10)
    np.testing.assert_allclose(constraint_jacobian(q) @ W, 0.0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=16, max_size=16))
def test_full_regressor_at_random_states(values):
    q, dq, acc, vel = np.reshape(values, (4, 4))
    lhs = inertia_matrix(q, THETA) @ acc + coriolis_matrix(q, dq, THETA) @ vel
    lhs = lhs + gravity_vector(q, THETA)
    np.testing.assert_allclose(full_regressor(q, dq, acc, vel) @ THETA, lhs, atol=1e-10)


@settings(max_examples=30, deadline=None)
@given(angle, angle, vec2)
def test_reduced_inertia_rate_minus_twice_coriolis_is_skew(pose, d1, d2, dqa):
    q = pose(d1, d2)
    dqa = np.asarray(dqa)
    h = 1e-6

    def mr(s):
        qa = q[:2] + s * dqa
        return reduced_dynamics(np.concatenate([qa, passive_angles(qa)]), dqa)[0]

    mr_dot = (mr(h) - mr(-h)) / (2 * h)
    Cr = reduced_dynamics(q, dqa)[1]
    S = mr_dot - 2 * Cr
    np.testing.assert_allclose(S, -S.T, atol=1e-6)
    # and the full four-joint model, with the exact derivative of M
    dq = velocity_map(q) @ dqa
    m_dot = (inertia_matrix(q + h * dq) - inertia_matrix(q - h * dq)) / (2 * h)
    S4 = m_dot - 2 * coriolis_matrix(q, dq)
    np.testing.assert_allclose(S4, -S4.T, atol=1e-6)


@settings(max_examples=30, deadline=None)
@given(angle, angle, vec2, st.tuples(rate, rate, rate, rate, rate, rate))
def test_reduced_model_agrees_with_full_dae(pose, d1, d2, dqa, torques):
    """The plant's q_a'' equals the one of the full DAE solved for (q'', lambda)."""
    q = pose(d1, d2)
    dqa = np.asarray(dqa)
    u = np.asarray(torques)
    robot = five_bar_robot()
    x = np.concatenate([q[:2], dqa])
    acc_reduced = robot._rhs(0.0, x, u)[2:]
    dq = velocity_map(q) @ dqa
    acc_full, _ = _full_dae_acceleration(q, dq, np.array([u[0], u[1], 0, 0]), u[2:])
    np.testing.assert_allclose(acc_reduced, acc_full[:2], rtol=1e-8, atol=1e-8)


def test_fast_terms_match_reference_functions_for_other_geometry():
    params = FiveBarParameters(l=(0.40, 0.50, 0.45, 0.55), d=0.30, m=(0.2, 0.3, 0.25, 0.35))
    theta = params.theta
    rng = np.random.default_rng(3)
    for _ in range(5):
        qa = rng.uniform(0.6, 1.4, 2)
        q = np.concatenate([qa, passive_angles(qa, params)])
        assert np.abs(constraint(q, params)).max() < 1e-13
        dqa, a, b = rng.normal(size=(3, 2))
        t = reduced_terms(q, dqa, a, b, theta, params)
        Mr, Cr, Gr, W = reduced_dynamics(q, dqa, theta, params)
        np.testing.assert_allclose(t.W, W, atol=1e-12)
        np.testing.assert_allclose(t.Wdot, velocity_map_rate(q, W @ dqa, params), atol=1e-12)
        np.testing.assert_allclose(t.Y, regressor(q, dqa, a, b, params), atol=1e-12)
        np.testing.assert_allclose(t.Mr, Mr, atol=1e-12)
        np.testing.assert_allclose(t.Cr, Cr, atol=1e-12)
        np.testing.assert_allclose(t.Gr, Gr, atol=1e-12)
        np.testing.assert_allclose(t.Y @ theta, Mr @ a + Cr @ b + Gr, atol=1e-12)
