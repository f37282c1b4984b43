"""Algorithm 3 (standardization): feedback, coordinates, triangular form and simulation."""

import control
import numpy as np
import pytest
import scipy.integrate
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from adaptctl.analysis.dae import SemiExplicitDAE, cartesian_pendulum, standardize
from adaptctl.analysis.errors import RankDropError, SingularDecouplingError

x1, x2, x3, z, u, th, w = sp.symbols("x1 x2 x3 z u th w")
G = 9.81
TOL = {"rtol": 1e-10, "atol": 1e-12}


def zero_dynamics_dae():
    """Index 1, input in the constraint, one complementary coordinate."""
    return SemiExplicitDAE(
        [x1, x2, x3], [z],
        [x2 + th * sp.sin(x1), x3 + z + w * sp.cos(x1), -x3 + u + x1 * z],
        [z - x2 + u], u=[u], y=[x1], theta=[th], w=[w], name="ex1")


def pendulum_with_filter():
    """Pendulum plus a first-order filter of the horizontal position (zero dynamics)."""
    base = cartesian_pendulum()
    f = sp.Symbol("f", real=True)
    px = base.x[0]
    return SemiExplicitDAE(base.x + (f,), base.z, list(base.xdot) + [-2 * f + px * base.x[1]],
                           list(base.constraint), u=base.u, y=list(base.h), theta=base.theta,
                           w=base.w, output_names=base.output_names)


def hand_filter_rhs(t, s, std, v_fun, w_fun, theta):
    return hand_pendulum_rhs(t, s, std, v_fun, w_fun, theta) + [-2 * s[4] + s[0] * s[1]]


def hand_zero_dynamics_rhs(t, s, std, v_fun, w_fun, theta):
    a, b, c = s
    uu = std.feedback(s, [v_fun(t)])[0]
    zz = b - uu
    ww = w_fun(t)
    return [b + theta * np.sin(a), c + zz + ww * np.cos(a), -c + uu + a * zz]


def hand_pendulum_rhs(t, s, std, v_fun, w_fun, theta):
    """Pendulum (first four entries of ``s``) under the regular feedback of ``std``."""
    px, py, vx, vy = s[:4]
    uu = std.feedback(s, [v_fun(t)])[0]
    ww = w_fun(t)
    lam = (vx**2 + vy**2 - G * py - theta * (px * vx + py * vy) + ww * px) / (px**2 + py**2)
    return [vx, vy, -lam * px - uu * py - theta * vx + ww,
            -lam * py - G + uu * px - theta * vy]


def v_signal(t):
    return 0.5 * np.cos(2.0 * t)


def w_signal(t):
    return 0.3 * np.sin(1.5 * t)


def test_zero_dynamics_example_structure():
    std = standardize(zero_dynamics_dae(), point=[0.0, 0.0, 0.0])
    assert std.characteristic_numbers == [2]
    assert list(std.zeta) == [x1, x2] and list(std.eta) == [x3]
    assert sp.simplify(std.alpha[0] - (x2 + x3)) == 0
    assert std.beta == sp.Matrix([[-1]])
    assert std.check_triangular() == []
    assert std.is_triangular
    phis, psis = std.triangular_entries(np.array([0.3, 0.2, 0.1]))
    np.testing.assert_allclose(phis[0].ravel(), [np.sin(0.3), 0.0], atol=1e-14)
    np.testing.assert_allclose(psis[0].ravel(), [0.0, np.cos(0.3)], atol=1e-14)


def test_pendulum_structure_and_feedback_identity():
    dae = cartesian_pendulum()
    std = standardize(dae, point=[0.2, -1.0, 0.0, 0.0])
    assert std.characteristic_numbers == [2]
    assert std.eta.shape[0] == 0  # 4 states = 2 output coordinates + 2 hidden constraints
    assert std.point[dae.x[0]]**2 + std.point[dae.x[1]]**2 == pytest.approx(1.0)
    assert std.check_triangular() == []
    # symbolic lower-triangular form (2-46): px' = zeta1_2, vx' = v1 + phi th + psi w with
    # psi = 1 - px^2 / (px^2 + py^2) (the rod force reacts to the horizontal disturbance)
    px, py, vx, vy = dae.x
    th, w_ = dae.theta[0], dae.w[0]
    lt = std.lower_triangular
    assert lt[0] == sp.Symbol("zeta1_2")
    psi = sp.diff(lt[1], w_)
    assert sp.simplify(psi - (1 - px**2 / (px**2 + py**2))) == 0
    xs = np.array([0.6, -0.8, 0.3, 0.225])
    phis, psis = std.triangular_entries(xs)
    subs = dict(zip(dae.x, xs, strict=True))
    assert float(sp.diff(lt[1], th).subs(subs)) == pytest.approx(phis[0][1, 0], abs=1e-12)
    assert float(psi.subs(subs)) == pytest.approx(psis[0][1, 0], abs=1e-12)
    # with theta = w = 0 the feedback makes px'' = v exactly (pointwise)
    rng = np.random.default_rng(3)
    for _ in range(4):
        ang, om, v = rng.uniform(-0.8, 0.8, 3)
        s = np.array([np.sin(ang), -np.cos(ang), om * np.cos(ang), om * np.sin(ang)])
        acc = hand_pendulum_rhs(0.0, s, std, lambda t, v=v: v, lambda t: 0.0, 0.0)[2]
        assert acc == pytest.approx(v, abs=1e-10)


