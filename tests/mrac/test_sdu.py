"""SDU-based design (Tao & Burkholder (2011), eq. (94)): error model and Lyapunov function."""

from dataclasses import replace

import numpy as np
import pytest

from analysis import interactor
from blocks import adaptive_deadzone_inverse, deadzone
from mrac import closed_loop, sdu_adaptive_controller, sdu_parameters, simulate_loop
from plants import aircraft_lateral

MR, ML = np.array([0.8, 1.1]), np.array([1.2, 0.9])
GAMMAS = [0.1, 0.3]


@pytest.fixture(scope="module")
def setup():
    P = aircraft_lateral(outputs=("psi", "phi"))
    return P, interactor(P, a=0.5)


def _sim(P, xi, ctrl, b, T, r, **kw):
    loop = closed_loop(P, ctrl, xi.reference_model(),
                       nonlinearity=deadzone(MR, ML, list(b), [-x for x in b]),
                       inverse=adaptive_deadzone_inverse(2))
    resp = simulate_loop(loop, T, r, rtol=1e-10, atol=1e-12, **kw)
    off = sum(s.nstates for s in loop.syslist[:loop.syslist.index(ctrl)])
    return loop, resp, resp.states[off:off + ctrl.nstates]


def _ref(T, scale=0.025):
    return scale * np.vstack([np.sin(0.3 * T) + 0.4 * np.sin(0.7 * T), np.sin(0.2 * T + 1)])


def test_sdu_parameters(setup):
    P, xi = setup
    par = sdu_parameters(P, xi, gammas=GAMMAS)
    np.testing.assert_allclose(par.S, par.S.T, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(par.S) > 0)
    np.testing.assert_allclose(par.S @ par.Ds @ par.Us, xi.Kp, atol=1e-14)


def test_frozen_true_and_error_identity(setup):
    P, xi = setup
    b = (0.03, 0.05)
    th = np.array([[MR[i], MR[i] * b[i], ML[i], -ML[i] * b[i]] for i in range(2)])
    true = sdu_parameters(P, xi, theta_n=th, gammas=GAMMAS)
    signs = np.sign(np.diag(true.Ds))
    T = np.linspace(0, 6, 121)
    ctrl = sdu_adaptive_controller(xi, 5, signs, gammas=GAMMAS, initial=true, theta_n0=None,
                                   gamma_theta=0, gamma_P=0)
    loop, resp, _ = _sim(P, xi, ctrl, b, T, _ref(T))
    eps = resp.outputs[[loop.output_labels.index(f"eps[{i}]") for i in range(2)]]
    assert np.abs(eps).max() < 1e-9
    # wrong frozen estimates, d_N = 0 (b* = 0): eps = P~ ebar + D_s Theta~^T zeta
    th0 = np.array([[MR[i], 0.0, ML[i], 0.0] for i in range(2)])
    true0 = sdu_parameters(P, xi, theta_n=th0, gammas=GAMMAS)
    rng = np.random.default_rng(3)
    est = replace(true0, Theta=[t + 0.1 * rng.standard_normal(t.size) for t in true0.Theta],
                  P=true0.P + np.array([[0.5, 0.2], [0.2, -0.3]]))
    for t in est.Theta:
        t[:4] = [1.0, 0.03, 1.0, -0.04]
    ctrl = sdu_adaptive_controller(xi, 5, signs, gammas=GAMMAS, initial=est, theta_n0=None,
                                   gamma_theta=0, gamma_P=0)
    loop, resp, xc = _sim(P, xi, ctrl, (0.0, 0.0), T, _ref(T))
    eps = resp.outputs[[loop.output_labels.index(f"eps[{i}]") for i in range(2)]]
    e = resp.outputs[[loop.output_labels.index(f"e[{i}]") for i in range(2)]]
    plan = ctrl.law.plan
    pred = np.zeros_like(eps)
    for k in range(T.size):
        x = xc[:, k]
        ebar = (plan.Ge @ x[plan.fil] + plan.Te @ e[:, k])[plan.ebar_rows]
        tt = x[:plan.n_theta] - np.concatenate(true0.Theta)
        pred[:, k] = (est.P - true0.P) @ ebar + ctrl.law.Ds * (plan.Seg @ (tt * x[plan.zeta_idx]))
    assert np.abs(eps).max() > 1e-3
    np.testing.assert_allclose(eps, pred, atol=1e-9)


def test_lyapunov_non_increasing(setup):
    P, xi = setup
    th = np.array([[MR[i], 0.0, ML[i], 0.0] for i in range(2)])
    true = sdu_parameters(P, xi, theta_n=th, gammas=GAMMAS)
    init = sdu_parameters(P, xi, theta_n=np.array([[1.0, 0.02, 1.0, -0.02]] * 2),
                          gammas=GAMMAS)
    rng = np.random.default_rng(0)
    init = replace(init, Theta=[t * (1 + 0.2 * rng.standard_normal(t.size)) for t in init.Theta],
                   P=0.7 * true.P)
    for t in init.Theta:
        t[:4] = [1.0, 0.02, 1.0, -0.02]
    ctrl = sdu_adaptive_controller(xi, 5, np.sign(np.diag(true.Ds)), gammas=GAMMAS,
                                   initial=init, theta_n0=None, gamma_theta=20.0, gamma_P=20.0)
    T = np.linspace(0, 10, 401)
    loop, resp, xc = _sim(P, xi, ctrl, (0.0, 0.0), T, _ref(T, 0.05))
    V = ctrl.law.lyapunov(xc, true)
    assert V[0] - V[-1] > 1e-4 * V[0]
    assert np.diff(V).max() <= 1e-9 * V[0]


def test_bad_inputs(setup):
    P, xi = setup
    with pytest.raises(ValueError, match="signs of d"):
        sdu_adaptive_controller(xi, 5, None)
    with pytest.raises(ValueError, match="gammas must be positive"):
        sdu_adaptive_controller(xi, 5, [-1, 1], gammas=[1, -1])
    with pytest.raises(ValueError, match="discrete SDU gains"):
        sdu_adaptive_controller(interactor(aircraft_lateral(dt=0.5)), 5, [1, 1],
                                gamma_theta=3.0)
    with pytest.raises(ValueError, match="outside P_bounds"):
        sdu_adaptive_controller(xi, 5, [-1, 1], P_bounds=(2.0, 3.0))
    with pytest.raises(ValueError, match="symmetric"):
        sdu_adaptive_controller(xi, 5, [-1, 1], initial=replace(
            sdu_parameters(P, xi, theta_n=np.ones((2, 4))), P=np.array([[1, 2], [0, 1]])),
            theta_n0=None, theta_n_bounds=(-10, 10))
