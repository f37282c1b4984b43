"""Five-bar robot kinematics (Abareghi (2015), Ch. 4): loop closure, passive angles, W."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.plants.five_bar import (
    Q0_THESIS,
    QD_THESIS,
    constraint,
    full_state,
    passive_angles,
    reduced_dynamics,
    velocity_map,
    velocity_map_rate,
)

angle = st.floats(-0.6, 0.6)
rate = st.floats(-2.0, 2.0)
vec2 = st.tuples(rate, rate)


@settings(max_examples=30, deadline=None)
@given(angle, angle, vec2)
def test_velocity_map_rate_is_derivative_of_velocity_map(pose, d1, d2, dqa):
    q = pose(d1, d2)
    dqa = np.asarray(dqa)
    h = 1e-6

    def w(s):
        qa = q[:2] + s * dqa
        return velocity_map(np.concatenate([qa, passive_angles(qa)]))

    dq = velocity_map(q) @ dqa
    np.testing.assert_allclose(velocity_map_rate(q, dq), (w(h) - w(-h)) / (2 * h), atol=1e-6)


def test_thesis_poses_close_the_loop():
    assert np.abs(constraint(Q0_THESIS)).max() < 1e-6
    np.testing.assert_allclose(np.rad2deg(passive_angles(Q0_THESIS[:2])), [62.55, 117.44],
                               atol=0.01)
    np.testing.assert_allclose(passive_angles(QD_THESIS[:2]), QD_THESIS[2:], atol=1e-4)
    assert np.abs(constraint(QD_THESIS)).max() < 1e-4
    q, dq = full_state(QD_THESIS[:2], [0.0, 0.0])
    assert np.abs(constraint(q)).max() < 1e-14


def test_aligned_links_raise():
    # links 3 and 4 aligned: q1 + q3 = q2 + q4
    q = np.array([0.3, 0.5, 0.7, 0.5])
    with pytest.raises(SingularConfigurationError, match="aligned"):
        velocity_map(q)
    with pytest.raises(ValueError, match="aligned"):
        reduced_dynamics(q, [0.0, 0.0])
    # an active pose at which the elbows are exactly l3 + l4 apart (links 3, 4 stretched)
    from scipy.optimize import brentq

    def gap(q2):
        ax, ay = 0.46 * np.cos(np.pi), 0.46 * np.sin(np.pi)
        return np.hypot(0.424 + 0.46 * np.cos(q2) - ax, 0.46 * np.sin(q2) - ay) - 0.92

    q2 = brentq(gap, 1.0, 2.5, xtol=1e-15)
    with pytest.raises(SingularConfigurationError, match="aligned|cannot close"):
        passive_angles([np.pi, q2])
    with pytest.raises(SingularConfigurationError, match="cannot close"):
        passive_angles([np.pi, 0.0])
