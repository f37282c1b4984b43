"""The hand-written numeric five-bar functions against the one symbolic model.

``symbolic_constraint`` of :mod:`adaptctl.plants.five_bar.symbolic` is the single statement of the
loop-closure constraint (Abareghi (2015), eqs. (4-2)-(4-4)) and ``symbolic_dynamics`` the one of
``M, C, G`` (eq. (4-1)); the fast numeric kinematics and dynamics, the closed-form passive angles
and the DAE are checked against them over random poses and random geometries.
"""

import numpy as np
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.plants.five_bar import (
    FiveBarParameters,
    constraint,
    constraint_jacobian,
    constraint_jacobian_rate,
    coriolis_matrix,
    five_bar_dae,
    gravity_vector,
    inertia_matrix,
    passive_angles,
    velocity_map,
    velocity_map_rate,
)
from adaptctl.plants.five_bar.symbolic import symbolic_constraint, symbolic_dynamics

Q, DQ, TH = sp.symbols("q1:5"), sp.symbols("dq1:5"), sp.symbols("th1:11")
L, D = sp.symbols("l1:5"), sp.Symbol("d")
PHI = symbolic_constraint(Q, L, D)
JAC = PHI.jacobian(Q)
JAC_RATE = sum((JAC.diff(Q[k]) * DQ[k] for k in range(4)), sp.zeros(2, 4))
PHI_F = sp.lambdify((Q, L, D), PHI, "numpy")
JAC_F = sp.lambdify((Q, L), JAC, "numpy")
JAC_RATE_F = sp.lambdify((Q, DQ, L), JAC_RATE, "numpy")
M_F, C_F, G_F = (sp.lambdify((Q, DQ, TH), e, "numpy") for e in symbolic_dynamics(Q, DQ, TH))

angles = st.tuples(*[st.floats(-np.pi, np.pi)] * 4)
rates = st.tuples(*[st.floats(-3.0, 3.0)] * 4)
branches = st.sampled_from([1, -1])
length = st.floats(0.2, 0.6)
geometries = st.builds(lambda l1, l2, l3, l4, d: FiveBarParameters(l=(l1, l2, l3, l4), d=d),
                       length, length, length, length, st.floats(0.05, 0.6))


def _closing_pose(qa, params, branch):
    """The loop-closing pose at the active angles ``qa``, kept away from the aligned links."""
    try:
        q = np.concatenate([qa, passive_angles(qa, params, branch)])
    except SingularConfigurationError:
        assume(False)
    assume(abs(np.sin(q[0] + q[2] - q[1] - q[3])) > 1e-2)
    return q


@settings(max_examples=60, deadline=None)
@given(geometries, angles, branches)
def test_passive_angles_solve_the_symbolic_constraint(params, q, branch):
    q = _closing_pose(np.array(q[:2]), params, branch)
    np.testing.assert_allclose(PHI_F(q, params.l, params.d).ravel(), 0.0, atol=1e-12)
    # W spans the null space of the symbolic Jacobian at the solution
    np.testing.assert_allclose(JAC_F(q, params.l) @ velocity_map(q, params), 0.0, atol=1e-10)


@settings(max_examples=60, deadline=None)
@given(geometries, angles, rates)
def test_numeric_constraint_and_jacobians_equal_the_symbolic_ones(params, q, dq):
    q, dq = np.array(q), np.array(dq)
    np.testing.assert_allclose(constraint(q, params), PHI_F(q, params.l, params.d).ravel(),
                               atol=1e-14)
    np.testing.assert_allclose(constraint_jacobian(q, params), JAC_F(q, params.l), atol=1e-14)
    np.testing.assert_allclose(constraint_jacobian_rate(q, dq, params),
                               JAC_RATE_F(q, dq, params.l), atol=1e-13)


@settings(max_examples=40, deadline=None)
@given(geometries, angles, branches, st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)))
def test_velocity_map_rate_follows_from_the_symbolic_constraint(params, q, branch, dqa):
    """``Phi_q Wdot + Phi_q' W = 0``: the time derivative of ``Phi_q W = 0``."""
    q = _closing_pose(np.array(q[:2]), params, branch)
    W = velocity_map(q, params)
    dq = W @ np.array(dqa)
    residual = (JAC_F(q, params.l) @ velocity_map_rate(q, dq, params)
                + JAC_RATE_F(q, dq, params.l) @ W)
    np.testing.assert_allclose(residual, 0.0, atol=1e-9)


def test_passive_jacobian_determinant():
    """``det Phi_p = l3 l4 sin(q1 + q3 - q2 - q4)``, the singularity test of the kinematics."""
    det = JAC[:, 2:].det() - L[2] * L[3] * sp.sin(Q[0] + Q[2] - Q[1] - Q[3])
    assert sp.simplify(det) == 0


@settings(max_examples=40, deadline=None)
@given(angles, rates, st.lists(st.floats(0.01, 2.0), min_size=10, max_size=10))
def test_numeric_dynamics_equal_the_symbolic_ones(q, dq, theta):
    q, dq, theta = np.array(q), np.array(dq), np.array(theta)
    np.testing.assert_allclose(inertia_matrix(q, theta), M_F(q, dq, theta), atol=1e-14)
    np.testing.assert_allclose(coriolis_matrix(q, dq, theta), C_F(q, dq, theta), atol=1e-13)
    np.testing.assert_allclose(gravity_vector(q, theta), G_F(q, dq, theta).ravel(), atol=1e-14)


def test_dae_constraint_is_the_numeric_loop_closure():
    params = FiveBarParameters(l=(0.40, 0.50, 0.45, 0.55), d=0.30)
    dae = five_bar_dae(params)
    q = dae.x[:4]
    phi = sp.lambdify(dae.x, dae.constraint, "numpy")
    jac = sp.lambdify(dae.x, dae.constraint.jacobian(q), "numpy")
    rng = np.random.default_rng(5)
    for qa in rng.uniform(0.6, 1.4, (5, 2)):
        x = np.concatenate([qa, passive_angles(qa, params), np.zeros(4)])
        np.testing.assert_allclose(phi(*x).ravel(), 0.0, atol=1e-13)
        np.testing.assert_allclose(jac(*x), constraint_jacobian(x[:4], params), atol=1e-14)
