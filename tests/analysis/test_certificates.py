"""Lyapunov and bounded-real certificates against scipy/python-control and simulations."""

from __future__ import annotations

import control
import cvxpy as cp
import numpy as np
import pytest
import scipy.linalg as sl
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.certificates import hinf_bound, lyapunov_certificate, lyapunov_residual
from adaptctl.analysis.errors import CertificateError
from adaptctl.analysis.gains import dissipation_margin, l2_gain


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


# --------------------------------------------------------------------------------------------
# Bounded-real lemma
# --------------------------------------------------------------------------------------------


def _random_stable_system(rng, n, m, p, discrete, with_d):
    """Stable system with random real-Jordan poles hidden by a random similarity."""
    blocks, k = [], 0
    while k < n:
        if n - k >= 2 and rng.random() < 0.5:
            if discrete:
                r, th = rng.uniform(0.2, 0.98), rng.uniform(0.05, 3.0)
                a, b = r * np.cos(th), r * np.sin(th)
            else:
                a, b = -rng.uniform(0.05, 5.0), rng.uniform(0.1, 10.0)
            blocks.append(np.array([[a, b], [-b, a]]))
            k += 2
        else:
            pole = rng.uniform(-0.95, 0.95) if discrete else -rng.uniform(0.05, 5.0)
            blocks.append(np.array([[pole]]))
            k += 1
    T = rng.standard_normal((n, n)) + 2 * np.eye(n)
    A = np.linalg.solve(T, sl.block_diag(*blocks) @ T)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if with_d else np.zeros((p, m))
    return control.ss(A, B, C, D, 0.1 if discrete else 0)


def _independent_lmi(sys, P, gamma):
    """The bounded-real LMI written out again (Boyd et al., LMIs in System and Control Theory)."""
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    m, p = B.shape[1], C.shape[0]
    if sys.isdtime():
        M = np.block([[A.T @ P @ A - P, A.T @ P @ B, C.T],
                      [B.T @ P @ A, B.T @ P @ B - gamma * np.eye(m), D.T],
                      [C, D, -gamma * np.eye(p)]])
    else:
        M = np.block([[A.T @ P + P @ A, P @ B, C.T],
                      [B.T @ P, -gamma * np.eye(m), D.T],
                      [C, D, -gamma * np.eye(p)]])
    return (M + M.T) / 2


def _check_against_linfnorm(sys, res, rtol=1e-5):
    norm, fpeak = control.linfnorm(sys)
    assert res.status == "optimal"
    assert res.solver == "CLARABEL"
    # the certified value brackets the norm from above, within rtol
    assert norm <= res.gamma <= norm * (1 + rtol)
    # the attained lower bound is a singular value at one frequency, so it cannot exceed the
    # norm beyond the accuracy of the two evaluations (linfnorm's bisection stops near 1e-9
    # relative on stiff discrete systems such as A with entries ~100 at dt = 0.1)
    assert res.gamma_lower <= norm * (1 + 1e-8)
    if res.gamma_sdp is not None:
        assert res.gamma_sdp == pytest.approx(norm, rel=1e-5)
    assert res.sdp_status in {"optimal", "optimal_inaccurate", "solver_error"}
    # the witness: P > 0 and the LMI strictly negative at gamma
    assert np.allclose(res.P, res.P.T)
    assert np.min(np.linalg.eigvalsh(res.P)) > 0
    assert np.max(np.linalg.eigvalsh(_independent_lmi(sys, res.P, res.gamma))) < 0
    # the attained lower bound is a singular value of G on the boundary at omega_peak
    if np.isinf(res.omega_peak):  # continuous peak at infinite frequency: the feedthrough
        value = sys.D
    else:
        z = np.exp(1j * res.omega_peak * sys.dt) if sys.isdtime() else 1j * res.omega_peak
        value = np.atleast_2d(sys(z))
    sigma = np.linalg.svd(value, compute_uv=False)[0]
    assert sigma == pytest.approx(res.gamma_lower, rel=1e-8)   # round-off of two evaluations
    return norm, fpeak


