"""State-tracking designs (Tao & Burkholder (2011), eqs. (95)-(118)) on the 747."""

from dataclasses import replace

import control
import numpy as np
import pytest

from adaptctl.blocks import adaptive_deadzone_inverse, deadzone
from adaptctl.mrac import closed_loop, simulate_loop
from adaptctl.mrac.state_tracking import (
    state_reference_model,
    state_tracking_adaptive_controller,
    state_tracking_known_controller,
    state_tracking_matching,
    state_tracking_parameters,
)
from adaptctl.plants import aircraft_lateral

MR, ML = np.array([0.8, 1.1]), np.array([1.2, 0.9])


@pytest.fixture(scope="module")
def model():
    P = aircraft_lateral(outputs=("psi", "phi"))
    A, B, C = (np.asarray(m) for m in (P.A, P.B, P.C))
    K, _, _ = control.lqr(A, B, np.diag([0.1, 1, 1, 4, 4]), np.diag([10.0, 10.0]))
    Am = A - B @ K
    Bm = B @ -np.linalg.inv(C @ np.linalg.inv(Am) @ B)
    return P, A, B, C, Am, Bm


def _loop(model, ctrl, b=(0.0, 0.0)):
    P, A, B, C, Am, Bm = model
    return closed_loop(P, ctrl, state_reference_model(Am, Bm, C),
                       nonlinearity=deadzone(MR, ML, list(b), [-x for x in b]),
                       inverse=adaptive_deadzone_inverse(2))


def _ctrl_states(loop, ctrl, X):
    off = sum(s.nstates for s in loop.syslist[:loop.syslist.index(ctrl)])
    return X[off:off + ctrl.nstates]


def _errors(loop, X, dX):
    ref = next(s for s in loop.syslist if s.name == "state_reference_model")
    off = sum(s.nstates for s in loop.syslist[:loop.syslist.index(ref)])
    return X[:5] - X[off:off + 5], dX[:5] - dX[off:off + 5]


def _reference(T):
    return 0.05 * np.vstack([np.sin(0.3 * T), np.sin(0.5 * T + 1)])


def test_frozen_true_parameters_track_exactly(model):
    P, A, B, C, Am, Bm = model
    b = (0.03, 0.05)
    th = np.array([[MR[i], MR[i] * b[i], ML[i], -ML[i] * b[i]] for i in range(2)])
    par = state_tracking_parameters(A, B, Am, Bm, theta_n=th)
    ctrl = state_tracking_adaptive_controller(Am, Bm, par.L0, np.sign(par.d),
                                              initial=par, theta_n0=None, gamma_theta=0)
    loop = _loop(model, ctrl, b)
    T = np.linspace(0, 10, 201)
    resp = simulate_loop(loop, T, _reference(T), step=0.01)
    ex = resp.outputs[[loop.output_labels.index(f"ex[{j}]") for j in range(5)]]
    ebar = resp.outputs[[loop.output_labels.index(f"ebar[{i}]") for i in range(2)]]
    v = resp.outputs[[loop.output_labels.index(f"v[{i}]") for i in range(2)]]
    assert np.abs(v).max() > 0.05
    assert np.abs(ex).max() < 1e-12 and np.abs(ebar).max() < 1e-12


