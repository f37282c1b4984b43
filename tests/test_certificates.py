"""Lyapunov and bounded-real certificates against scipy/python-control and simulations."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg as sl
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.certificates import (
    CertificateError,
    lyapunov_certificate,
    lyapunov_residual,
)


def _stable_matrix(rng: np.random.Generator, n: int, discrete: bool) -> np.ndarray:
    M = rng.standard_normal((n, n))
    if discrete:
        rho = max(np.abs(np.linalg.eigvals(M)))
        return M * rng.uniform(0.3, 0.95) / rho
    shift = max(np.linalg.eigvals(M).real) + rng.uniform(0.1, 2.0)
    return M - shift * np.eye(n)


def _pd_matrix(rng: np.random.Generator, n: int) -> np.ndarray:
    L = rng.standard_normal((n, n))
    return L @ L.T + 0.1 * np.eye(n)


@given(
    n=st.integers(1, 8),
    discrete=st.booleans(),
    seed=st.integers(0, 2**31 - 1),
)
@settings(max_examples=30, deadline=None)
def test_lyapunov_certificate_matches_scipy(n, discrete, seed):
    rng = np.random.default_rng(seed)
    A = _stable_matrix(rng, n, discrete)
    Q = _pd_matrix(rng, n)
    cert = lyapunov_certificate(A, Q, dt=0.1 if discrete else None)
    # Independent reference (scipy's solvers take the transposed convention).
    ref = (
        sl.solve_discrete_lyapunov(A.T, Q) if discrete else sl.solve_continuous_lyapunov(A.T, -Q)
    )
    assert cert.status == "optimal"
    assert cert.isdiscrete == discrete
    assert cert.residual <= 1e-6
    assert np.allclose(cert.P, cert.P.T)
    assert np.min(np.linalg.eigvalsh(cert.P)) == pytest.approx(cert.min_eig)
    assert cert.min_eig > 0
    scale = np.linalg.norm(ref)
    assert np.linalg.norm(cert.P - ref) <= 1e-5 * scale
    assert np.linalg.norm(cert.reference - ref) <= 1e-9 * scale
    assert cert.discrepancy <= 1e-5
    assert lyapunov_residual(A, ref, Q, dt=discrete) <= 1e-9


def test_lyapunov_function_decreases_along_trajectories():
    rng = np.random.default_rng(11)
    A = _stable_matrix(rng, 4, discrete=False)
    Q = _pd_matrix(rng, 4)
    cert = lyapunov_certificate(A, Q)
    sys = control.ss(A, np.zeros((4, 1)), np.eye(4), 0)
    t = np.linspace(0, 5, 2001)
    x = control.initial_response(sys, t, rng.standard_normal(4)).outputs
    V = cert.value(x)
    Vdot_fd = np.gradient(V, t, edge_order=2)
    Vdot = -np.einsum("it,ij,jt->t", x, Q, x)  # d/dt x'Px = x'(A'P + PA)x = -x'Qx
    np.testing.assert_allclose(Vdot_fd, Vdot, atol=2e-4 * np.max(np.abs(Vdot)))
    assert np.all(np.diff(V) < 0)

    # Discrete: V(x[k+1]) - V(x[k]) = -x[k]'Q x[k] exactly.
    Ad = _stable_matrix(rng, 3, discrete=True)
    dcert = lyapunov_certificate(control.ss(Ad, np.zeros((3, 1)), np.eye(3), 0, dt=0.5), np.eye(3))
    assert dcert.isdiscrete and dcert.dt == 0.5
    xs = [rng.standard_normal(3)]
    for _ in range(10):
        xs.append(Ad @ xs[-1])
    X = np.array(xs).T
    np.testing.assert_allclose(np.diff(dcert.value(X)), -np.sum(X[:, :-1] ** 2, axis=0),
                               atol=1e-6 * np.max(dcert.value(X)))


def test_singular_q_needs_observability():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    C = np.array([[1.0, 0.0]])
    cert = lyapunov_certificate(A, C.T @ C)  # (A, C) observable: P > 0
    assert cert.min_eig > 0
    A_unobs = np.diag([-1.0, -2.0])
    with pytest.raises(CertificateError, match="not positive definite"):
        lyapunov_certificate(A_unobs, np.diag([1.0, 0.0]))


@pytest.mark.parametrize(
    ("A", "Q", "dt", "error", "match"),
    [
        (np.array([[0.0, 1.0], [0.0, -1.0]]), None, None, CertificateError, "not Hurwitz"),
        (np.array([[1.0, 0.0], [0.0, -1.0]]), None, None, CertificateError, "not Hurwitz"),
        (np.diag([0.5, -1.0]), None, 0.1, CertificateError, "not Schur"),
        (np.diag([-1.0, -2.0]), np.diag([1.0, -1.0]), None, ValueError, "positive semidefinite"),
        (np.diag([-1.0, -2.0]), np.array([[1.0, 1.0], [0.0, 1.0]]), None, ValueError,
         "symmetric"),
        (np.diag([-1.0, -2.0]), np.eye(3), None, ValueError, "shape of A"),
        (np.ones((2, 3)), None, None, ValueError, "square"),
        (np.diag([-1.0, -2.0]), None, -1.0, ValueError, "dt must be"),
    ],
)
def test_lyapunov_rejects_bad_input(A, Q, dt, error, match):
    with pytest.raises(error, match=match):
        lyapunov_certificate(A, Q, dt=dt)
