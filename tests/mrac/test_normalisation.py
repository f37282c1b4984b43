"""The weighted, per-row normalisation of the output-tracking laws (mrac.normalisation).

Checked against the formula written out by hand, against the paper's eq. (88) (the default),
against the compiled kernel, and along a simulated discrete loop: with weights that make
every normalised step ``g = d0_i Gamma_ik / w_k = 1.5`` the Lyapunov function (90) decreases
by at least ``(1 - g/2) sum_i eps_i^2 / m_i^2`` per step, for gains the paper's unweighted
condition ``Gamma_i < 2/d0_i`` refuses.
"""

from dataclasses import replace

import numpy as np
import pytest

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.mrac import Normalisation, ldu_adaptive_controller, ldu_parameters
from adaptctl.mrac.output_tracking import OutputTrackingLaw

STEP = 1.5




def _weighted(d0, gains, rng):
    """A per-row normalisation whose every normalised step is STEP for these gains."""
    wz = np.concatenate([d0[i] * g for i, g in enumerate(gains)]) / STEP
    return Normalisation(constant=rng.uniform(1e-5, 1e-4, 2), zeta=wz,
                         chi=np.full(2, 1.0 / STEP), eta=np.full(1, 1.0 / STEP), per_row=True)


def _controller(xi, true, d0, rng, **kw):
    gains = [rng.uniform(1e4, 1e5, t.size) for t in true.Theta]   # above 2/d0_i = 870, 1330
    nz = _weighted(d0, gains, rng)
    return ldu_adaptive_controller(xi, 5, np.sign(true.d), gamma_theta=gains, gamma_L=1.0,
                                   gamma_d=1.0, d0=d0, normalisation=nz, **kw), gains, nz


def test_paper_normalisation_is_the_default(plant):
    _, xi, true, d0 = plant
    a = ldu_adaptive_controller(xi, 5, np.sign(true.d), d0=d0, gamma_theta=1.0)
    nz = Normalisation.paper(2, true.structure.total, 1)
    b = ldu_adaptive_controller(xi, 5, np.sign(true.d), d0=d0, gamma_theta=1.0,
                                normalisation=nz)
    assert nz.is_paper and b.law.normalisation.is_paper
    rng = np.random.default_rng(1)
    for _ in range(5):
        x = a.x0 + 0.1 * rng.normal(size=a.nstates)
        u = 0.1 * rng.normal(size=a.ninputs)
        np.testing.assert_array_equal(a.updfcn(0, x, u, {}), b.updfcn(0, x, u, {}))
        assert a.law.signals(x, u)["m2"] == b.law.signals(x, u)["m2"]


def test_per_row_m2_and_increments_follow_the_formula(plant):
    _, xi, true, d0 = plant
    rng = np.random.default_rng(2)
    ctrl, gains, nz = _controller(xi, true, d0, rng, inverse=True, theta_n_bounds=(
        [-10, -10, -10, -10], [10, 10, 10, 10]))
    law: OutputTrackingLaw = ctrl.law
    x = ctrl.x0 + 0.01 * rng.normal(size=ctrl.nstates)
    u = 0.05 * rng.normal(size=ctrl.ninputs)
    sig = law.signals(x, u)
    row = law.plan.row_of
    want = np.array(nz.constant, dtype=float)
    for i in range(2):
        want[i] += np.sum((nz.zeta * sig["zeta"] ** 2)[row == i]) + nz.chi[i] * sig["chi"][i] ** 2
    want[1] += nz.eta[0] * sig["etabar"][0] ** 2                 # etabar_2 belongs to row 2
    np.testing.assert_allclose(sig["m2"], want, rtol=1e-13)
    nxt = ctrl.updfcn(0, x, u, {})
    g = np.concatenate(gains)
    step = -law.signs[row] * g * sig["eps"][row] * sig["zeta"] / want[row]
    free = (x[:law.n_theta] + step > law.tbox.lower) & (x[:law.n_theta] + step < law.tbox.upper)
    assert free.sum() > law.n_theta // 2
    np.testing.assert_allclose((nxt[:law.n_theta] - sig["theta"])[free], step[free],
                               rtol=1e-10, atol=1e-15)
    # every normalised step is STEP: |d0_i Gamma_ik zeta_k^2 / m_i^2| < STEP
    assert np.all(d0[row] * g * sig["zeta"] ** 2 / want[row] < STEP)


