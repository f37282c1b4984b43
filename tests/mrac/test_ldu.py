"""LDU-based adaptive actuator-nonlinearity compensation: error model, Lyapunov, validation.

Tao & Burkholder (2011), eqs. (63)-(93), on the 747 lateral model with y = [psi, phi].
"""

from dataclasses import replace

import control
import numpy as np
import pytest

from adaptctl.analysis import interactor
from adaptctl.blocks import adaptive_deadzone_inverse, deadzone
from adaptctl.mrac import closed_loop, ldu_adaptive_controller, ldu_parameters
from adaptctl.mrac.closed_loop import simulate_loop
from adaptctl.plants import aircraft_lateral

MR, ML = np.array([0.8, 1.1]), np.array([1.2, 0.9])


@pytest.fixture(scope="module")
def setup():
    P = aircraft_lateral(outputs=("psi", "phi"))
    xi = interactor(P, a=0.5)
    return P, xi


def _controller_states(loop, ctrl, resp):
    off = sum(s.nstates for s in loop.syslist[:loop.syslist.index(ctrl)])
    return resp.states[off:off + ctrl.nstates]


def _signal(loop, resp, name):
    return resp.outputs[[i for i, lab in enumerate(loop.output_labels)
                         if lab.startswith(name + "[")]]


def _reference(T, scale=0.025):
    return scale * np.vstack([np.sin(0.3 * T) + 0.4 * np.sin(0.7 * T), np.sin(0.2 * T + 1)])


def test_true_parameters_match_the_plant(setup):
    P, xi = setup
    th = np.array([[MR[i], MR[i] * 0.03, ML[i], -ML[i] * 0.02] for i in range(2)])
    par = ldu_parameters(P, xi, theta_n=th)
    L, D, U = par.L, par.D, par.U
    np.testing.assert_allclose(L @ D @ U, xi.Kp, atol=1e-14)
    # Theta_1* = [theta_N1, -U12 theta_N2, -U12, (U K1^T)_1, (U K2)_1]
    np.testing.assert_allclose(par.Theta[0][:4], th[0])
    np.testing.assert_allclose(par.Theta[0][4:8], -U[0, 1] * th[1])
    assert par.Theta[0][8] == pytest.approx(-U[0, 1])
    np.testing.assert_allclose(par.Theta[1][4:9], (U @ par.K1.T)[1])
    np.testing.assert_allclose(par.Theta[1][9:], (U @ par.K2)[1])
    np.testing.assert_allclose(par.thetaL[1], (np.linalg.inv(L) - np.eye(2))[1, :1])


def test_frozen_true_parameters_give_zero_estimation_error(setup):
    """Estimates frozen at the true values (dead-zone with break points): eps = 0 and e = 0."""
    P, xi = setup
    br, bl = np.array([0.03, 0.05]), np.array([-0.02, -0.04])
    th = np.array([[MR[i], MR[i] * br[i], ML[i], ML[i] * bl[i]] for i in range(2)])
    true = ldu_parameters(P, xi, theta_n=th)
    ctrl = ldu_adaptive_controller(xi, 5, np.sign(true.d), initial=true, theta_n0=th,
                                   gamma_theta=0, gamma_L=0, gamma_d=0)
    loop = closed_loop(P, ctrl, xi.reference_model(), nonlinearity=deadzone(MR, ML, br, bl),
                       inverse=adaptive_deadzone_inverse(2))
    T = np.linspace(0, 12, 241)
    resp = simulate_loop(loop, T, _reference(T), rtol=1e-10, atol=1e-12)
    v = _signal(loop, resp, "v")
    assert np.abs(v).max() > 0.05                      # the dead-zones are crossed
    assert np.abs(_signal(loop, resp, "eps")).max() < 1e-9
    assert np.abs(_signal(loop, resp, "e")).max() < 1e-9


