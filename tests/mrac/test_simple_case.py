"""Simple case G = W_m K_p (Tao & Burkholder (2011), eqs. (28)-(53))."""

import control
import numpy as np
import pytest

from adaptctl.analysis import interactor
from adaptctl.blocks import adaptive_deadzone_inverse, deadzone
from adaptctl.mrac import closed_loop, simulate_loop
from adaptctl.mrac.simple_case import simple_case_controller, simple_case_plant


@pytest.fixture(scope="module")
def xi():
    return interactor(control.tf([[[1], [0]], [[0], [1]]], [[[1, 1], [1]], [[1], [1, 1]]]))


def _run(xi, Kp, kind, signs, t_final=100.0, **kw):
    G = simple_case_plant(xi, Kp)
    # asymmetric unknown slopes, break points at 0 (d_N = 0 with the break-point estimates
    # held at 0 by the box): the theory then gives e -> 0
    ctrl = simple_case_controller(xi, signs, kind=kind, common_filter=[1, 5],
                                  theta_n_bounds=([0.1, 0.0, 0.1, 0.0], [5.0, 0.0, 5.0, 0.0]), **kw)
    loop = closed_loop(G, ctrl, xi.reference_model(),
                       nonlinearity=deadzone([1.2, 0.8], [0.9, 1.1], 0.0, 0.0),
                       inverse=adaptive_deadzone_inverse(2))
    T = np.arange(0, t_final + 1e-9, 0.05)
    r = np.vstack([np.sin(0.7 * T) + 0.5 * np.sin(1.3 * T), np.cos(0.5 * T) + 0.5 * np.sin(T)])
    resp = simulate_loop(loop, T, r, step=0.01)
    e = resp.outputs[[loop.output_labels.index("e[0]"), loop.output_labels.index("e[1]")]]
    n = T.size // 10
    return np.sqrt(np.mean(e[:, :n] ** 2)), np.sqrt(np.mean(e[:, -n:] ** 2)), resp


@pytest.mark.slow
def test_sds_case_non_diagonal_kp_tracking_error_vanishes(xi):
    # 100 s of simulation; the default suite checks laws (43)-(47) pointwise instead
    Kp = np.array([[2.0, 1.0], [1.0, 3.0]])        # = S D_s with S = Kp > 0, D_s = I
    first, last, resp = _run(xi, Kp, "SDs", [1, 1], gamma_theta=20.0, gamma_P=5.0)
    assert first > 0.1
    assert last < 0.05 * first


@pytest.mark.slow
def test_sds_case_negative_sign(xi):
    Kp = np.array([[2.0, -1.0], [1.0, -3.0]])      # S D_s with D_s = diag(1, -1)
    first, last, _ = _run(xi, Kp, "SDs", [1, -1], t_final=150.0, gamma_theta=20.0,
                          gamma_P=5.0)
    assert last < 0.1 * first


@pytest.mark.slow
def test_diagonal_case_tracking_error_vanishes(xi):
    first, last, _ = _run(xi, np.diag([1.5, -0.7]), "diagonal", [1, -1], t_final=150.0,
                          gamma_theta=20.0,
                          gamma_d=5.0)
    assert first > 0.02
    assert last < 0.03 * first


def test_bad_inputs(xi):
    with pytest.raises(ValueError, match="kind"):
        simple_case_controller(xi, [1, 1], kind="LDU")
    with pytest.raises(ValueError, match="signs of d"):
        simple_case_controller(xi, None)
    with pytest.raises(ValueError, match="theta3_0"):
        simple_case_controller(xi, [1, 1], theta3_0=np.eye(3))


def _sds_loop(xi, Kp, **kw):
    G = simple_case_plant(xi, Kp)
    ctrl = simple_case_controller(xi, [1, 1], kind="SDs", common_filter=[1, 5],
                                  theta_n_bounds=([0.1, 0.0, 0.1, 0.0], [5.0, 0.0, 5.0, 0.0]),
                                  **kw)
    loop = closed_loop(G, ctrl, xi.reference_model(),
                       nonlinearity=deadzone([1.2, 0.8], [0.9, 1.1], 0.0, 0.0),
                       inverse=adaptive_deadzone_inverse(2))
    return ctrl, loop


