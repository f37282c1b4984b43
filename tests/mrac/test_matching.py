"""Nominal output-tracking gains (Tao & Burkholder (2011), eqs. (56)-(57))."""

from __future__ import annotations

import control
import numpy as np
import pytest

from adaptctl.analysis import interactor
from adaptctl.mrac import matching_closed_loop, output_tracking_gains, unstable_zeros
from adaptctl.plants import aircraft_lateral


def transfer_value(sys, s):
    return np.asarray(sys.C) @ np.linalg.solve(s * np.eye(sys.nstates) - sys.A, sys.B)


def random_minimum_phase_plant(seed: int) -> control.StateSpace:
    rng = np.random.default_rng(seed)
    while True:
        n, M = 5, 2
        A = rng.standard_normal((n, n)) / 2 - np.eye(n)
        B = rng.standard_normal((n, M))
        C = rng.standard_normal((M, n))
        if rng.random() < 0.5:  # give row 1 relative degree 2
            C[1] = rng.standard_normal(n - M) @ np.linalg.svd(B.T)[2][M:]
        P = control.ss(A, B, C, 0)
        if np.all(np.real(P.zeros()) < -0.05) and np.linalg.cond(P(1j)) < 1e4:
            return P


@pytest.mark.parametrize(
    "plant,a",
    [
        (aircraft_lateral(), 1.0),
        (aircraft_lateral(), [0.5, 0.8]),
        (random_minimum_phase_plant(0), 1.0),
        (random_minimum_phase_plant(1), 2.0),
        (random_minimum_phase_plant(7), [1.0, 3.0]),
    ],
)
def test_closed_loop_matches_reference_model(plant, a):
    xi = interactor(plant, a=a)
    K1, K2 = output_tracking_gains(plant, xi)
    assert K1.shape == (plant.nstates, plant.ninputs) and K2.shape == (2, 2)
    np.testing.assert_allclose(K2, np.linalg.inv(xi.Kp))
    loop = matching_closed_loop(plant, K1, K2)
    Wm = xi.reference_model()
    for w in (0.0, 0.05, 0.3, 1.0, 5.0):
        np.testing.assert_allclose(
            transfer_value(loop, 1j * w), transfer_value(Wm, 1j * w), atol=1e-8
        )
    # internal stability: closed-loop poles are the d_i roots and the (stable) plant zeros
    assert np.all(np.real(np.linalg.eigvals(loop.A)) < 0)
    # a step simulation of the loop matches the reference model's step response
    t = np.linspace(0, 15, 301)
    r = np.vstack([0.1 * np.ones_like(t), -0.05 * (t > 3)])
    y = control.forced_response(loop, t, r).outputs
    ym = control.forced_response(Wm, t, r).outputs
    np.testing.assert_allclose(y, ym, atol=1e-6)


def test_psi_identity_along_trajectory():
    # xi_m(D)[y] = Psi x + K_p u with xi_m diagonal (s+1)^2 on the aircraft:
    # y'' + 2 y' + y = Psi x + K_p u, with y' = C A x, y'' = C A^2 x + C A B u
    P = aircraft_lateral()
    xi = interactor(P)
    rng = np.random.default_rng(0)
    A, B, C = P.A, P.B, P.C
    for _ in range(5):
        x, u = rng.standard_normal(5), rng.standard_normal(2)
        lhs = C @ A @ A @ x + C @ A @ B @ u + 2 * C @ A @ x + C @ x
        np.testing.assert_allclose(lhs, xi.psi(P) @ x + xi.Kp @ u, atol=1e-12)


def test_discrete_matching():
    P = aircraft_lateral(dt=0.1)
    xi = interactor(P, a=-0.6)  # d_i(z) = z - 0.6
    K1, K2 = output_tracking_gains(P, xi)
    loop = matching_closed_loop(P, K1, K2)
    Wm = xi.reference_model()
    for w in (0.01, 0.5, 2.0):
        z = np.exp(1j * w * 0.1)
        np.testing.assert_allclose(transfer_value(loop, z), transfer_value(Wm, z), atol=1e-8)
    assert np.all(np.abs(np.linalg.eigvals(loop.A)) < 1)
    np.testing.assert_allclose(transfer_value(Wm, 2.0), np.eye(2) / (2.0 - 0.6), atol=1e-12)


def test_nonminimum_phase_plant_is_refused_with_zeros_named():
    P = aircraft_lateral(outputs=("p", "r"))
    assert unstable_zeros(P).size == 2
    with pytest.raises(ValueError, match=r"not minimum phase: transmission zeros \[0j, 0j\]"):
        output_tracking_gains(P)
    K1, K2 = output_tracking_gains(P, allow_nonminimum_phase=True)
    loop = matching_closed_loop(P, K1, K2)
    # the zeros at 0 became closed-loop poles: not asymptotically stable
    assert np.max(np.real(np.linalg.eigvals(loop.A))) > -1e-6


def test_interactor_size_mismatch():
    with pytest.raises(ValueError, match="interactor has 1 rows"):
        scalar = control.ss([[-1.0]], [[1.0]], [[1.0]], 0)
        output_tracking_gains(aircraft_lateral(), interactor(scalar))
