"""Kalman filter block on the discretised 747 lateral dynamics."""

import control
import numpy as np
import pytest
import scipy.linalg

from adaptctl import blocks, plants

DT = 0.1
N = 600


@pytest.fixture(scope="module")
def noisy_run():
    G = plants.aircraft_lateral(dt=DT)
    A, B, C = G.A, G.B, G.C
    n = A.shape[0]
    Q = 1e-6 * np.eye(n)
    R = np.diag([1e-4, 2e-4])
    rng = np.random.default_rng(1)
    t = np.arange(N) * DT
    u = np.vstack([0.02 * np.sin(0.5 * t), 0.03 * np.sin(0.3 * t + 1.0)])
    x = np.zeros(n)
    xs, zs = [], []
    for k in range(N):
        xs.append(x)
        zs.append(C @ x + np.sqrt(np.diag(R)) * rng.standard_normal(2))
        x = A @ x + B @ u[:, k] + np.sqrt(np.diag(Q)) * rng.standard_normal(n)
    X, Z = np.array(xs).T, np.array(zs).T
    kf = blocks.kalman_filter(G, Q, R, x0=np.zeros(n), P0=np.eye(n))
    resp = control.input_output_response(kf, t, np.vstack([u, Z]), X0=kf.x0,
                                         return_x=True)
    return dict(G=G, Q=Q, R=R, t=t, u=u, X=X, Z=Z, kf=kf, resp=resp, n=n)


def test_covariance_converges_to_dare_solution(noisy_run):
    G, Q, R, n = noisy_run["G"], noisy_run["Q"], noisy_run["R"], noisy_run["n"]
    P_dare = scipy.linalg.solve_discrete_are(G.A.T, G.C.T, Q, R)
    states = noisy_run["resp"].states
    P_end = states[n:, -1].reshape(n, n, order="F")
    np.testing.assert_allclose(P_end, P_dare, rtol=1e-8, atol=1e-12 * np.max(P_dare))
    P_start = states[n:, 1].reshape(n, n, order="F")
    assert np.max(np.abs(P_start - P_dare)) > 1e3 * np.max(np.abs(P_end - P_dare))


def test_estimate_error_is_below_measurement_noise(noisy_run):
    X, Z, G = noisy_run["X"], noisy_run["Z"], noisy_run["G"]
    xhat = noisy_run["resp"].outputs
    skip = 100  # after the initial transient
    meas_rms = np.sqrt(np.mean((Z - G.C @ X)[:, skip:] ** 2, axis=1))
    est_rms = np.sqrt(np.mean((G.C @ (xhat - X))[:, skip:] ** 2, axis=1))
    assert np.all(est_rms < 0.5 * meas_rms)


def test_matches_independent_kalman_recursion(noisy_run):
    G, Q, R, n = noisy_run["G"], noisy_run["Q"], noisy_run["R"], noisy_run["n"]
    A, B, C = G.A, G.B, G.C
    u, Z = noisy_run["u"], noisy_run["Z"]
    x, P = np.zeros(n), np.eye(n)
    ref = []
    for k in range(N):
        K = np.linalg.solve(C @ P @ C.T + R, C @ P).T
        x = x + K @ (Z[:, k] - C @ x)
        P = (np.eye(n) - K @ C) @ P
        ref.append(x)
        x = A @ x + B @ u[:, k]
        P = A @ P @ A.T + Q
    np.testing.assert_allclose(noisy_run["resp"].outputs, np.array(ref).T, atol=1e-10)


def test_composes_with_plant_by_signal_name():
    G = plants.aircraft_lateral(dt=DT, name="aircraft")
    kf = blocks.kalman_filter(G, 1e-6, 1e-4, name="kf")
    loop = control.interconnect([G, kf], inplist=["delta_r", "delta_a"],
                                outlist=[f"kf.xhat[{i}]" for i in range(5)] + ["aircraft.phi"])
    assert loop.ninputs == 2 and loop.nstates == 5 + 5 + 25
    t = np.arange(400) * DT
    u = np.vstack([0.01 * np.ones_like(t), 0.02 * np.sin(0.4 * t)])
    x0_plant = np.array([0.5, 0.01, -0.01, 0.05, 0.02])
    X0 = np.concatenate([x0_plant, kf.x0])
    resp = control.input_output_response(loop, t, u, X0=X0, return_x=True)
    err = resp.outputs[:5] - resp.states[:5]
    assert np.max(np.abs(err[:, -50:])) < 1e-2 * np.max(np.abs(err[:, :5]))


def test_bad_arguments_raise():
    G = plants.aircraft_lateral(dt=DT)
    with pytest.raises(ValueError, match="discrete time"):
        blocks.kalman_filter(plants.aircraft_lateral(), 1.0, 1.0)
    with pytest.raises(ValueError, match="Q must be a 5x5"):
        blocks.kalman_filter(G, np.eye(3), 1.0)
    with pytest.raises(ValueError, match="R must be positive definite"):
        blocks.kalman_filter(G, 1.0, np.diag([1.0, 0.0]))
    with pytest.raises(ValueError, match="Q must be symmetric"):
        blocks.kalman_filter(G, np.triu(np.ones((5, 5))), 1.0)
    with pytest.raises(ValueError, match="x0 must have 5"):
        blocks.kalman_filter(G, 1.0, 1.0, x0=[0.0, 1.0])


def test_feedthrough_is_removed_from_the_measurement():
    G = control.ss([[0.9, 0.1], [0.0, 0.8]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.5]], dt=0.2)
    Q, R = np.diag([1e-3, 2e-3]), np.array([[1e-2]])
    kf = blocks.kalman_filter(G, Q, R, x0=[0.1, -0.1], P0=0.5 * np.eye(2))
    rng = np.random.default_rng(3)
    t = np.arange(50) * 0.2
    u = rng.normal(size=t.size)
    z = rng.normal(size=t.size)
    resp = control.input_output_response(kf, t, np.vstack([u, z]), X0=kf.x0)
    A, B, C, D = G.A, G.B, G.C, G.D
    x, P = np.array([0.1, -0.1]), 0.5 * np.eye(2)
    for k in range(t.size):
        S = C @ P @ C.T + R
        K = P @ C.T @ np.linalg.inv(S)
        x = x + K @ (z[k] - C @ x - D @ [u[k]])
        P = P - K @ C @ P
        np.testing.assert_allclose(resp.outputs[:, k], x, atol=1e-12)
        x = A @ x + B @ [u[k]]
        P = A @ P @ A.T + Q