@pytest.mark.parametrize("design", ["known", "unknown"])
def test_error_equation_and_lyapunov_derivative_pointwise(model, design):
    """e_x' = A_m e_x + B_m L_0 D* rho and V' = -e_x^T Q e_x at states along a trajectory."""
    P, A, B, C, Am, Bm = model
    th = np.array([[MR[i], 0.0, ML[i], 0.0] for i in range(2)])
    rng = np.random.default_rng(2)
    if design == "unknown":
        par = state_tracking_parameters(A, B, Am, Bm, theta_n=th)
        init = replace(par, Theta=[t * (1 + 0.2 * rng.standard_normal(t.size))
                                   for t in par.Theta])
        for t in init.Theta:
            t[:4] = [1.0, 0.0, 1.0, 0.0]
        ctrl = state_tracking_adaptive_controller(
            Am, Bm, par.L0, np.sign(par.d), initial=init, theta_n0=None, gamma_theta=3.0,
            theta_n_bounds=([0.05, 0.0, 0.05, 0.0], [10.0, 0.0, 10.0, 0.0]))
        true, weights = par.Theta, np.abs(par.d)
        G = Bm @ par.L0 @ np.diag(par.d)
    else:
        ctrl = state_tracking_known_controller(A, B, Am, Bm, gamma=3.0,
                                               theta_n0=[1.0, 0.02, 1.0, -0.02])
        K1, K2 = state_tracking_matching(A, B, Am, Bm)
        true = [np.concatenate([th[i], K1[:, i], K2[i]]) for i in range(2)]
        weights, G = np.ones(2), B
    loop = _loop(model, ctrl)
    T = np.linspace(0, 2, 21)
    r = _reference(T)
    resp = simulate_loop(loop, T, r)
    law = ctrl.law
    checked = 0
    for k in range(0, T.size, 2):
        X = resp.states[:, k]
        u = np.concatenate([r[:, k], [0.0, 0.0]])
        dX = loop._rhs(T[k], X, u)
        e, de = _errors(loop, X, dX)
        th_k = law._theta(_ctrl_states(loop, ctrl, X))      # estimates as used (in the box)
        dth = _ctrl_states(loop, ctrl, dX)
        ulist, _ = loop._compute_static_io(T[k], X, u)
        start = sum(s.ninputs for s in loop.syslist[:loop.syslist.index(ctrl)])
        w, _ = law.regressor(th_k, ulist[start:start + ctrl.ninputs])
        tt = th_k - np.concatenate(true)
        rho = np.bincount(law.row_of, tt * w, minlength=2)
        np.testing.assert_allclose(de, Am @ e + G @ rho, atol=1e-12)
        wt = weights[law.row_of] * np.where(law.gT_cat > 0, 1 / np.maximum(law.gT_cat, 1e-300), 0)
        Vdot = 2 * e @ ctrl.P @ de + 2 * np.sum(wt * tt * dth)
        # Q = I; projection (active at a face of the box) can only make V' smaller
        assert Vdot <= -e @ e + 1e-12
        if np.all(dth[law.box.lower >= th_k] >= 0) and not np.any(th_k <= law.box.lower):
            assert Vdot == pytest.approx(-e @ e, abs=1e-12)
        checked += 1
    assert checked >= 10


def test_lyapunov_function_non_increasing_along_trajectory(model):
    """Adaptation on, d_N = 0 (b* = 0, break-point estimates held at 0 by the box)."""
    P, A, B, C, Am, Bm = model
    th = np.array([[MR[i], 0.0, ML[i], 0.0] for i in range(2)])
    par = state_tracking_parameters(A, B, Am, Bm, theta_n=th)
    rng = np.random.default_rng(0)
    init = replace(par, Theta=[t * (1 + 0.2 * rng.standard_normal(t.size)) for t in par.Theta])
    for t in init.Theta:
        t[:4] = [1.0, 0.0, 1.0, 0.0]
    ctrl = state_tracking_adaptive_controller(
        Am, Bm, par.L0, np.sign(par.d), initial=init, theta_n0=None, gamma_theta=3.0,
        theta_n_bounds=([0.05, 0.0, 0.05, 0.0], [10.0, 0.0, 10.0, 0.0]))
    loop = _loop(model, ctrl)
    T = np.linspace(0, 3, 61)
    resp = simulate_loop(loop, T, _reference(T), step=0.002)
    ex = resp.outputs[[loop.output_labels.index(f"ex[{j}]") for j in range(5)]]
    V = ctrl.law.lyapunov(ex, _ctrl_states(loop, ctrl, resp.states), ctrl.P, par.Theta,
                          np.abs(par.d))
    assert V[0] - V[-1] > 1e-4 * V[0]
    assert np.diff(V).max() <= 1e-8 * V[0]     # tolerance: RK4 integration error (2 ms step)


def test_bad_inputs(model):
    P, A, B, C, Am, Bm = model
    with pytest.raises(ValueError, match="unit lower-triangular"):
        state_tracking_adaptive_controller(Am, Bm, np.array([[1.0, 2.0], [0.0, 1.0]]), [1, 1])
    with pytest.raises(ValueError, match="signs of d"):
        state_tracking_adaptive_controller(Am, Bm, np.eye(2), None)
    with pytest.raises(ValueError, match="no solution"):
        state_tracking_matching(A, B, -np.eye(5), Bm)
    with pytest.raises(ValueError):
        state_tracking_known_controller(A, B, np.eye(5) * 0.1 + A, B)   # unstable A_m