def test_transform_roundtrip():
    std = standardize(cartesian_pendulum(), point=[0.2, -1.0, 0.0, 0.0])
    x = std.inverse_transform([0.3, -0.4])
    np.testing.assert_allclose(std.transform(x), [0.3, -0.4], atol=1e-12)
    assert x[1] < 0  # the branch of the operating point (hanging)
    np.testing.assert_allclose(std.regularization.hidden_residual(x), 0.0, atol=1e-12)


def test_zero_dynamics_next_to_hidden_constraints():
    std = standardize(pendulum_with_filter(), point=[0.2, -1.0, 0.0, 0.0, 0.0])
    assert [str(e) for e in std.eta] == ["f"]  # the only direction left by zeta and mu
    assert std.check_triangular() == []


@pytest.mark.parametrize("example", ["zero_dynamics", "pendulum",
                                     pytest.param("pendulum_filter", marks=pytest.mark.slow)])
def test_original_dae_and_standardized_ode_agree(example):
    if example == "pendulum_filter":
        std = standardize(pendulum_with_filter(), point=[0.2, -1.0, 0.0, 0.0, 0.0])
        x0 = np.array([np.sin(0.3), -np.cos(0.3), 0.2 * np.cos(0.3), 0.2 * np.sin(0.3), 0.1])
        rhs = hand_filter_rhs
    elif example == "pendulum":
        std = standardize(cartesian_pendulum(), point=[0.2, -1.0, 0.0, 0.0])
        x0 = np.array([np.sin(0.3), -np.cos(0.3), 0.2 * np.cos(0.3), 0.2 * np.sin(0.3)])
        rhs = hand_pendulum_rhs
    else:
        std = standardize(zero_dynamics_dae(), point=[0.0, 0.0, 0.0])
        x0 = np.array([0.2, -0.1, 0.3])
        rhs = hand_zero_dynamics_rhs
    theta = 0.25
    t = np.linspace(0.0, 1.5, 31)
    U = np.vstack([v_signal(t), w_signal(t)])

    # python-control interpolates inputs linearly between time points: use the same signals
    def v_lin(s):
        return np.interp(s, t, U[0])

    def w_lin(s):
        return np.interp(s, t, U[1])

    ref = scipy.integrate.solve_ivp(rhs, (t[0], t[-1]), x0, t_eval=t, method="DOP853",
                                    args=(std, v_lin, w_lin, theta), **TOL)
    sys = std.to_iosystem(theta=[theta])
    assert sys.state_labels == std.zeta_names + std.eta_names
    assert sys.input_labels == ["v[0]", "w"]
    resp = control.input_output_response(sys, t, U, std.transform(x0),
                                         solve_ivp_method="DOP853", solve_ivp_kwargs=TOL)
    np.testing.assert_allclose(np.ravel(resp.outputs), ref.y[0], atol=1e-6)
    # the same closed loop in the original coordinates
    sys_x = std.to_iosystem(theta=[theta], coordinates="x")
    resp_x = control.input_output_response(sys_x, t, U, x0, solve_ivp_method="DOP853",
                                           solve_ivp_kwargs=TOL)
    np.testing.assert_allclose(np.ravel(resp_x.outputs), ref.y[0], atol=1e-7)


def test_integrator_chain_without_parameters_and_disturbance():
    """theta = 0, w = 0: y'' = v, so y has a closed form for v = 0.5 cos(2t)."""
    std = standardize(cartesian_pendulum(), point=[0.2, -1.0, 0.0, 0.0])
    x0 = np.array([np.sin(0.3), -np.cos(0.3), 0.2 * np.cos(0.3), 0.2 * np.sin(0.3)])
    t = np.linspace(0.0, 1.5, 31)
    ref = scipy.integrate.solve_ivp(hand_pendulum_rhs, (0.0, 1.5), x0, t_eval=t,
                                    method="DOP853", args=(std, v_signal, lambda s: 0.0, 0.0),
                                    **TOL)
    exact = x0[0] + x0[2] * t + 0.5 * (1.0 - np.cos(2.0 * t)) / 4.0
    np.testing.assert_allclose(ref.y[0], exact, atol=1e-8)


def test_check_triangular_reports_every_violation():
    # x1' = x2 + th x2 + w x3: both entries of the first equation break the structure
    dae = SemiExplicitDAE([x1, x2, x3], [], [x2 + th * x2 + w * x3, u, -x3], [], u=[u],
                          y=[x1], theta=[th], w=[w])
    std = standardize(dae, point=[0.1, 0.2, 0.3])
    assert list(std.eta) == [x3]
    found = {(v.equation, v.kind, v.entry, v.coordinate) for v in std.check_triangular()}
    assert found == {("zeta1_1", "theta", "th", "zeta1_2"), ("zeta1_1", "w", "w", "eta1")}
    assert not std.is_triangular
    assert "depends on zeta1_2" in str(std.check_triangular()[0]) or \
        "depends on zeta1_2" in str(std.check_triangular()[1])


