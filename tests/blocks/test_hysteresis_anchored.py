"""Anchored parametrization of the adaptive hysteresis inverse: exactness, eq. (10)-(11), d_N."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from adaptctl import blocks
from adaptctl.blocks.hysteresis import (
    hysteresis_anchored_inverse_regressor,
    hysteresis_inverse_regressor,
)

N = 40
signal = arrays(float, N, elements=st.floats(-10.0, 10.0))
unit = arrays(float, (N, 5), elements=st.floats(0.0, 1.0))
M_MIN = 1e-3


@st.composite
def hystereses(draw):
    m = draw(st.floats(0.2, 5.0))
    c = draw(st.floats(-1.0, 1.0))
    return blocks.Hysteresis(m, m * draw(st.floats(0.05, 0.9)), c + draw(st.floats(0.01, 2.0)),
                             c - draw(st.floats(0.01, 2.0)))


def admissible(x):
    """Time-varying admissible estimates (theta_1 > theta_4 > 0, theta_2 > theta_3) from [0,1]^5."""
    t1 = 0.2 + 4.8 * x[:, 0]
    c = -1.0 + 2.0 * x[:, 1]
    return np.stack([t1, t1 * (c + 0.01 + 2 * x[:, 2]), t1 * (c - 0.01 - 2 * x[:, 3]),
                     t1 * (0.05 + 0.85 * x[:, 4])], axis=1)


def run(h, ud, theta, q0, anchor0, side0):
    """Inverse in series with the true hysteresis (exact discrete time), one row per sample."""
    q, anchor, side = q0, anchor0, side0
    rows = []
    for k in range(len(ud)):
        lam = side
        v, omega, a, anchor, side = hysteresis_anchored_inverse_regressor(
            ud[k], anchor, side, theta[k], M_MIN)
        u = float(h.step(v, q))
        omega_s, a_s = h.anchored_model_regressor(v, q, lam)
        q = float(h.memory(v, q))
        rows.append((float(v), omega, float(a), omega_s, float(a_s), u))
    return rows


@settings(max_examples=60, deadline=None)
@given(hystereses(), signal, signal, st.floats(0.0, 1.0))
def test_anchored_model_parametrization_is_exact_for_every_side(h, v, q, side):
    omega_s, a_s = h.anchored_model_regressor(v, q, side)
    np.testing.assert_allclose(omega_s @ h.theta + a_s, h.step(v, q), rtol=1e-9, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(hystereses(), signal, unit, st.floats(-5, 5), st.floats(-5, 5), st.floats(0.0, 1.0))
def test_control_error_identity_and_bound_independent_of_v(h, ud, x, q0, anchor0, side0):
    theta = admissible(x)
    for k, (_v, omega, a, omega_s, a_s, u) in enumerate(run(h, 3 * ud, theta, q0, anchor0,
                                                             side0)):
        assert omega @ theta[k] + a == pytest.approx(3 * ud[k], rel=1e-9, abs=1e-9)  # eq. (9)
        d_n = (omega_s - omega) @ h.theta + a_s - a  # eq. (11)
        assert u - 3 * ud[k] == pytest.approx(-(theta[k] - h.theta) @ omega + d_n, abs=1e-8)
        # |d_N| <= max(m (c_r - c_l), (m - m_t) w_hat): no |v| term (|v| here up to ~150)
        assert abs(d_n) <= float(h.anchored_disturbance_bound(theta[k])) * (1 + 1e-9) + 1e-8


@settings(max_examples=60, deadline=None)
@given(hystereses(), signal, st.floats(-5, 5), st.floats(0.0, 1.0))
def test_exact_parameters_and_initialisation_give_zero_disturbance(h, ud, anchor0, side0):
    # the model's memory matching the inverse's anchored segment
    q0 = (h.m - h.mt) * anchor0 - side0 * h.m * h.cr - (1 - side0) * h.m * h.cl
    theta = np.tile(h.theta, (N, 1))
    for k, (_, omega, a, omega_s, a_s, u) in enumerate(run(h, ud, theta, q0, anchor0, side0)):
        assert u == pytest.approx(ud[k], abs=1e-8)
        assert (omega_s - omega) @ h.theta + a_s - a == pytest.approx(0.0, abs=1e-8)


def line_of(ud, v, theta):
    """1 / 0 when the inverse output is on its lower / upper line, None on an inner segment."""
    for side, c in ((1.0, theta[1]), (0.0, theta[2])):
        if abs(theta[0] * v - c - ud) <= 1e-12 * (1 + abs(ud)):
            return side
    return None


def segments_left_together():
    """Wrong, drifting estimates; ``d_N`` (eq. (10)) on the samples where truth and inverse run
    on inner segments that left the same line at the same input, for both memories."""
    h = blocks.Hysteresis(0.9, 0.3, 0.05, -0.035)
    t = np.arange(0.0, 30.0, 0.01)
    ud = 0.2 * np.sin(0.4 * t) + 0.1 * np.sin(1.3 * t + 1.0)
    theta = np.array([1.0, 0.03, -0.05, 0.5]) + np.outer(np.sin(0.05 * t), [0.1, 0.01, 0.01, 0.1])
    out = {}
    for memory in ("anchored", "q"):
        q, anchor, side, q_hat = 0.0, 0.0, 1.0, 0.0
        left_true = left_inv = (np.nan, np.nan)
        d_left = []
        for k in range(t.size):
            if memory == "anchored":
                v, omega, a, anchor, side = hysteresis_anchored_inverse_regressor(
                    ud[k], anchor, side, theta[k], M_MIN)
            else:
                v, omega, a, q_hat = hysteresis_inverse_regressor(ud[k], q_hat, theta[k], M_MIN)
            v = float(v)
            u = float(h.step(v, q))
            chi = -h.model_regressor(v, q)[0][1:3]       # truth pushed on lower / upper line
            line = line_of(ud[k], v, theta[k])
            if chi.sum() == 0 and line is None and left_true == left_inv:
                d_left.append(u - omega @ h.theta - a)
            if chi.sum():
                left_true = (v, float(chi[0]))
            if line is not None:
                left_inv = (v, line)
            q = float(h.memory(v, q))
        out[memory] = np.array(d_left)
    return out


def test_segments_left_together_have_zero_disturbance_only_with_the_anchored_memory():
    d = segments_left_together()
    assert d["anchored"].size > 500
    np.testing.assert_allclose(d["anchored"], 0.0, atol=1e-12)
    # the memory q_hat = (theta_1 - theta_4) v_e - theta_2 carries the estimates of the exit
    # instant: d_N = [(m - m_t) - (theta_1 - theta_4)] v_e - (m c_r - theta_2) != 0
    assert np.max(np.abs(d["q"])) > 1e-3


def identify(regressor: str, t_final: float, h_step: float = 0.02, gain: float = 2.0,
             fast: float = 0.04):
    """Open-loop identification of a hysteresis through the inverse (normalised gradient);
    ``fast`` is the amplitude of a quick component that runs minor loops inside the band."""
    truth = blocks.Hysteresis(0.9, 0.3, 0.05, -0.035)
    theta = np.array([1.0, 0.0, 0.0, 0.5])
    q, anchor, side, q_hat = 0.0, 0.0, 0.5, 0.0
    for k in range(int(t_final / h_step)):
        t = k * h_step
        ud = 0.2 * np.sin(0.4 * t) + 0.1 * np.sin(1.3 * t + 1.0) + fast * np.sin(2.7 * t)
        if regressor == "anchored":
            v, omega, a, anchor, side = hysteresis_anchored_inverse_regressor(
                ud, anchor, side, theta, M_MIN)
        else:
            v, omega, a, q_hat = hysteresis_inverse_regressor(ud, q_hat, theta, M_MIN)
        u = float(truth.step(v, q))
        q = float(truth.memory(v, q))
        theta = theta + gain * h_step * omega * (u - ud) / (1.0 + omega @ omega)
        theta[0] = max(theta[0], 0.1)
        theta[3] = min(max(theta[3], 0.01), theta[0] - 0.01)
    return theta, truth.theta


def test_open_loop_identification_moves_the_inner_slope_towards_the_truth():
    theta, truth = identify("anchored", 100.0)
    np.testing.assert_allclose(theta[:3], truth[:3], atol=0.04)
    assert truth[3] < theta[3] < 0.5                       # from 0.5 towards 0.3


@pytest.mark.slow
def test_open_loop_identification_converges_with_the_anchored_regressor():
    theta, truth = identify("anchored", 800.0, fast=0.0)
    np.testing.assert_allclose(theta[:3], truth[:3], atol=0.01)
    assert abs(theta[3] - truth[3]) < 0.1                   # 0.386 at 800 s, still falling
    theta_q, _ = identify("q", 800.0, fast=0.0)
    assert theta_q[3] > 0.8                                 # the q memory: 0.3 drifts to 0.86
