"""SDU-based design (Tao & Burkholder (2011), eq. (94)): error model and Lyapunov function."""

from dataclasses import replace

import numpy as np
import pytest

from adaptctl.analysis import interactor
from adaptctl.blocks import adaptive_deadzone_inverse, deadzone
from adaptctl.mrac import closed_loop, sdu_adaptive_controller, sdu_parameters, simulate_loop
from adaptctl.plants import aircraft_lateral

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


def _P_path(ctrl, xc):
    lay = ctrl.law.plan.est_layout["P"]
    return xc[lay].T.reshape(-1, 2, 2)


def _linear_run(P, xi, ctrl, T, r):
    loop = closed_loop(P, ctrl, xi.reference_model())
    resp = simulate_loop(loop, T, r, **({} if P.dt else dict(step=0.02)))
    off = sum(s.nstates for s in loop.syslist[:loop.syslist.index(ctrl)])
    return resp.states[off:off + ctrl.nstates]


@pytest.mark.parametrize("dt", [None, 0.5], ids=["continuous", "discrete"])
def test_no_invariant_trap_from_an_admissible_estimate(dt):
    """Unprojected, ``P = 0`` with constant ``Theta`` is invariant (``eps = D_s chi = 0``);
    with the eigenvalue projection ``P = 0`` is refused and from the face ``P = p_lo I`` the
    estimates adapt while ``P`` stays in its set."""
    P = aircraft_lateral(outputs=("psi", "phi"), dt=dt)
    xi = interactor(P, a=-np.exp(-0.5 * dt) if dt else 0.5)
    true = sdu_parameters(P, xi, gammas=GAMMAS)
    signs = np.sign(np.diag(true.Ds))
    start = replace(true, Theta=[0.8 * t for t in true.Theta], P=np.zeros((2, 2)))
    T = np.arange(0, 20 + 1e-9, dt or 0.05)
    r = _ref(T, 0.05) * (1 - np.exp(-T))
    g = dict(gamma_theta=0.5, gamma_P=0.5) if dt else dict(gamma_theta=20.0, gamma_P=20.0)
    trapped = sdu_adaptive_controller(xi, 5, signs, gammas=GAMMAS, inverse=False,
                                      initial=start, **g)
    xc = _linear_run(P, xi, trapped, T, r)
    n_est = trapped.law.n_est
    np.testing.assert_allclose(xc[:n_est, -1], xc[:n_est, 0], atol=1e-12)  # nothing adapts
    ev = np.linalg.eigvalsh(true.P)
    lo, hi = ev.min() / 3, 3 * ev.max()
    with pytest.raises(ValueError, match="outside P_bounds"):
        sdu_adaptive_controller(xi, 5, signs, gammas=GAMMAS, inverse=False, initial=start,
                                P_bounds=(lo, hi), **g)
    face = replace(start, P=lo * np.eye(2))
    ctrl = sdu_adaptive_controller(xi, 5, signs, gammas=GAMMAS, inverse=False, initial=face,
                                   P_bounds=(lo, hi), **g)
    xc = _linear_run(P, xi, ctrl, T, r)
    assert np.linalg.norm(xc[:n_est, -1] - xc[:n_est, 0]) > 1e-3      # it adapts
    eig = np.linalg.eigvalsh(0.5 * (_P_path(ctrl, xc) + _P_path(ctrl, xc).transpose(0, 2, 1)))
    assert eig.min() >= lo * (1 - 1e-3) and eig.max() <= hi * (1 + 1e-3)
    V = ctrl.law.lyapunov(xc, true)
    assert V[-1] < V[0]


def test_P_projection_holds_the_set_beyond_the_faces():
    """The projection maps any symmetric matrix into the set and removes outward rates."""
    P = aircraft_lateral(outputs=("psi", "phi"))
    xi = interactor(P, a=0.5)
    ctrl = sdu_adaptive_controller(xi, 5, [-1, 1], gammas=GAMMAS, inverse=False,
                                   P_bounds=(0.5, 2.0))
    law = ctrl.law
    out = law._project_P(np.array([[5.0, 1.0], [1.0, -3.0]]).ravel()).reshape(2, 2)
    ev = np.linalg.eigvalsh(out)
    np.testing.assert_allclose([ev.min(), ev.max()], [0.5, 2.0])
    # at the lower face: an outward rate is removed, an inward one passes
    at = np.diag([0.5, 1.0]).ravel()
    np.testing.assert_allclose(law._project_P_rate(at, np.diag([-1.0, 0.3]).ravel()),
                               np.diag([0.0, 0.3]).ravel())
    np.testing.assert_allclose(law._project_P_rate(at, np.diag([1.0, 0.3]).ravel()),
                               np.diag([1.0, 0.3]).ravel())
    beyond = np.diag([0.4, 2.5]).ravel()                              # outside on both sides
    np.testing.assert_allclose(law._project_P_rate(beyond, np.diag([-1.0, 1.0]).ravel()),
                               np.zeros(4))