def test_structure_patterns_for_two_outputs():
    a1, a2, b1, b2, u1, u2 = sp.symbols("a1 a2 b1 b2 u1 u2")
    # a1' = b1 + th a2 (depends on the other output's first coordinate)
    dae = SemiExplicitDAE([a1, b1, a2, b2], [], [b1 + th * a2, u1, b2, u2], [], u=[u1, u2],
                          y=[a1, a2], theta=[th])
    assert standardize(dae, point=[0.1] * 4, structure="level").check_triangular() == []
    assert standardize(dae, point=[0.1] * 4, structure="sequential").check_triangular() != []
    bad = standardize(dae, point=[0.1] * 4, structure="decoupled").check_triangular()
    assert [(v.equation, v.coordinate) for v in bad] == [("zeta1_1", "zeta2_1")]
    with pytest.raises(ValueError, match="structure"):
        standardize(dae, structure="upper")


def test_rank_drop_of_output_chain_names_the_point():
    # horizontal pendulum (py = 0): the perpendicular force cannot move px, the output's
    # characteristic number changes there
    with pytest.raises(RankDropError, match=r"output px.*py=0"):
        standardize(cartesian_pendulum(), point=[1.0, 0.0, 0.0, 0.0])


def test_singular_decoupling_matrix_names_the_point():
    u1, u2 = sp.symbols("u1 u2")
    # D = [[1, 1], [1, x3]] is singular where x3 = 1
    dae = SemiExplicitDAE([x1, x2, x3], [], [u1 + u2, u1 + x3 * u2, -x3], [], u=[u1, u2],
                          y=[x1, x2])
    assert standardize(dae, point=[0.0, 0.0, 0.5]).characteristic_numbers == [1, 1]
    with pytest.raises(SingularDecouplingError, match=r"decoupling matrix.*x3=1"):
        standardize(dae, point=[0.0, 0.0, 1.0])


def test_non_square_decoupling_matrix():
    dae = SemiExplicitDAE([x1, x2], [], [x2, u], [], u=[u], y=[x1, x2])
    with pytest.raises(SingularDecouplingError, match="square"):
        standardize(dae, point=[0.0, 0.0])


def test_generically_singular_decoupling():
    u1, u2 = sp.symbols("u1 u2")
    dae = SemiExplicitDAE([x1, x2], [], [u1 + u2, 2 * u1 + 2 * u2], [], u=[u1, u2],
                          y=[x1, x2])
    with pytest.raises(SingularDecouplingError, match="every sample"):
        standardize(dae)


def test_complementary_coordinates_complete_a_diffeomorphism():
    # y = x1 + x3: the complement must contain x2, and (zeta, eta) must have a regular Jacobian
    dae = SemiExplicitDAE([x1, x2, x3], [], [u, -x2, x2], [], u=[u], y=[x1 + x3])
    std = standardize(dae, point=[0.0, 0.0, 0.0])
    assert std.characteristic_numbers == [1]
    assert x2 in list(std.eta) and len(std.eta) == 2
    coords = std.zeta.col_join(std.eta)
    assert coords.jacobian(sp.Matrix(dae.x)).det() != 0
    x = np.array([0.3, -0.2, 0.5])
    np.testing.assert_allclose(std.inverse_transform(std.transform(x)), x, atol=1e-12)


ints = st.integers(min_value=-2, max_value=2)


@settings(max_examples=20, deadline=None)
@given(st.lists(ints, min_size=9, max_size=9), st.lists(ints, min_size=3, max_size=3),
       st.lists(ints, min_size=3, max_size=3),
       st.lists(st.floats(min_value=-1, max_value=1), min_size=4, max_size=4))
def test_feedback_linearizes_linear_systems(a, b, c, xv):
    """For x' = A x + B u, y = C x with relative degree rho: y^(rho) = v under the feedback."""
    A, B, C = (np.array(a).reshape(3, 3), np.array(b).reshape(3, 1),
               np.array(c).reshape(1, 3))
    markov = [int((C @ np.linalg.matrix_power(A, k) @ B)[0, 0]) for k in range(3)]
    assume(any(markov))
    rho = next(k for k, m in enumerate(markov) if m != 0) + 1
    xs = sp.symbols("s0:3")
    dae = SemiExplicitDAE(xs, [], list(sp.Matrix(A) * sp.Matrix(xs) + sp.Matrix(B) * u), [],
                          u=[u], y=[(sp.Matrix(C) * sp.Matrix(xs))[0]])
    std = standardize(dae, point=[0.0, 0.0, 0.0])
    assert std.characteristic_numbers == [rho]
    x = np.array(xv[:3])
    uu = std.feedback(x, [xv[3]])
    top = C @ np.linalg.matrix_power(A, rho - 1) @ (A @ x + B.ravel() * uu[0])
    assert top[0] == pytest.approx(xv[3], abs=1e-9)
    assert std.check_triangular() == []
