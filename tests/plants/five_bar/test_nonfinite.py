"""A non-finite angle (a diverging simulation) in the five-bar robot's Python functions and
kernels: NaN where a value depends on it, no exception of another type, the rates copies of
the state; a pose the loop cannot close stays a SingularConfigurationError (NaN in every
entry of the kernels)."""

import numpy as np
import pytest

from adaptctl.analysis import compile_system
from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.plants.five_bar import FiveBarModel, FiveBarParameters, five_bar_robot, passive_angles
from adaptctl.plants.five_bar.kernels import passive
from adaptctl.plants.five_bar.kinematics import velocity_map

P = FiveBarParameters()
ROBOT = five_bar_robot()
NONFINITE = [np.nan, np.inf, -np.inf]
X = np.array([0.4, 1.1, 0.3, -0.2])                     # q1, q2, dq1, dq2
U = np.array([1.0, -0.5, 0.1, 0.2, -0.3, 0.4])
#: elbows too far apart: the loop cannot close
REFUSED = np.array([np.pi, 0.0])


def with_entry(v, i, value):
    v = np.array(v, dtype=float)
    v[i] = value
    return v


def same_nan(got, want):
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    np.testing.assert_allclose(got[np.isfinite(want)], want[np.isfinite(want)], rtol=1e-9)


@pytest.mark.parametrize("value", NONFINITE)
@pytest.mark.parametrize("i", [0, 1])
def test_passive_angles_of_a_non_finite_angle_are_nan(i, value):
    qa = with_entry([0.4, 1.1], i, value)
    assert np.isnan(passive_angles(qa)).all()          # not ValueError('math domain error')
    assert np.isnan(passive(qa[0], qa[1], np.asarray(P.l), P.d, 1.0)).all()


@pytest.mark.parametrize("value", NONFINITE)
@pytest.mark.parametrize("i", [0, 1])
def test_robot_block_keeps_what_does_not_depend_on_the_angle(i, value):
    x = with_entry(X, i, value)
    k = kernel_of(ROBOT)
    with np.errstate(all="ignore"):
        dx, y = ROBOT.dynamics(0.0, x, U), ROBOT.output(0.0, x, U)
    np.testing.assert_array_equal(dx[:2], X[2:])            # q' = dq
    assert np.isnan(dx[2:]).all()                           # the mass-matrix solve couples them
    np.testing.assert_array_equal(y[:2], x[:2])             # the angles themselves
    np.testing.assert_array_equal(y[4:6], X[2:])            # and the active rates
    assert np.isnan(y[[2, 3, 6, 7]]).all()                  # the passive ones depend on both
    same_nan(k.update(0.0, x, U, k.params), dx)
    same_nan(k.output(0.0, x, U, k.params), y)


@pytest.mark.parametrize("value", NONFINITE)
def test_model_terms_of_a_non_finite_angle(value):
    model = FiveBarModel()
    qa, dqa, a, b = np.array([value, 1.1]), np.array([0.3, -0.2]), np.ones(2), np.zeros(2)
    with np.errstate(all="ignore"):
        ref = model.terms(qa, dqa, a, b, P.theta)
    np.testing.assert_array_equal(ref.q[:2], qa)
    np.testing.assert_array_equal(ref.W[:2], np.eye(2))     # W = [I; W_p]
    for term in (ref.q[2:], ref.W[2:], ref.Mr, ref.Cr, ref.Gr):
        assert np.isnan(term).all()
    assert 0 < np.isnan(ref.Y).sum() < ref.Y.size           # Y holds a = q_a'' directly too
    fn, p = model.numba_terms()
    got = fn(qa, dqa, a, b, P.theta, p)
    for g, r in zip(got, (ref.q, ref.W, ref.Y, ref.Mr, ref.Cr, ref.Gr), strict=True):
        same_nan(g, r)


def test_velocity_map_check_passes_a_non_finite_angle():
    q = np.array([np.inf, 1.1, 0.2, 0.3])
    with np.errstate(all="ignore"):
        assert np.isnan(velocity_map(q)[2:]).all()          # math.sin(inf) would raise


def test_a_refused_pose_is_still_the_named_error_and_nan_everywhere_in_the_kernels():
    x = np.concatenate([REFUSED, [0.1, 0.2]])
    with pytest.raises(SingularConfigurationError):
        ROBOT.dynamics(0.0, x, U)
    k = kernel_of(ROBOT)
    assert np.isnan(k.update(0.0, x, U, k.params)).all()
    assert np.isnan(k.output(0.0, x, U, k.params)).all()
    model = FiveBarModel()
    with pytest.raises(SingularConfigurationError):
        model.terms(REFUSED, np.zeros(2), np.zeros(2), np.zeros(2))
    fn, p = model.numba_terms()
    q, *terms = fn(REFUSED, np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(10), p)
    assert np.isnan(q[2:]).all() and all(np.isnan(t).all() for t in terms)


def test_the_numba_engine_returns_nan_for_a_diverged_angle():
    # the engine re-evaluates the Python function where the kernel gives NaN, for a named
    # error; a diverged angle must not raise there (it used to: ValueError from math.cos)
    fast = compile_system(ROBOT, engine="numba")
    x = with_entry(X, 0, np.inf)
    dx = fast.dynamics(0.0, x, U)
    np.testing.assert_array_equal(dx[:2], X[2:])
    assert np.isnan(dx[2:]).all()
    assert np.isnan(fast.output(0.0, x, U)[2:4]).all()
