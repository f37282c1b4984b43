"""The regular and the standardized pendulum on non-finite states and inputs (a diverging
simulation): the Python systems and their kernels give NaN where a value depends on the
non-finite entry (``px' = vx`` and ``zeta1_1' = zeta1_2`` stay copies), and raise nothing but
the library's errors (a singular ``H`` at a finite state is a RankDropError)."""

import numpy as np
import pytest

from adaptctl.analysis import compile_system
from adaptctl.analysis.dae import cartesian_pendulum, standardize
from adaptctl.analysis.errors import RankDropError
from adaptctl.analysis.simulation.kernels import kernel_of

POINT = np.array([0.3, -0.95, 0.0, 0.0])
NONFINITE = [np.nan, np.inf, -np.inf]
STD = standardize(cartesian_pendulum(), point=POINT)
X = STD.regularization.consistent_state(POINT + [0.05, 0.0, 0.2, 0.0])   # px, py, vx, vy
U = np.array([0.4, -0.3])                                                  # v (or u), w
SYSTEMS = {
    "x": STD.to_iosystem(theta=[0.5], coordinates="x"),
    "reduced": STD.regularization.to_iosystem(theta=[0.5], stabilization="baumgarte",
                                              alpha=10.0),
}
ZETA = STD.to_iosystem(theta=[0.5])
S = STD.transform(X)                                                       # zeta1_1, zeta1_2


def with_entry(v, i, value):
    v = np.array(v, dtype=float)
    v[i] = value
    return v


def agree(sys, x, u):
    """The kernel's update has the Python system's NaN and infinities, its finite entries to
    round-off; returns the Python value."""
    k = kernel_of(sys)
    with np.errstate(all="ignore"):
        want = sys.dynamics(0.0, x, u)
    got = k.update(0.0, x, u, k.params)
    np.testing.assert_array_equal(np.isfinite(got), np.isfinite(want))
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    ok = np.isfinite(want)
    np.testing.assert_allclose(got[ok], want[ok], rtol=1e-9, atol=1e-9)
    return want


@pytest.mark.parametrize("value", NONFINITE)
@pytest.mark.parametrize("where", [("x", 0), ("x", 1), ("u", 0), ("u", 1)])
@pytest.mark.parametrize("which", sorted(SYSTEMS))
def test_positions_rates_stay_copies_of_the_velocities(which, where, value):
    x, u = X, U
    if where[0] == "x":
        x = with_entry(X, where[1], value)
    else:
        u = with_entry(U, where[1], value)
    dx = agree(SYSTEMS[which], x, u)          # px = NaN raised LinAlgError('SVD did not ...')
    np.testing.assert_array_equal(dx[:2], x[2:])
    assert not np.isfinite(dx[2:]).any()


@pytest.mark.parametrize("value", NONFINITE)
@pytest.mark.parametrize("which", sorted(SYSTEMS))
def test_a_non_finite_velocity_is_nan_where_it_enters(which, value):
    dx = agree(SYSTEMS[which], with_entry(X, 2, value), U)
    assert not np.isfinite(dx[0]) and dx[1] == X[3]


@pytest.mark.parametrize("value", NONFINITE)
@pytest.mark.parametrize("where", [("s", 0), ("u", 0), ("u", 1)])
def test_the_standardized_chain_keeps_zeta1_1_rate_a_copy(where, value):
    s, u = S, U
    if where[0] == "s":
        s = with_entry(S, where[1], value)      # raised ValueError / OverflowError before
    else:
        u = with_entry(U, where[1], value)
    ds = agree(ZETA, s, u)
    assert ds[0] == s[1] and not np.isfinite(ds[1])


@pytest.mark.parametrize("value", NONFINITE)
def test_a_non_finite_coordinate_has_no_state(value):
    assert np.isnan(STD.inverse_transform(with_entry(S, 1, value))).all()
    k = kernel_of(ZETA)
    s = with_entry(S, 1, value)
    assert np.isnan(ZETA.output(0.0, s, U)).all() and np.isnan(k.output(0.0, s, U, k.params)).all()
    assert not np.isfinite(agree(ZETA, s, U)).any()


def test_solve_z_of_a_non_finite_state_is_nan_and_of_a_singular_h_the_named_error():
    num = STD.regularization.numeric
    with np.errstate(all="ignore"):
        assert np.isnan(num.solve_z(with_entry(X, 0, np.nan), [0.1], [0.5], [0.0])).all()
    with pytest.raises(RankDropError, match="H is singular"):
        num.solve_z(np.zeros(4), [0.1], [0.5], [0.0])   # H = -2 (px^2 + py^2) = 0


def test_feedback_of_a_non_finite_state_is_nan():
    with np.errstate(all="ignore"):
        assert np.isnan(STD.feedback(with_entry(X, 0, np.inf), [0.2])).all()
        assert np.isnan(STD.feedback(X, [np.nan])).all()


def test_the_numba_engine_returns_nan_for_a_diverged_state():
    fast = compile_system(SYSTEMS["x"], engine="numba")
    dx = fast.dynamics(0.0, with_entry(X, 0, np.nan), U)     # the Python re-evaluation raised
    np.testing.assert_array_equal(dx[:2], X[2:])
    assert np.isnan(dx[2:]).all()