def test_kernel_equals_the_weighted_law(plant):
    Pd, xi, true, d0 = plant
    rng = np.random.default_rng(3)
    for inverse, par in ((True, true), (False, ldu_parameters(Pd, xi))):
        ctrl, _, _ = _controller(xi, par, d0, rng, inverse=inverse)
        k = kernel_of(ctrl)
        for scale in (1e-3, 0.1):
            x = ctrl.x0 + scale * rng.normal(size=ctrl.nstates)
            u = scale * rng.normal(size=ctrl.ninputs)
            want = ctrl.updfcn(0.0, x, u, {})
            np.testing.assert_allclose(k.update(0.0, x, u, k.params), want, rtol=1e-12,
                                       atol=1e-13 * max(1.0, float(np.abs(want).max())))


def test_discrete_weighted_lyapunov_decrease(plant, deadzone_loop_run):
    """d_N = 0 (no break points), estimates away from the truth: V(t+1) - V(t) <= -(1 - g/2)
    sum eps_i^2 / m_i^2 along the loop, with gains up to 100 times the paper's bound."""
    Pd, xi, true, d0 = plant
    rng = np.random.default_rng(4)
    gains = [rng.uniform(1e4, 1e5, t.size) for t in true.Theta]
    assert all(np.all(g * d0[i] > 2) for i, g in enumerate(gains))   # the paper would refuse
    nz = _weighted(d0, gains, rng)
    init = ldu_parameters(Pd, xi, theta_n=np.array([[1.0, 0.01, 1.0, -0.01]] * 2))
    init = replace(init, d=true.d * 1.5)
    ctrl = ldu_adaptive_controller(xi, 5, np.sign(true.d), initial=init, theta_n0=None,
                                   gamma_theta=gains, gamma_L=1.0, gamma_d=1.0, d0=d0,
                                   normalisation=nz)
    xs, u_ctrl = deadzone_loop_run(ctrl)
    V = ctrl.law.lyapunov(xs, true)
    bound = np.empty(xs.shape[1] - 1)
    for k in range(xs.shape[1] - 1):
        s = ctrl.law.signals(xs[:, k], u_ctrl[:, k])
        bound[k] = (1 - STEP / 2) * np.sum(s["eps"] ** 2 / s["m2"])
    dV = np.diff(V)
    nt = ctrl.law.n_theta
    err = xs[:nt] - np.concatenate(true.Theta)[:, None]
    w = np.abs(true.d)[ctrl.law.plan.row_of] / np.concatenate(gains)
    V_theta = 0.5 * np.sum(w[:, None] * err**2, axis=0)
    assert V_theta[-1] < 0.7 * V_theta[0]          # the controller and inverse adapt
    assert bound.sum() > 0.1 * (V[0] - V[-1])      # the bound is not vacuous
    assert np.all(dV <= -bound + 1e-12 * V[0])


def test_bad_normalisations(plant):
    _, xi, true, d0 = plant
    nt = true.structure.total
    ok = Normalisation.paper(2, nt, 1)
    for bad, match in ((replace(ok, zeta=np.ones(nt - 1)), "zeta must have"),
                       (replace(ok, constant=np.array([1.0, 0.0])), "constant must be positive"),
                       (replace(ok, chi=np.array([1.0, -1.0])), "finite and >= 0"),
                       (replace(ok, eta=np.array([np.nan])), "finite and >= 0")):
        with pytest.raises(InvalidValueError, match=match):
            ldu_adaptive_controller(xi, 5, np.sign(true.d), d0=d0, gamma_theta=1.0,
                                    normalisation=bad)
    # weights that make a normalised step 2 or more are refused, naming the entry
    gains = [np.full(t.size, 100.0) for t in true.Theta]
    nz = _weighted(d0, gains, np.random.default_rng(0))
    with pytest.raises(InvalidValueError, match=r"Gamma_i0 = 100 .* 2 w_k/d0_i"):
        ldu_adaptive_controller(xi, 5, np.sign(true.d), d0=d0, gamma_theta=gains,
                                normalisation=replace(nz, zeta=nz.zeta * STEP / 2.5))
