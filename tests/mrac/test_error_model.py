"""The error model with a nonzero inverse error ``d_N`` (Tao & Burkholder (2011), eqs. (9)-(15),
(42), (111)), checked pointwise along simulated loops.

* control error ``u - u_d = -(theta_N - theta_N*)^T omega_N + d_N`` with ``d_N`` computed
  independently from the true actuator's model regressor, ``d_N = theta*^T (omega* - omega) +
  a* - a``;
* state tracking (eqs. (105)-(111)): ``e_x' = A_m e_x + B_m L_0 D* rho`` with
  ``rho_i = Theta~_i^T omega_i + (U d_N)_i`` (``U != I`` for the 747);
* simple case ``G = W_m K_p``, ``W_m = 1/(s+1) I`` (eq. (30)): ``xi_m[e] = e' + e =
  K_p (Theta~_i^T omega_i + d_Ni)_i``.
"""

import control
import numpy as np
import pytest

from adaptctl.analysis import interactor
from adaptctl.blocks import adaptive_deadzone_inverse, deadzone
from adaptctl.blocks.deadzone import deadzone_model_regressor
from adaptctl.mrac import (
    closed_loop,
    design_state_tracking,
    simulate_loop,
    state_tracking_parameters,
)
from adaptctl.mrac.simple_case import simple_case_controller, simple_case_plant
from adaptctl.mrac.structure import structured_parameters
from adaptctl.plants import aircraft_lateral

MR, ML = np.array([0.85, 1.2]), np.array([1.15, 0.9])
BR, BL = np.array([0.04, 0.05]), np.array([-0.06, -0.03])
THETA_TRUE = np.stack([MR, MR * BR, ML, ML * BL], axis=-1)


def _actuator():
    return deadzone(MR, ML, BR, BL)


def _block_io(loop, X, uext, t=0.0):
    """Inputs and outputs of every block of the loop at state X, by block name."""
    ulist, ylist = loop._compute_static_io(t, X, uext)
    io, ui, yi = {}, 0, 0
    for s in loop.syslist:
        io[s.name] = (ulist[ui:ui + s.ninputs], ylist[yi:yi + s.noutputs])
        ui += s.ninputs
        yi += s.noutputs
    return io


def _states(loop, name, X):
    off = 0
    for s in loop.syslist:
        if s.name == name:
            return X[off:off + s.nstates]
        off += s.nstates
    raise KeyError(name)


def _dN(io, inv_name, ctrl_name, act_name, M=2, p=4):
    """(u - u_d, -theta~^T omega, d_N) per channel, d_N from the true model regressor."""
    v_om_a = io[inv_name][1]
    v, om, a = v_om_a[:M], v_om_a[M:M + M * p].reshape(M, p), v_om_a[M + M * p:]
    ud = io[ctrl_name][1][:M]
    theta = io[ctrl_name][1][M:M + M * p].reshape(M, p)
    u = io[act_name][1]
    om_star, a_star = deadzone_model_regressor(v, BR, BL)
    dN = np.einsum("ij,ij->i", THETA_TRUE, om_star - om) + a_star - a
    return u - ud, -np.einsum("ij,ij->i", theta - THETA_TRUE, om), dN


@pytest.fixture(scope="module")
def state_loop():
    """State tracking on the nominal 747 (exactly matchable), wrong initial inverse."""
    G = aircraft_lateral(outputs=("psi", "phi"))
    des = design_state_tracking(G, nonlinearity="deadzone", signal_scale=0.02)
    loop = des.closed_loop(G, _actuator())
    T = np.arange(0.0, 4.0 + 1e-9, 0.05)
    r = 0.02 * np.vstack([np.sin(0.9 * T), np.sin(0.7 * T + 1.0)])
    resp = simulate_loop(loop, T, r, step=0.01)
    return G, des, loop, T, r, resp


def test_control_error_identity_with_nonzero_dN(state_loop):
    G, des, loop, T, r, resp = state_loop
    ctrl, inv = des.controller.name, des.inverse.name
    nonzero, biggest = 0, 0.0
    for k in range(T.size):
        io = _block_io(loop, resp.states[:, k], np.concatenate([r[:, k], [0.0, 0.0]]), T[k])
        lhs, term, dN = _dN(io, inv, ctrl, "deadzone")
        np.testing.assert_allclose(lhs, term + dN, atol=1e-12)
        nonzero += int(np.any(np.abs(dN) > 1e-3))
        biggest = max(biggest, float(np.abs(dN).max()))
    # the inverse error is really there (v inside the true dead band, d_N = -N(v) != 0 ...)
    assert nonzero >= 5 and biggest > 0.01