def test_sds_law_is_43_to_45_pointwise(xi):
    """Theta_i' = -gamma_i d_si eps_i zeta_i / m^2, K^_p' = -gamma eps chi^T / m^2, eps = ebar +
    K^_p chi, m^2 = 1 + sum zeta^T zeta + sum chi^2, at random points (inside the box)."""
    ctrl = simple_case_controller(xi, [1, -1], kind="SDs", gammas=[2.0, 0.5],
                                  gamma_theta=[3.0, 7.0], gamma_P=4.0, kp0=[[1.0, 0.3],
                                                                           [-0.2, 2.0]])
    law = ctrl.law
    assert [s for s in ctrl.state_labels if s.startswith("Kp[")] == [
        "Kp[0,0]", "Kp[0,1]", "Kp[1,0]", "Kp[1,1]"]
    np.testing.assert_array_equal(ctrl.x0[law.n_theta:law.n_est], [1.0, 0.3, -0.2, 2.0])
    rng = np.random.default_rng(5)
    Ds = np.array([2.0, -0.5])
    gam = np.concatenate([np.full(q, g) for q, g in zip(law.s.sizes, (3.0, 7.0), strict=True)])
    for _ in range(5):
        x = rng.standard_normal(law.nstates)
        x[:law.n_theta] = np.clip(np.abs(x[:law.n_theta]) + 0.2, law.tbox.lower,
                                  law.tbox.upper)
        u = rng.standard_normal(len(law.inputs))
        sig = law.signals(x, u)
        K = x[law.n_theta:law.n_est].reshape(2, 2)
        eps = sig["ebar"] + K @ sig["chi"]
        m2 = 1 + sig["zeta"] @ sig["zeta"] + sig["chi"] @ sig["chi"]
        np.testing.assert_allclose(sig["eps"], eps, rtol=1e-12, atol=1e-14)
        dx = law.updfcn(0.0, x, u)
        want_theta = -gam * Ds[law.plan.row_of] * eps[law.plan.row_of] * sig["zeta"] / m2
        free = ~(((x[:law.n_theta] <= law.tbox.lower) & (want_theta < 0))
                 | ((x[:law.n_theta] >= law.tbox.upper) & (want_theta > 0)))
        np.testing.assert_allclose(dx[:law.n_theta], np.where(free, want_theta, 0.0),
                                   rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(dx[law.n_theta:law.n_est],
                                   (-4.0 * np.outer(eps, sig["chi"]) / m2).ravel(),
                                   rtol=1e-12, atol=1e-15)


def test_sds_lyapunov_47_pointwise_and_along_the_trajectory(xi):
    """V of (46) along a loop with d_N = 0: V' = -2 eps^T S^-1 eps / m^2 (47), V decreasing,
    and K^_p moves from its initial estimate (no invariant trap)."""
    Kp = np.array([[2.0, 1.0], [1.0, 3.0]])          # S = Kp, D_s = I
    ctrl, loop = _sds_loop(xi, Kp, gamma_theta=5.0, gamma_P=3.0)
    law = ctrl.law
    T = np.linspace(0, 2.5, 26)
    r = np.vstack([np.sin(1.7 * T) + 0.5, np.cos(1.5 * T)])
    resp = simulate_loop(loop, T, r, rtol=1e-9, atol=1e-11)
    off = sum(s.nstates for s in loop.syslist[:loop.syslist.index(ctrl)])
    xs = resp.states[off:off + ctrl.nstates]
    th_n = [[1.2, 0.0, 0.9, 0.0], [0.8, 0.0, 1.1, 0.0]]     # the actuator of _sds_loop
    th_true = np.concatenate([np.concatenate([th_n[i], np.linalg.inv(Kp)[i]])
                              for i in range(2)])
    truth = law.s.split(th_true)
    V = law.lyapunov(xs, truth, Kp, np.ones(2))
    assert V[-1] < 0.9 * V[0] and np.diff(V).max() <= 1e-7 * V[0]
    assert np.abs(xs[law.n_theta:law.n_est, -1] - np.eye(2).ravel()).max() > 1e-3
    start = sum(s.ninputs for s in loop.syslist[:loop.syslist.index(ctrl)])
    S_inv = np.linalg.inv(Kp)
    gam = law.gT_cat
    for k in range(5, T.size, 5):
        X = resp.states[:, k]
        uext = np.concatenate([r[:, k], [0.0, 0.0]])
        dX = loop._rhs(T[k], X, uext)
        ulist, _ = loop._compute_static_io(T[k], X, uext)
        sig = law.signals(X[off:off + ctrl.nstates], ulist[start:start + ctrl.ninputs])
        x, dx = X[off:off + ctrl.nstates], dX[off:off + ctrl.nstates]
        tt = x[:law.n_theta] - th_true
        Kt = x[law.n_theta:law.n_est].reshape(2, 2) - Kp
        Vdot = 2 * np.sum(tt * dx[:law.n_theta] / gam) \
            + 2 * np.trace(Kt.T @ S_inv @ dx[law.n_theta:law.n_est].reshape(2, 2)) / 3.0
        want = -2 * sig["eps"] @ S_inv @ sig["eps"] / sig["m2"]
        assert Vdot == pytest.approx(want, rel=1e-6, abs=1e-9)
