"""Algorithm 2 (regularization): hidden constraints, consistency, reduced model and drift."""

import control
import numpy as np
import pytest
import scipy.integrate
import sympy as sp

from adaptctl.analysis.dae import SemiExplicitDAE, cartesian_pendulum, regularize
from adaptctl.analysis.dae.linalg import Sampler
from adaptctl.analysis.errors import DAEAssumptionError, RankDropError

x1, x2, x3, z, u, th, w = sp.symbols("x1 x2 x3 z u th w")
G = 9.81


def hand_pendulum_rhs(t, s, u_fun, w_fun, theta):
    """Cartesian pendulum with the rod force derived by hand from d^2/dt^2 (r^2) = 0."""
    px, py, vx, vy = s
    uu, ww = u_fun(t), w_fun(t)
    lam = (vx**2 + vy**2 - G * py - theta * (px * vx + py * vy) + ww * px) / (px**2 + py**2)
    return [vx, vy, -lam * px - uu * py - theta * vx + ww,
            -lam * py - G + uu * px - theta * vy]


def consistent_pendulum_state(angle, omega):
    return np.array([np.sin(angle), -np.cos(angle), omega * np.cos(angle),
                     omega * np.sin(angle)])


def test_pendulum_hidden_constraints_and_regular_form():
    dae = cartesian_pendulum()
    reg = regularize(dae, point=[0.0, -1.0, 0.0, 0.0])
    px, py, vx, vy = dae.x
    assert reg.index == 3
    expected = [px**2 + py**2 - 1, 2 * px * vx + 2 * py * vy]
    assert all(sp.expand(e - f) == 0 for e, f in zip(reg.hidden_constraints, expected,
                                                      strict=True))
    assert reg.hidden_labels == ["constraint[0]", "d^1/dt^1 constraint[0]"]
    assert reg.regular.m == 1
    assert Sampler(dae.x).rank(reg.regular.E) == reg.regular.m  # full row rank
    assert sp.expand(reg.regular.H[0]) == -2 * px**2 - 2 * py**2
    # the appended row is the second derivative of the constraint (it carries th and w)
    assert sp.expand(reg.regular.Psi[0]) == 2 * px
    assert reg.chains[0].chain.number == 2


def test_index_one_dae_is_already_regular():
    dae = SemiExplicitDAE([x1, x2], [z], [x2, z + u], [z - x1 * x2 + u], u=[u])
    reg = regularize(dae)
    assert reg.index == 1 and reg.hidden_constraints.shape[0] == 0
    assert list(reg.regular.constraint) == list(dae.constraint)
    assert reg.is_consistent([0.3, 0.4])  # no hidden constraint: every x is consistent


def test_dependent_rows_give_hidden_constraint_with_combination():
    z1 = sp.Symbol("z1")
    dae = SemiExplicitDAE([x1, x2, x3], [z1], [x3, u + z1, -x3],
                          [z1 + x1, 2 * z1 + x2], u=[u])
    reg = regularize(dae)
    # row 1 - 2 row 0 is the hidden constraint x2 - 2 x1 = 0; its derivative u + z1 - 2 x3
    # is appended, and [G, H] = [[0, 1], [1, 1]] has full row rank
    assert list(reg.hidden_constraints) == [x2 - 2 * x1]
    assert reg.regular.E == sp.Matrix([[0, 1], [1, 1]])
    assert reg.index == 1  # with u given, z1 is determined at once (u is then constrained)


@pytest.mark.parametrize(
    ("xdot", "constraint", "symbol", "where"),
    [([x2 + th, z + u], [x1], "theta", "d^1/dt^1 of constraint[0]"),
     ([x2 + w * x1, z + u], [x1], "w", "d^1/dt^1 of constraint[0]"),
     ([x2, z + u], [z + x1, 2 * z + x2 + th], "theta", "constraint[1]")],
)
def test_hidden_constraint_depending_on_theta_or_w_is_refused(xdot, constraint, symbol, where):
    dae = SemiExplicitDAE([x1, x2], [z], xdot, constraint, u=[u], theta=[th], w=[w])
    with pytest.raises(DAEAssumptionError) as err:
        regularize(dae, point=[0.5, 0.25])
    msg = str(err.value)
    assert where in msg and f"nonzero {symbol}" in msg and "x1=0.5" in msg


def test_rank_drop_at_point_names_the_point():
    with pytest.raises(RankDropError, match=r"px=0, py=0"):
        regularize(cartesian_pendulum(), point=[0.0, 0.0, 0.1, 0.0])


