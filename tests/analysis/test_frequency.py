"""Frequency and gain analysis against hand results and python-control."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.frequency import (
    linearize_loop,
    loop_margins,
    loop_transfer,
    plot_singular_values,
    singular_values,
    state_feedback_loop,
)


def _diag(*entries):
    """Diagonal MIMO StateSpace from SISO transfer functions."""
    return control.append(*[control.ss(e) for e in entries])


def _random_stable(rng, n, m, p, dt=0):
    A = rng.standard_normal((n, n))
    A -= (max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    sys = control.ss(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)),
                     rng.standard_normal((p, m)))
    return control.c2d(sys, dt) if dt else sys


@given(
    n=st.integers(1, 6), m=st.integers(1, 3), p=st.integers(1, 3), discrete=st.booleans(),
    seed=st.integers(0, 2**31 - 1),
)
@settings(max_examples=20, deadline=None)
def test_singular_values_match_svd_of_the_frequency_response(n, m, p, discrete, seed):
    dt = 0.1 if discrete else 0
    sys = _random_stable(np.random.default_rng(seed), n, m, p, dt)
    omega = np.linspace(0.01, 10.0 if not discrete else np.pi / dt, 37)
    sv = singular_values(sys, omega)
    assert sv.sigma.shape == (min(m, p), omega.size)
    assert np.all(np.diff(sv.sigma, axis=0) <= 1e-12)
    for k, w in enumerate(omega):
        z = np.exp(1j * w * dt) if discrete else 1j * w
        G = sys.C @ np.linalg.solve(z * np.eye(n) - sys.A, sys.B) + sys.D
        np.testing.assert_allclose(sv.sigma[:, k], np.linalg.svd(G, compute_uv=False),
                                   rtol=1e-9, atol=1e-12)
    # grid peak never exceeds the H-infinity norm
    assert sv.peak <= control.linfnorm(sys)[0] * (1 + 1e-9)


def test_singular_values_of_a_diagonal_plant_are_the_sorted_gains():
    G = _diag(control.tf([2.0], [1.0, 1.0]), control.tf([1.0], [1.0, 2.0]))
    omega = np.logspace(-2, 2, 50)
    sv = singular_values(G, omega)
    np.testing.assert_allclose(sv.sigma[0], 2 / np.sqrt(omega**2 + 1), rtol=1e-10)
    np.testing.assert_allclose(sv.sigma[1], 1 / np.sqrt(omega**2 + 4), rtol=1e-10)
    assert sv.omega_peak == omega[0] and sv.peak == pytest.approx(2 / np.sqrt(1e-4 + 1))
    # default grid from python-control
    assert singular_values(G).omega.size > 10


def test_plot_singular_values_writes_a_png(tmp_path):
    G = _diag(control.tf([1.0], [1.0, 0.1, 1.0]), control.tf([1.0], [1.0, 2.0]))
    path = tmp_path / "sv.png"
    fig = plot_singular_values([G, G * 2], omega=np.logspace(-1, 1, 40), path=path,
                               labels=["G", "2G"], title="test")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(fig.axes[0].lines) == 2 * (2 + 1)  # two sigma curves and a peak marker each


def _hand_margins_diagonal(k1, k2):
    """k1 / (s (s + 1)) and k2 / (s + 1)^3: closed forms of crossover and margins."""
    wc1 = np.sqrt((-1 + np.sqrt(1 + 4 * k1**2)) / 2)       # w^2 (w^2 + 1) = k1^2
    pm1 = 90 - np.degrees(np.arctan(wc1))
    wc2 = np.sqrt(k2 ** (2 / 3) - 1)                          # (1 + w^2)^(3/2) = k2
    pm2 = 180 - 3 * np.degrees(np.arctan(wc2))
    gm2 = 8 / k2                                              # phase -180 at w = sqrt(3)
    return (np.inf, pm1, wc1), (gm2, pm2, wc2)


@pytest.mark.parametrize(("k1", "k2"), [(0.5, 2.0), (2.0, 4.0), (5.0, 1.5)])
def test_loop_margins_of_a_diagonal_loop_match_hand_results(k1, k2):
    L = _diag(control.tf([k1], [1.0, 1.0, 0.0]), control.tf([k2], [1.0, 3.0, 3.0, 1.0]))
    (gm1, pm1, wc1), (gm2, pm2, wc2) = _hand_margins_diagonal(k1, k2)
    m0, m1 = loop_margins(L)
    assert m0.gain_margin == np.inf
    assert m0.phase_margin == pytest.approx(pm1, rel=1e-6)
    assert m0.omega_phase_margin == pytest.approx(wc1, rel=1e-6)
    assert m1.gain_margin == pytest.approx(gm2, rel=1e-6)
    assert m1.omega_gain_margin == pytest.approx(np.sqrt(3), rel=1e-6)
    assert m1.phase_margin == pytest.approx(pm2, rel=1e-6)
    assert m1.omega_phase_margin == pytest.approx(wc2, rel=1e-6)
    assert m1.as_dict()["gain_margin_db"] == pytest.approx(20 * np.log10(gm2))


@pytest.mark.parametrize(
    "L",
    [
        control.tf([2.0], [1.0, 1.0, 0.0]),
        control.tf([4.0], [1.0, 3.0, 3.0, 1.0]),
        control.tf([1.0, 2.0], [1.0, 0.5, 3.0, 0.0]),
        control.tf([3.0, 1.0], [1.0, 4.0, 2.0, 1.0]),
        control.c2d(control.tf([2.0], [1.0, 1.0, 0.0]), 0.1),
    ],
)
def test_loop_margins_of_siso_loops_equal_python_control(L):
    (m,) = loop_margins(control.ss(L))
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(L)
    for ours, ref in [(m.gain_margin, gm), (m.phase_margin, pm), (m.stability_margin, sm),
                      (m.omega_phase_margin, wgc), (m.omega_stability_margin, wms)]:
        if np.isfinite(ref):
            assert ours == pytest.approx(ref, rel=1e-6)
        else:
            assert not np.isfinite(ours)


def test_stability_margin_is_the_distance_of_the_nyquist_curve_to_minus_one():
    # open-loop unstable loop whose closest approach to -1 is at w = 0, where
    # control.stability_margins reports no stability margin at all
    L = control.tf([1.03, 1.208, -0.118], [1.0, 1.029, -0.091, 0.176])
    assert control.stability_margins(L)[2] == np.inf
    (m,) = loop_margins(L)
    assert m.stability_margin == pytest.approx(1 - 0.118 / 0.176, rel=1e-12)
    assert m.omega_stability_margin == 0.0
    assert m.unstable_poles == 2
    assert len(m.gain_margins) == 2  # stable only for gains inside an interval
    # and in general the margin is the minimum of |1 + L| on a dense grid
    for L in [control.tf([2.0], [1.0, 1.0, 0.0]), control.tf([3.0, 1.0], [1.0, 4.0, 2.0, 1.0])]:
        (m,) = loop_margins(L)
        w = np.logspace(-3, 3, 20001)
        dense = np.min(np.abs(1 + L(1j * w)))
        assert m.stability_margin <= dense + 1e-12
        assert m.stability_margin == pytest.approx(dense, rel=1e-5)


def test_loop_at_a_time_margins_of_a_coupled_loop():
    """Channel i broken, channel j closed: check against the closed loop itself."""
    G = control.ss(control.tf([[[1.0], [0.5]], [[0.4], [2.0]]],
                              [[[1.0, 1.0], [1.0, 2.0]], [[1.0, 3.0], [1.0, 1.0, 0.0]]]))
    K = control.ss(control.tf([[[3.0, 1.0], [0.0]], [[0.0], [0.5]]],
                              [[[1.0, 0.0], [1.0]], [[1.0], [1.0, 1.0]]]))
    L = loop_transfer(G, K, at="input")
    margins = loop_margins(L)
    Lfun = lambda s: np.atleast_2d(L(s))  # noqa: E731
    for m in margins:
        i, j = m.channel, 1 - m.channel
        # the scalar loop by the explicit formula l_ii - l_ij (1 + l_jj)^-1 l_ji
        for w in [0.3, 1.0, 4.0]:
            Lw = Lfun(1j * w)
            expected = Lw[i, i] - Lw[i, j] * Lw[j, i] / (1 + Lw[j, j])
            assert complex(m.loop(1j * w)) == pytest.approx(expected, rel=1e-9)
        # at the phase-margin frequency, a phase lag of pm in channel i makes I + L E singular
        E = np.eye(2, dtype=complex)
        E[i, i] = np.exp(-1j * np.radians(m.phase_margin))
        det = np.linalg.det(np.eye(2) + Lfun(1j * m.omega_phase_margin) @ E)
        assert abs(det) < 1e-6
        # at the gain margin, scaling channel i puts a closed-loop pole on the imaginary axis
        if np.isfinite(m.gain_margin):
            scale = np.eye(2)
            scale[i, i] = m.gain_margin
            closed = control.feedback(L * control.ss([], [], [], scale), np.eye(2))
            assert np.max(np.real(closed.poles())) == pytest.approx(0.0, abs=1e-6)
    # the nominal loop is stable: both loops broken at the plant output agree on stability
    assert np.all(control.feedback(L, np.eye(2)).poles().real < 0)
    Lo = loop_transfer(G, K, at="output")
    np.testing.assert_allclose(Lfun(2j), np.atleast_2d(K(2j)) @ np.atleast_2d(G(2j)))
    np.testing.assert_allclose(np.atleast_2d(Lo(2j)), np.atleast_2d(G(2j)) @ np.atleast_2d(K(2j)))


def test_state_feedback_loop_return_difference():
    """det(I + L(s)) = det(sI - A - B K') / det(sI - A) for L = -K'(sI - A)^-1 B."""
    rng = np.random.default_rng(2)
    n, m = 4, 2
    plant = control.ss(rng.standard_normal((n, n)), rng.standard_normal((n, m)),
                       np.eye(n), 0, inputs=["a", "b"])
    K = rng.standard_normal((n, m))
    L = state_feedback_loop(plant, K)
    assert L.input_labels == ["a", "b"] and L.output_labels == ["a_return", "b_return"]
    for s in [0.3 + 1j, -0.2 + 2j, 1.5]:
        lhs = np.linalg.det(np.eye(m) + np.atleast_2d(L(s)))
        rhs = (np.linalg.det(s * np.eye(n) - plant.A - plant.B @ K.T)
               / np.linalg.det(s * np.eye(n) - plant.A))
        assert lhs == pytest.approx(rhs, rel=1e-9)
    with pytest.raises(ValueError, match=r"K must have shape \(4, 2\)"):
        state_feedback_loop(plant, K.T)


def _pendulum(b=0.5):
    return control.nlsys(
        lambda t, x, u, p: [x[1], -np.sin(x[0]) - b * x[1] + u[0]],
        lambda t, x, u, p: x[:1],
        inputs=["u"], outputs=["theta"], states=["theta", "omega"], name="pendulum",
    )


def _pendulum_loop(kp=3.0, b=0.5):
    plant = _pendulum(b)
    controller = control.ss([], [], [], [[kp, -kp]], inputs=["r", "theta"], outputs=["uc"],
                            name="P")
    feedback = [["pendulum.u", "P.uc"], ["P.theta", "pendulum.theta"]]
    closed = control.interconnect([plant, controller], connections=feedback,
                                  inplist=["P.r"], inputs=["r"], outlist=["pendulum.theta"],
                                  outputs=["theta"], name="closed")
    opened = control.interconnect([plant, controller],
                                  connections=[["P.theta", "pendulum.theta"]],
                                  inplist=["pendulum.u", "P.r"],
                                  inputs=["u", "r"], outlist=["P.uc"], outputs=["uc"],
                                  name="opened")
    return closed, opened


def test_linearised_closed_loop_feeds_the_margins():
    kp, b, r = 3.0, 0.5, 0.4
    closed, opened = _pendulum_loop(kp, b)
    lin, xeq, ueq = linearize_loop(closed, x0=[0.0, 0.0], u0=[r])
    th = xeq[0]
    assert np.sin(th) == pytest.approx(kp * (r - th), abs=1e-9)  # equilibrium
    np.testing.assert_allclose(lin.A, [[0.0, 1.0], [-np.cos(th) - kp, -b]], atol=1e-6)
    assert lin.input_labels == ["r"] and lin.output_labels == ["theta"]
    # the loop broken at the plant input, linearised at the same point:
    # L = kp / (s^2 + b s + cos(theta*))  (negative feedback: L = -d uc / d u)
    open_lin, _, _ = linearize_loop(opened, x0=xeq, u0=[np.sin(th), r],
                                    find_equilibrium=False)
    L = -open_lin[0, 0]
    hand = control.tf([kp], [1.0, b, np.cos(th)])
    (m,) = loop_margins(L)
    gm, pm, sm, _, wgc, _ = control.stability_margins(hand)
    assert m.phase_margin == pytest.approx(pm, rel=1e-5)
    assert m.omega_phase_margin == pytest.approx(wgc, rel=1e-5)
    assert m.stability_margin == pytest.approx(sm, rel=1e-5)
    # singular values of the linearised closed loop = |kp / (s^2 + b s + cos + kp)|
    sv = singular_values(lin, [0.5, 2.0])
    for k, w in enumerate([0.5, 2.0]):
        assert sv.sigma[0, k] == pytest.approx(abs(kp / ((1j * w) ** 2 + b * 1j * w
                                                         + np.cos(th) + kp)), rel=1e-6)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: loop_margins(control.ss(np.eye(2) * -1, np.ones((2, 1)), np.eye(2), 0)),
         "square"),
        (lambda: loop_margins(control.tf([1.0], [1.0, 1.0]), channels=[1]), "out of range"),
        (lambda: singular_values(control.tf([1.0], [1.0, 1.0]), [-1.0]), "omega"),
        (lambda: singular_values(control.c2d(control.tf([1.0], [1.0, 1.0]), 0.1), [100.0]),
         "Nyquist"),
        (lambda: singular_values(np.eye(2)), "StateSpace"),
        (lambda: loop_transfer(control.tf(1, [1, 1]), control.tf(1, 1), at="middle"),
         "'input' or 'output'"),
        (lambda: linearize_loop(_pendulum(), u0=[2.0]), "no equilibrium"),  # sin(theta) = 2
        (lambda: linearize_loop(_pendulum_loop()[0], x0=[0.0]), "x0 must have 2"),
        (lambda: plot_singular_values([]), "at least one"),
    ],
)
def test_bad_input_is_rejected(call, match):
    with pytest.raises(ValueError, match=match):
        call()