def test_error_model_identity_with_wrong_frozen_estimates(setup):
    """eps_i = theta~_L,i^T etabar_i + d*_i Theta~_i^T zeta_i (chi = 0 when frozen, d_N = 0)."""
    P, xi = setup
    th = np.array([[MR[i], 0.0, ML[i], 0.0] for i in range(2)])   # d_N = 0 for b* = 0
    true = ldu_parameters(P, xi, theta_n=th)
    rng = np.random.default_rng(1)
    est = replace(true, Theta=[t + 0.1 * rng.standard_normal(t.size) for t in true.Theta],
                  d=true.d * 1.2, thetaL=[t + 0.3 for t in true.thetaL])
    for t in est.Theta:
        t[:4] = [1.0, 0.03, 1.0, -0.04]
    ctrl = ldu_adaptive_controller(xi, 5, np.sign(true.d), initial=est, theta_n0=None,
                                   gamma_theta=0, gamma_L=0, gamma_d=0)
    loop = closed_loop(P, ctrl, xi.reference_model(), nonlinearity=deadzone(MR, ML, 0, 0),
                       inverse=adaptive_deadzone_inverse(2))
    T = np.linspace(0, 12, 241)
    resp = simulate_loop(loop, T, _reference(T), rtol=1e-10, atol=1e-12)
    xc = _controller_states(loop, ctrl, resp)
    e = _signal(loop, resp, "e")
    eps = _signal(loop, resp, "eps")
    law = ctrl.law
    thstar = np.concatenate(true.Theta)
    pred = np.zeros_like(eps)
    for k in range(T.size):
        x = xc[:, k]
        zeta = x[law.plan.zeta_idx]
        etabar = (law.plan.Ge @ x[law.plan.fil] + law.plan.Te @ e[:, k])[law.plan.etabar_rows]
        pred[:, k] = true.d * (law.plan.Seg @ ((x[:law.n_theta] - thstar) * zeta))
        pred[1, k] += (x[law.n_theta + 2] - true.thetaL[1][0]) * etabar[0]
    assert np.abs(eps).max() > 1e-2                    # a non-trivial error ...
    np.testing.assert_allclose(eps, pred, atol=1e-9)   # ... predicted exactly by the model


def test_lyapunov_function_non_increasing(setup):
    """Adaptation on, d_N = 0 (b* = 0; the default box keeps b^ on its side): V' <= 0."""
    P, xi = setup
    th = np.array([[MR[i], 0.0, ML[i], 0.0] for i in range(2)])
    true = ldu_parameters(P, xi, theta_n=th)
    init = ldu_parameters(P, xi, theta_n=np.array([[1.0, 0.02, 1.0, -0.02]] * 2))
    rng = np.random.default_rng(0)
    init = replace(init, Theta=[t * (1 + 0.2 * rng.standard_normal(t.size)) for t in init.Theta],
                   d=true.d * 1.3, thetaL=[t * 0.7 for t in true.thetaL])
    init.Theta[0][:4] = init.Theta[1][:4] = [1.0, 0.02, 1.0, -0.02]
    ctrl = ldu_adaptive_controller(xi, 5, np.sign(true.d), initial=init, theta_n0=None,
                                   gamma_theta=20.0, gamma_L=20.0, gamma_d=20.0)
    loop = closed_loop(P, ctrl, xi.reference_model(), nonlinearity=deadzone(MR, ML, 0, 0),
                       inverse=adaptive_deadzone_inverse(2))
    T = np.linspace(0, 12, 481)
    resp = simulate_loop(loop, T, _reference(T, 0.05), rtol=1e-10, atol=1e-12)
    V = ctrl.law.lyapunov(_controller_states(loop, ctrl, resp), true)
    dV = np.diff(V)
    assert V[0] - V[-1] > 1e-4 * V[0]                  # it does decrease ...
    assert dV.max() <= 1e-9 * V[0]                     # ... and never increases (tolerance)


def test_discrete_error_model_and_lyapunov(setup):
    """Discrete LDU design (f_i = z^n_i): frozen true -> eps = 0; adapting -> V non-increasing."""
    dt = 0.1
    Pd = aircraft_lateral(outputs=("psi", "phi"), dt=dt)
    xid = interactor(Pd)
    th = np.array([[MR[i], 0.0, ML[i], 0.0] for i in range(2)])
    true = ldu_parameters(Pd, xid, theta_n=th)
    d0 = 2 * np.abs(true.d)
    T = np.arange(0, 300) * dt
    r = 0.1 * _reference(T)
    nl = deadzone(MR, ML, 0, 0, dt=dt)
    frozen = ldu_adaptive_controller(xid, 5, np.sign(true.d), initial=true, theta_n0=None,
                                     gamma_theta=0, gamma_L=0, gamma_d=0, d0=d0)
    loop = closed_loop(Pd, frozen, xid.reference_model(), nonlinearity=nl,
                       inverse=adaptive_deadzone_inverse(2, dt=dt))
    resp = simulate_loop(loop, T, r)
    assert np.abs(_signal(loop, resp, "eps")).max() < 1e-12
    init = ldu_parameters(Pd, xid, theta_n=np.array([[1.0, 0.01, 1.0, -0.01]] * 2))
    init = replace(init, d=true.d * 1.5)
    ctrl = ldu_adaptive_controller(xid, 5, np.sign(true.d), initial=init, theta_n0=None,
                                   gamma_theta=[1.0 / d0[0], 1.0 / d0[1]], gamma_L=1.0,
                                   gamma_d=1.0, d0=d0)
    loop = closed_loop(Pd, ctrl, xid.reference_model(), nonlinearity=nl,
                       inverse=adaptive_deadzone_inverse(2, dt=dt))
    resp = simulate_loop(loop, T, r)
    V = ctrl.law.lyapunov(_controller_states(loop, ctrl, resp), true)
    assert V[0] - V[-1] > 0
    assert np.diff(V).max() <= 1e-12 * V[0]