def test_consistency_check_and_projection():
    reg = regularize(cartesian_pendulum())
    good = consistent_pendulum_state(0.4, 0.7)
    assert reg.is_consistent(good)
    bad = good + np.array([0.0, 0.0, 0.01, 0.0])
    assert not reg.is_consistent(bad)
    assert abs(reg.consistency_residual(bad)[1]) > 1e-3
    fixed = reg.consistent_state(bad, fixed=["px", "py"])
    assert reg.is_consistent(fixed, tol=1e-11)
    np.testing.assert_allclose(fixed[:2], bad[:2])
    # the algebraic variable from the regular constraint equals the hand-derived rod force
    uu, ww, theta = 0.3, -0.2, 0.15
    lam = reg.algebraic_values(good, [uu], [theta], [ww])
    hand = hand_pendulum_rhs(0.0, good, lambda t: uu, lambda t: ww, theta)
    expected = -(hand[2] + uu * good[1] + theta * good[2] - ww) / good[0]
    assert lam[0] == pytest.approx(expected, rel=1e-10)
    res = reg.consistency_residual(good, u0=[uu], z0=lam, theta=[theta], w0=[ww])
    np.testing.assert_allclose(res, 0.0, atol=1e-12)


def test_reduced_iosystem_matches_hand_derived_pendulum():
    reg = regularize(cartesian_pendulum())
    sys = reg.to_iosystem(theta=[0.2], include_algebraic=True)
    assert isinstance(sys, control.NonlinearIOSystem)
    assert sys.input_labels == ["u", "w"] and sys.output_labels == ["px", "lam"]
    assert sys.state_labels == ["px", "py", "vx", "vy"]
    t = np.linspace(0.0, 3.0, 61)
    U = np.vstack([0.5 * np.sin(2 * t), 0.3 * np.cos(t)])
    x0 = consistent_pendulum_state(0.5, 0.0)
    resp = control.input_output_response(
        sys, t, U, x0, params={"th": 0.1},
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12}, solve_ivp_method="DOP853")
    ref = scipy.integrate.solve_ivp(
        hand_pendulum_rhs, (t[0], t[-1]), x0, t_eval=t, method="DOP853", rtol=1e-10,
        atol=1e-12, args=(lambda s: np.interp(s, t, U[0]), lambda s: np.interp(s, t, U[1]),
                          0.1))
    np.testing.assert_allclose(resp.outputs[0], ref.y[0], atol=1e-7)


def test_drift_measured_and_bounded_with_stabilisation():
    reg = regularize(cartesian_pendulum())
    t = np.linspace(0.0, 6.0, 121)
    x0 = consistent_pendulum_state(0.8, 0.0)
    plain = reg.simulate(t, x0, theta=[0.0])
    assert plain.max_drift < 1e-7  # consistent start: drift only from integration error
    # start off the velocity-level manifold: unstabilised, the position constraint drifts
    # linearly; Baumgarte makes the error decay; projection removes it at every output time
    bad = x0 + np.array([0.0, 0.0, 0.0, 2e-3])
    drifting = reg.simulate(t, bad, theta=[0.0])
    assert abs(drifting.hidden[0, -1]) > 5e-3
    baum = reg.simulate(t, bad, theta=[0.0], stabilization="baumgarte", alpha=4.0)
    assert np.abs(baum.hidden[:, -1]).max() < 1e-6
    assert np.abs(baum.hidden[:, -1]).max() < 1e-3 * np.abs(drifting.hidden[:, -1]).max()
    proj = reg.simulate(t, bad, theta=[0.0], projection=True)
    assert np.abs(proj.hidden[:, 1:]).max() < 1e-10
    with pytest.raises(ValueError, match="alpha must be positive"):
        reg.simulate(t, x0, theta=[0.0], stabilization="baumgarte", alpha=-1.0)
    with pytest.raises(ValueError, match="stabilization"):
        reg.to_iosystem(theta=[0.0], stabilization="magic")


def test_missing_parameter_value_is_reported():
    reg = regularize(cartesian_pendulum())
    with pytest.raises(ValueError, match="th"):
        reg.to_iosystem()


def test_hidden_constraints_with_dependent_last_rows_are_refused():
    # both position constraints reach the unknowns only through z1 + z2: z1 - z2 is never
    # determined, the second chain is eliminated by the first appended row forever
    z1, z2, x4 = sp.symbols("z1 z2 x4")
    dae = SemiExplicitDAE([x1, x2, x3, x4], [z1, z2], [x3, x4, z1 + z2, z1 + z2 + x1],
                          [x1, x2])
    with pytest.raises(DAEAssumptionError, match=r"constraint\[1\].*not regularizable"):
        regularize(dae)


def test_index_undefined_with_given_input_but_regularizable_by_feedback():
    # x1' = u, x2' = z, 0 = x1: with u(t) given, z is never determined (no index); Algorithm 2
    # appends 0 = u, a full-row-rank equation in (u, z) that leaves z free (H = 0)
    dae = SemiExplicitDAE([x1, x2], [z], [u, z], [x1], u=[u])
    reg = regularize(dae)
    assert reg.index is None
    assert reg.regular.E == sp.Matrix([[1, 0]]) and list(reg.hidden_constraints) == [x1]
    with pytest.raises(ValueError, match="singular"):
        reg.algebraic_values([0.0, 0.0], [0.0])