@given(
    n=st.integers(1, 10),
    m=st.integers(1, 3),
    p=st.integers(1, 3),
    discrete=st.booleans(),
    with_d=st.booleans(),
    seed=st.integers(0, 2**31 - 1),
)
@settings(max_examples=40, deadline=None)
def test_hinf_bound_agrees_with_linfnorm_on_random_stable_systems(n, m, p, discrete, with_d,
                                                                    seed):
    sys = _random_stable_system(np.random.default_rng(seed), n, m, p, discrete, with_d)
    res = hinf_bound(sys)
    assert res.isdiscrete == discrete
    _check_against_linfnorm(sys, res)


def _lightly_damped(zeta, dt, repeated=False):
    """2x2 plant with resonances of damping ratio zeta (and 3 zeta) at 1, 3 and 1.7 rad/s."""
    g11 = control.tf([1.0, 0.5], [1.0, 2 * zeta, 1.0]) * control.tf([2.0], [1, 6 * zeta, 9.0])
    g22 = g11 if repeated else control.tf([1.0], [1.0, 2 * 1.7 * zeta, 1.7**2])
    G = control.ss(control.tf([[g11.num[0][0], [1.0]], [[0.3], g22.num[0][0]]],
                              [[g11.den[0][0], [1.0, 1.0]], [[1.0, 2.0], g22.den[0][0]]]))
    G = control.ss(G.A, G.B, G.C, np.array([[0.1, 0.0], [0.0, 0.0]]))
    return control.c2d(G, dt) if dt else G


@pytest.mark.slow
@given(
    n=st.integers(1, 10),
    m=st.integers(1, 3),
    p=st.integers(1, 3),
    discrete=st.booleans(),
    with_d=st.booleans(),
    seed=st.integers(0, 2**31 - 1),
)
@settings(max_examples=300, deadline=None)
def test_hinf_bound_agrees_with_linfnorm_on_many_random_systems(n, m, p, discrete, with_d, seed):
    sys = _random_stable_system(np.random.default_rng(seed), n, m, p, discrete, with_d)
    _check_against_linfnorm(sys, hinf_bound(sys))


@pytest.mark.parametrize(
    ("zeta", "dt", "repeated"),
    [(1e-2, 0, False), (1e-3, 0, False), (1e-4, 0, False), (1e-2, 0.01, False),
     (1e-3, 0.01, False), (1e-2, 0, True), (1e-3, 0, True), (1e-2, 0.01, True)],
)
def test_hinf_bound_on_lightly_damped_mimo_systems(zeta, dt, repeated):
    G = _lightly_damped(zeta, dt, repeated)
    res = hinf_bound(G)
    _, fpeak = _check_against_linfnorm(G, res)
    assert res.omega_peak == pytest.approx(fpeak, rel=1e-6)
    assert res.witness in {"sdp", "riccati"}
    assert res.form == ("discrete" if dt else "continuous") or res.form == "cayley"


def test_cayley_form_witness_certifies_the_discrete_lmi(monkeypatch):
    """When the discrete LMI yields no witness, the bilinear image's P is verified on it."""
    import adaptctl.analysis.certificates.hinf as certificates

    original = certificates._certify

    def discrete_form_fails(solve_data, check_data, solve_discrete, *args):
        if solve_discrete:
            return "discrete form disabled for the test"
        return original(solve_data, check_data, solve_discrete, *args)

    monkeypatch.setattr(certificates, "_certify", discrete_form_fails)
    sys = _random_stable_system(np.random.default_rng(8), 5, 2, 2, discrete=True, with_d=True)
    res = hinf_bound(sys)
    assert res.form == "cayley"
    _check_against_linfnorm(sys, res)