def test_state_error_identity_with_the_U_dN_term(state_loop):
    G, des, loop, T, r, resp = state_loop
    A, B = np.asarray(G.A), np.asarray(G.B)
    true = state_tracking_parameters(A, B, des.Am, des.Bm, theta_n=THETA_TRUE)
    assert abs(true.U[0, 1]) > 0.05       # U != I: the U d_N term mixes the channels
    law = des.controller.law
    gain = des.Bm @ true.L0 @ np.diag(true.d)
    ctrl = des.controller
    start = 0
    for s in loop.syslist:
        if s is ctrl:
            break
        start += s.ninputs
    worst_without = 0.0
    for k in range(0, T.size, 2):
        X = resp.states[:, k]
        uext = np.concatenate([r[:, k], [0.0, 0.0]])
        dX = loop._rhs(T[k], X, uext)
        ulist, _ = loop._compute_static_io(T[k], X, uext)
        ex = _states(loop, "plant", X) - _states(loop, "state_reference_model", X)
        dex = _states(loop, "plant", dX) - _states(loop, "state_reference_model", dX)
        io = _block_io(loop, X, uext, T[k])
        _, _, dN = _dN(io, des.inverse.name, ctrl.name, "deadzone")
        theta = law._theta(_states(loop, ctrl.name, X))
        w, _ = law.regressor(theta, ulist[start:start + ctrl.ninputs])
        rho0 = np.bincount(law.row_of, (theta - np.concatenate(true.Theta)) * w, minlength=2)
        rho = rho0 + true.U @ dN
        np.testing.assert_allclose(dex, des.Am @ ex + gain @ rho, atol=1e-10)
        worst_without = max(worst_without,
                            float(np.abs(dex - des.Am @ ex - gain @ rho0).max()))
    assert worst_without > 1e-4           # without U d_N the identity fails


def test_simple_case_output_error_identity_with_dN():
    xi = interactor(control.tf([[[1], [0]], [[0], [1]]], [[[1, 1], [1]], [[1], [1, 1]]]))
    Kp = np.array([[2.0, 1.0], [1.0, 3.0]])
    G = simple_case_plant(xi, Kp)
    ctrl = simple_case_controller(xi, [1, 1], common_filter=[1, 5], gamma_theta=5.0)
    Wm = xi.reference_model()
    loop = closed_loop(G, ctrl, Wm, nonlinearity=_actuator(),
                       inverse=adaptive_deadzone_inverse(2))
    T = np.arange(0.0, 2.0 + 1e-9, 0.04)
    r = 0.1 * np.vstack([np.sin(2.3 * T), np.cos(1.9 * T)])
    resp = simulate_loop(loop, T, r, step=0.01)
    law = ctrl.law
    st = law.s
    theta_true = np.concatenate(structured_parameters(st, np.eye(2), None, np.linalg.inv(Kp),
                                                      THETA_TRUE))
    Cp, Cm = np.asarray(G.C), np.asarray(Wm.C)
    plan = law.plan
    nonzero = 0
    for k in range(T.size):
        X = resp.states[:, k]
        uext = np.concatenate([r[:, k], [0.0, 0.0]])
        dX = loop._rhs(T[k], X, uext)
        xp, xm = _states(loop, "plant", X), _states(loop, Wm.name, X)
        e = Cp @ xp - Cm @ xm
        de = Cp @ _states(loop, "plant", dX) - Cm @ _states(loop, Wm.name, dX)
        io = _block_io(loop, X, uext, T[k])
        _, _, dN = _dN(io, "adaptive_deadzone_inverse", ctrl.name, "deadzone")
        xc = _states(loop, ctrl.name, X)
        theta = np.minimum(np.maximum(xc[:law.n_theta], law.tbox.lower), law.tbox.upper)
        w, _ = law.regressor(theta, io[ctrl.name][0])
        rho = np.bincount(plan.row_of, (theta - theta_true) * w, minlength=2) + dN
        np.testing.assert_allclose(de + e, Kp @ rho, atol=1e-10)
        nonzero += int(np.any(np.abs(dN) > 1e-3))
    assert nonzero >= 5
