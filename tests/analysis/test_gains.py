"""Empirical L2 gain and dissipation checks against LTI theory (Riccati storage, linfnorm)."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg as sl
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.gains import dissipation_margin, dissipation_rate, l2_gain, signal_energy

# A stable MIMO plant (2 inputs, 2 outputs, 3 states) used throughout.
A = np.array([[-1.0, 2.0, 0.0], [0.0, -3.0, 1.0], [0.5, 0.0, -2.0]])
B = np.array([[1.0, 0.0], [1.0, 0.5], [0.0, 1.0]])
C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 2.0]])
PLANT = control.ss(A, B, C, np.zeros((2, 2)))
NORM = control.linfnorm(PLANT)[0]


def _riccati_storage(gamma: float) -> np.ndarray:
    """Stabilising X of A'X + XA + C'C + X B B' X / gamma^2 = 0 (bounded-real Riccati)."""
    X = sl.solve_continuous_are(A, B, C.T @ C, -(gamma**2) * np.eye(2))
    closed = A + B @ B.T @ X / gamma**2
    assert np.max(np.linalg.eigvals(closed).real) < 0
    return X


def _simulate(timepts, w):
    x0 = np.zeros(3)
    resp = control.forced_response(PLANT, timepts, w, x0, return_x=True)
    return resp.states, resp.outputs


@given(
    c=st.floats(-50, 50, allow_nan=False),
    seed=st.integers(0, 2**31 - 1),
)
@settings(max_examples=25, deadline=None)
def test_l2_gain_is_homogeneous(c, seed):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 5, 40))
    t = np.unique(t)
    w = rng.standard_normal((2, t.size))
    assert l2_gain(t, w, c * w) == pytest.approx(abs(c), rel=1e-12, abs=1e-12)


def test_signal_energy_matches_closed_form():
    t = np.linspace(0.0, np.pi, 20001)
    # int_0^pi sin^2 + 4 cos^2 = pi/2 + 2 pi
    energy = signal_energy(t, np.vstack([np.sin(t), 2 * np.cos(t)]))
    assert energy == pytest.approx(2.5 * np.pi, rel=1e-7)


def test_l2_gain_of_lti_response_is_bounded_by_hinf_norm_and_approaches_it():
    # Random input from rest: the energy ratio never exceeds the H-infinity norm.
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 20.0, 4001)
    w = rng.standard_normal((2, t.size))
    _, y = _simulate(t, w)
    assert l2_gain(t, w, y) <= NORM * (1 + 1e-6)

    # A long sinusoid along the worst input direction at the peak frequency nearly attains it.
    omega = np.logspace(-2, 2, 2001)
    sig = np.array([np.linalg.svd(PLANT(1j * wk), compute_uv=False)[0] for wk in omega])
    wpk = omega[np.argmax(sig)]
    _, _, vh = np.linalg.svd(PLANT(1j * wpk))
    v = vh[0].conj()
    t = np.linspace(0.0, 400.0, 80001)
    w = np.real(np.outer(v, np.exp(1j * wpk * t)))
    _, y = _simulate(t, w)
    gain = l2_gain(t, w, y)
    assert gain <= NORM * (1 + 1e-6)
    assert gain == pytest.approx(NORM, rel=2e-2)


def test_dissipation_identity_with_riccati_storage():
    """V = x'Xx gives V' + |y|^2 - g^2 |w|^2 = -g^2 |w - B'X x / g^2|^2 exactly."""
    gamma = 1.2 * NORM
    X = _riccati_storage(gamma)
    t = np.linspace(0.0, 10.0, 5001)
    w = np.vstack([np.sin(1.3 * t) + 0.3, np.cos(0.7 * t) * np.exp(-0.1 * t)])
    x, y = _simulate(t, w)
    V = np.einsum("it,ij,jt->t", x, X, x)
    Vdot = 2 * np.einsum("it,ij,jt->t", x, X, A @ x + B @ w)
    worst = w - B.T @ X @ x / gamma**2
    expected = -(gamma**2) * np.sum(worst**2, axis=0)

    exact = dissipation_rate(t, V, y, w, gamma, Vdot=Vdot)
    np.testing.assert_allclose(exact, expected, atol=1e-9 * np.max(np.abs(expected)) + 1e-12)
    assert dissipation_margin(t, V, y, w, gamma, Vdot=Vdot) <= 1e-10

    # Finite-difference V' agrees with the exact one to O(h^2).
    fd = dissipation_rate(t, V, y, w, gamma)
    np.testing.assert_allclose(fd, exact, atol=1e-4)
    assert dissipation_margin(t, V, y, w, gamma) <= 1e-4

    # Integrated: int |y|^2 <= g^2 int |w|^2 + V(0) - V(T).
    assert signal_energy(t, y) <= gamma**2 * signal_energy(t, w) + V[0] - V[-1] + 1e-6


def test_dissipation_margin_detects_violation_below_the_gain():
    # y = 2 w, V = 0: the margin is (4 - gamma^2) max |w|^2.
    t = np.linspace(0.0, 1.0, 11)
    w = np.vstack([np.linspace(0.0, 1.0, 11), np.zeros(11)])
    margin = dissipation_margin(t, np.zeros(11), 2 * w, w, 1.5)
    assert margin == pytest.approx(4.0 - 2.25)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: l2_gain([0.0, 1.0, 1.0], [1, 1, 1], [1, 1, 1]), "strictly increasing"),
        (lambda: l2_gain([0.0], [1.0], [1.0]), "at least 2 points"),
        (lambda: l2_gain([0.0, 1.0, 2.0], np.ones((3, 2)), np.ones(3)), "transpose"),
        (lambda: l2_gain([0.0, 1.0, 2.0], np.zeros(3), np.ones(3)), "positive energy"),
        (lambda: l2_gain([0.0, 1.0, 2.0], [1.0, np.nan, 1.0], np.ones(3)), "finite"),
        (lambda: dissipation_margin([0, 1, 2], np.zeros(3), np.ones(3), np.ones(3), -1.0),
         "gamma must be a positive"),
        (lambda: dissipation_margin([0, 1, 2], np.zeros((2, 3)), np.ones(3), np.ones(3), 1.0),
         "scalar storage"),
        (lambda: dissipation_margin([0, 1, 2], np.zeros(3), np.ones(3), np.ones(3), 1.0,
                                    Vdot=np.zeros(4)), "Vdot must have 3 samples"),
    ],
)
def test_bad_input_is_rejected(call, match):
    with pytest.raises(ValueError, match=match):
        call()
