"""The robot controllers (4-36)/(4-38) and robot_closed_loop on non-finite states and inputs (a
diverging simulation): the Python laws and the kernels give NaN where a value depends on the
non-finite entry and nowhere else (the rates of the loop stay copies of its state, the
mass-matrix solve couples both accelerations), and raise nothing but the library's errors."""

import numpy as np
import pytest

from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.mrac.disturbance_decoupling import (
    robot_add_controller,
    robot_closed_loop,
    robot_plain_controller,
)
from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel, FiveBarParameters

MODEL, THETA, QD = FiveBarModel(), FiveBarParameters().theta, QD_THESIS[:2]
NONFINITE = [np.nan, np.inf, -np.inf]
CONTROLLERS = {"add": robot_add_controller(MODEL, QD), "plain": robot_plain_controller(MODEL, QD)}
LOOP = robot_closed_loop(MODEL, THETA, QD)
QA, DQA = np.array([0.9, 1.4]), np.array([0.3, -0.2])
X_LOOP = np.concatenate([QA, DQA, MODEL.theta0 + 0.1])
D = np.array([0.5, -0.4])


def with_entry(v, i, value):
    v = np.array(v, dtype=float)
    v[i] = value
    return v


def python(fn, *args):
    with np.errstate(all="ignore"):
        return fn(0.0, *args)


def agree(sys, x, u):
    """The kernel's update and output have the Python law's NaN and infinities, the finite
    entries to round-off; returns the Python values."""
    k = kernel_of(sys)
    out = []
    for fn, compiled in ((sys.dynamics, k.update), (sys.output, k.output)):
        want, got = python(fn, x, u), compiled(0.0, x, u, k.params)
        np.testing.assert_array_equal(np.isfinite(got), np.isfinite(want))
        np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
        ok = np.isfinite(want)
        np.testing.assert_allclose(got[ok], want[ok], rtol=1e-9, atol=1e-9)
        out.append(want)
    return out


@pytest.mark.parametrize("value", NONFINITE)
@pytest.mark.parametrize("which", sorted(CONTROLLERS))
def test_controller_of_a_non_finite_joint_angle_gives_nan(which, value):
    u = np.concatenate([with_entry(QA, 0, value), DQA])
    rate, tau = agree(CONTROLLERS[which], MODEL.theta0, u)  # not ValueError from math.cos
    assert not np.isfinite(rate).any() and not np.isfinite(tau).any()


@pytest.mark.parametrize("value", NONFINITE)
@pytest.mark.parametrize("i", [0, 1])
def test_loop_of_a_non_finite_joint_angle_keeps_the_rates(i, value):
    x = with_entry(X_LOOP, i, value)
    dx, y = agree(LOOP, x, D)
    np.testing.assert_array_equal(dx[:2], DQA)              # q_a' = dq_a
    assert not np.isfinite(dx[2:]).any()
    np.testing.assert_array_equal(y[[1 - i, 4, 5]], [QA[1 - i], *DQA])   # q_j, dq1, dq2


@pytest.mark.parametrize("value", NONFINITE)
@pytest.mark.parametrize("i", [4, 9])
def test_loop_of_a_non_finite_estimate_keeps_the_rates_and_the_update(i, value):
    dx, y = agree(LOOP, with_entry(X_LOOP, i, value), D)
    assert np.isfinite(dx[:2]).all() and np.isfinite(dx[4:]).all()  # Theta^' reads no Theta^
    assert not np.isfinite(dx[2:4]).any()                   # the torque, through M_r^-1
    assert np.isfinite(y[:6]).all() and np.isfinite(y[8:]).all()   # q, dq_a, z_1


@pytest.mark.parametrize("value", NONFINITE)
@pytest.mark.parametrize("j", [0, 1])
def test_loop_of_a_non_finite_disturbance_couples_only_the_accelerations(j, value):
    dx, _ = agree(LOOP, X_LOOP, with_entry(D, j, value))
    np.testing.assert_array_equal(dx[:2], DQA)
    assert not np.isfinite(dx[2:4]).any()                   # one solve for both
    assert np.isfinite(dx[4:]).all()


def test_loop_at_a_refused_pose_raises_the_named_error_and_its_kernel_gives_nan():
    x = with_entry(with_entry(X_LOOP, 0, np.pi), 1, 0.0)    # the loop cannot close
    with pytest.raises(SingularConfigurationError):
        LOOP.dynamics(0.0, x, D)
    k = kernel_of(LOOP)
    assert np.isnan(k.update(0.0, x, D, k.params)).all()