def test_no_inverse_controller_is_basic_design_b(setup):
    P, xi = setup
    nom = ldu_parameters(P, xi)
    ctrl = ldu_adaptive_controller(xi, 5, np.sign(nom.d), inverse=False, initial=nom)
    assert "omegaN[0]" not in ctrl.input_labels and "thetaN[0]" not in ctrl.output_labels
    # at the true (nominal) parameters u_d = K1^T x + K2 r
    x = np.arange(5.0) / 10
    r = np.array([0.3, -0.2])
    u = np.concatenate([np.zeros(2), x, r])
    ud = ctrl.output(0, ctrl.x0, u)[:2]
    np.testing.assert_allclose(ud, nom.K1.T @ x + nom.K2 @ r, atol=1e-12)


def test_bad_inputs(setup):
    P, xi = setup
    with pytest.raises(ValueError, match="signs of d"):
        ldu_adaptive_controller(xi, 5, None)
    with pytest.raises(ValueError, match=r"each \+1 or -1"):
        ldu_adaptive_controller(xi, 5, [1, 0])
    with pytest.raises(ValueError, match="open left half plane"):
        ldu_adaptive_controller(xi, 5, [-1, 1], filters=[[1, -1, 1], [1, 2, 1]])
    with pytest.raises(ValueError, match="at least 2"):
        ldu_adaptive_controller(xi, 5, [-1, 1], filters=[[1, 1], [1, 2, 1]])
    with pytest.raises(ValueError, match="not minimum phase"):
        ldu_parameters(aircraft_lateral(outputs=("p", "r")))
    # a zero leading minor of K_p
    A = -np.eye(2)
    B = np.array([[0.0, 1.0], [1.0, 1.0]])
    G = control.ss(A, B, np.eye(2), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="Delta_1"):
        ldu_parameters(G)
    # discrete gains outside their admissible ranges
    xid = interactor(aircraft_lateral(outputs=("psi", "phi"), dt=0.1))
    with pytest.raises(ValueError, match="needs d0"):
        ldu_adaptive_controller(xid, 5, [-1, 1])
    with pytest.raises(ValueError, match="0 < gamma_L < 2"):
        ldu_adaptive_controller(xid, 5, [-1, 1], d0=[1, 1], gamma_L=2.5)
    with pytest.raises(ValueError, match="0 < gamma_d < 2"):
        ldu_adaptive_controller(xid, 5, [-1, 1], d0=[1, 1], gamma_d=2.0)
    with pytest.raises(ValueError, match=r"2/d0_i"):
        ldu_adaptive_controller(xid, 5, [-1, 1], d0=[1, 4], gamma_theta=1.0)


def test_law_functions_refuse_wrong_lengths(setup):
    """updfcn/outfcn/signals of the laws raise on a state or input of the wrong length."""
    from adaptctl.mrac import sdu_adaptive_controller, state_tracking_adaptive_controller

    _, xi = setup
    ctrls = [ldu_adaptive_controller(xi, 5, [-1, 1]),
             ldu_adaptive_controller(xi, 5, [-1, 1], inverse=False),
             sdu_adaptive_controller(xi, 5, [-1, 1]),
             state_tracking_adaptive_controller(-np.eye(2), np.eye(2), np.eye(2), [1, 1])]
    rng = np.random.default_rng(1)
    for ctrl in ctrls:
        law, nx, nu = ctrl.law, ctrl.nstates, ctrl.ninputs
        x, u = ctrl.x0 + 0.1 * rng.standard_normal(nx), rng.standard_normal(nu)
        funcs = [law.updfcn, law.outfcn]
        assert law.updfcn(0.0, x, u).shape == (nx,)
        assert law.outfcn(0.0, x, u).shape == (ctrl.noutputs,)
        if hasattr(law, "signals"):
            funcs.append(lambda t, x, u, law=law: law.signals(x, u))
        for f in funcs:
            for k in (-1, 1):
                with pytest.raises(ValueError, match=rf"state x must have shape \({nx},\), got "
                                                     rf"\({nx + k},\)"):
                    f(0.0, np.zeros(nx + k), u)
                with pytest.raises(ValueError, match=rf"input u must have shape \({nu},\), got "
                                                     rf"\({nu + k},\)"):
                    f(0.0, x, np.zeros(nu + k))