def test_hinf_bound_frequency_units_of_sampled_systems():
    # resonance at z = exp(j theta): omega_peak is theta / dt in rad/s, theta for dt=True
    theta, r = 0.8, 0.97
    A = r * np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    for dt, factor in [(0.5, 1 / 0.5), (True, 1.0)]:
        sys = control.ss(A, [[1.0], [0.0]], [[1.0, 0.0]], 0, dt=dt)
        res = hinf_bound(sys)
        norm, fpeak = control.linfnorm(sys)
        assert norm <= res.gamma <= norm * (1 + 1e-5)
        assert res.omega_peak == pytest.approx(fpeak, rel=1e-6)
        assert abs(res.omega_peak / factor - theta) < 0.05


def test_hinf_storage_certifies_dissipation_along_a_simulation():
    """gamma x'Px is a storage function: V' + |y|^2 - gamma^2 |w|^2 <= 0 pointwise."""
    rng = np.random.default_rng(5)
    sys = _random_stable_system(rng, 4, 2, 2, discrete=False, with_d=True)
    res = hinf_bound(sys)
    t = np.linspace(0.0, 10.0, 2001)
    w = np.vstack([np.sin(2 * t), np.sign(np.sin(0.5 * t))])
    resp = control.forced_response(sys, t, w, rng.standard_normal(4), return_x=True)
    x, y = resp.states, resp.outputs
    P = res.gamma * res.P
    V = np.einsum("it,ij,jt->t", x, P, x)
    Vdot = 2 * np.einsum("it,ij,jt->t", x, P, sys.A @ x + sys.B @ w)
    assert dissipation_margin(t, V, y, w, res.gamma, Vdot=Vdot) < 0
    # and the energy estimate follows (zero initial state not needed: V(0) enters)
    assert l2_gain(t, w, y) ** 2 * np.trapezoid(np.sum(w**2, 0), t) <= (
        res.gamma**2 * np.trapezoid(np.sum(w**2, 0), t) + V[0]
    )


def test_hinf_bound_accepts_transfer_functions_and_gives_the_doc_value():
    res = hinf_bound(control.tf([1.0], [1.0, 0.2, 1.0]))
    # |1/(s^2 + 0.2 s + 1)| peaks at 1 / (2 zeta sqrt(1 - zeta^2)), zeta = 0.1
    assert res.gamma == pytest.approx(1 / (0.2 * np.sqrt(1 - 0.01)), rel=1e-6)
    assert res.relative_gap <= 1e-5


@pytest.mark.parametrize(
    ("sys", "match"),
    [
        (control.ss(control.tf([1.0], [1.0, -1.0])), "not Hurwitz"),
        (control.ss(control.tf([1.0], [1.0, 0.0])), "not Hurwitz"),
        (control.ss(control.tf([1.0], [1.0, 0.0, 1.0])), "not Hurwitz"),
        (control.ss([[1.2]], [[1.0]], [[1.0]], 0, dt=0.1), "not Schur"),
    ],
)
def test_hinf_bound_refuses_unstable_systems(sys, match):
    # linfnorm alone would return a finite number for the first one (|1/(jw - 1)| <= 1)
    with pytest.raises(CertificateError, match=match):
        hinf_bound(sys)


def test_hinf_bound_refuses_non_optimal_solver_status(monkeypatch):
    original = cp.Problem.solve

    def inaccurate(self, *args, **kwargs):
        value = original(self, *args, **kwargs)
        self._status = cp.OPTIMAL_INACCURATE
        return value

    monkeypatch.setattr(cp.Problem, "solve", inaccurate)
    with pytest.raises(CertificateError, match="status 'optimal_inaccurate'"):
        hinf_bound(control.ss([[-1.0]], [[1.0]], [[1.0]], 0))
    with pytest.raises(CertificateError, match="status 'optimal_inaccurate'"):
        lyapunov_certificate(np.array([[-1.0]]))


def test_hinf_bound_rejects_malformed_input():
    with pytest.raises(ValueError, match="no states"):
        hinf_bound(control.ss([], [], [], [[1.0]]))
    with pytest.raises(ValueError, match="StateSpace"):
        hinf_bound(np.eye(2))
    with pytest.raises(ValueError, match="not installed"):
        hinf_bound(control.ss([[-1.0]], [[1.0]], [[1.0]], 0), solver="NO_SUCH_SOLVER")
