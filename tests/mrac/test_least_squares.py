"""Least-squares adaptation of the discrete-time LDU rows (mrac.least_squares).

The information update against the inverse of ``G^-1 + lambda zeta zeta^T / m^2``, the metric
projection against scipy's bounded least squares, the law's ``m_i^2`` and increments against
the formulas written out, the compiled kernel against the law, and the Lyapunov inequality of
the module docstring pointwise along a simulated discrete loop.
"""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import lsq_linear

from adaptctl.analysis import interactor
from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.mrac import (
    LeastSquares,
    Normalisation,
    design_mrac,
    ldu_adaptive_controller,
    ldu_parameters,
)
from adaptctl.mrac.least_squares import information_update, metric_projection
from adaptctl.plants import aircraft_lateral

STEP = 1.5


def _spd(rng, n, cond=1e3):
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    A = (Q * np.logspace(0, np.log10(cond), n)) @ Q.T
    return 0.5 * (A + A.T)




def _controller(xi, true, d0, rng, *, rate=1.0, cap=1e6, constant=1e-4, **kw):
    gains = [rng.uniform(1e3, 1e4, t.size) for t in true.Theta]
    nz = Normalisation(constant=rng.uniform(0.1, 1.0, 2) * constant,
                       zeta=np.zeros(true.structure.total),
                       chi=np.full(2, 1.0 / STEP), eta=np.full(1, 1.0 / STEP), per_row=True)
    ls = LeastSquares(weight=d0 / STEP, rate=rate * d0 / STEP, cap=cap)
    return ldu_adaptive_controller(xi, 5, np.sign(true.d), gamma_theta=gains, gamma_L=1.0,
                                   gamma_d=1.0, d0=d0, normalisation=nz, least_squares=ls,
                                   **kw)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 9))
def test_information_update_is_the_inverse_update(seed, n):
    rng = np.random.default_rng(seed)
    G, z, g0 = _spd(rng, n), rng.normal(size=n), rng.uniform(0.1, 2.0, n)
    rate, m2 = rng.uniform(0.1, 3.0), rng.uniform(0.5, 5.0)
    out = np.empty((n, n))
    tau = information_update(G, z, g0, rate, m2, 1.0, 1e9, out)
    want = np.linalg.inv(np.linalg.inv(G) + rate * np.outer(z, z) / m2)
    np.testing.assert_allclose(out, want, rtol=1e-8, atol=1e-10 * np.abs(want).max())
    np.testing.assert_allclose(tau, 1.0 + rate * np.sum(g0 * z**2) / m2, rtol=1e-13)
    assert np.array_equal(out, out.T)                          # symmetric, bit for bit
    # beyond the cap nothing is learned
    assert information_update(G, z, g0, rate, m2, 1.0, tau * 0.999, out) == 1.0
    np.testing.assert_array_equal(out, G)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 8), frozen=st.booleans())
def test_metric_projection_is_scipys_bounded_least_squares(seed, n, frozen):
    """``argmin (theta - x)^T G^-1 (theta - x)`` over the box = ``lsq_linear(R, R x)`` with
    ``R^T R = G^-1``; frozen entries (zero rows of ``G``) stay where they are."""
    rng = np.random.default_rng(seed)
    G = _spd(rng, n, cond=1e4)
    lo, hi = -rng.uniform(0.1, 1.0, n), rng.uniform(0.1, 1.0, n)
    x = rng.uniform(-3.0, 3.0, n)
    keep = np.ones(n, bool)
    if frozen and n > 1:
        j = int(rng.integers(n))
        G[j, :] = G[:, j] = 0.0
        x[j] = 0.5 * (lo[j] + hi[j])
        keep[j] = False
    out = np.empty(n)
    metric_projection(x, G, lo, hi, out)
    assert np.all(out >= lo) and np.all(out <= hi)
    np.testing.assert_array_equal(out[~keep], x[~keep])
    R = np.linalg.cholesky(np.linalg.inv(G[np.ix_(keep, keep)])).T
    want = lsq_linear(R, R @ x[keep], bounds=(lo[keep], hi[keep]), tol=1e-14,
                      lsq_solver="exact").x
    scale = np.abs(hi - lo).max()
    np.testing.assert_allclose(out[keep], want, atol=1e-7 * scale)


def test_least_squares_m2_and_increments_follow_the_formula(plant):
    _, xi, true, d0 = plant
    rng = np.random.default_rng(2)
    ctrl = _controller(xi, true, d0, rng, inverse=True, constant=10.0,
                       theta_n_bounds=([-10, -10, -10, -10], [10, 10, 10, 10]))
    law = ctrl.law
    lay = law.plan.est_layout
    x = ctrl.x0 + 0.01 * rng.normal(size=ctrl.nstates)
    Gs = [_spd(rng, q) for q in law.s.sizes]                    # a learned metric
    x[lay["G"]] = np.concatenate([G.ravel() for G in Gs])
    x[lay["tau"]] = [3.0, 4.0]
    u = 0.05 * rng.normal(size=ctrl.ninputs)
    sig = law.signals(x, u)
    nxt = ctrl.updfcn(0, x, u, {})
    nz, ls = law.normalisation, law.ls
    for i, (o, q) in enumerate(zip(law.s.offsets, law.s.sizes, strict=True)):
        z = sig["zeta"][o:o + q]
        m2 = nz.constant[i] + ls.weight[i] * z @ Gs[i] @ z + nz.chi[i] * sig["chi"][i] ** 2
        if i == 1:
            m2 += nz.eta[0] * sig["etabar"][0] ** 2
        np.testing.assert_allclose(sig["m2"][i], m2, rtol=1e-12)
        step = -law.signs[i] * Gs[i] @ z * sig["eps"][i] / m2
        assert np.all(np.abs(sig["theta"][o:o + q] + step) < 10)      # inside the box
        np.testing.assert_allclose(nxt[o:o + q] - sig["theta"][o:o + q], step, rtol=1e-9,
                                   atol=1e-14)
        want = np.linalg.inv(np.linalg.inv(Gs[i]) + ls.rate[i] * np.outer(z, z) / m2)
        got = nxt[law.plan.G_rows[i]:law.plan.G_rows[i] + q * q].reshape(q, q)
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-9 * np.abs(want).max())
        g0 = law.gT[i]
        np.testing.assert_allclose(nxt[lay["tau"]][i], x[lay["tau"]][i]
                                   + ls.rate[i] * np.sum(g0 * z**2) / m2, rtol=1e-12)


def test_kernel_equals_the_least_squares_law(plant):
    Pd, xi, true, d0 = plant
    rng = np.random.default_rng(3)
    for inverse, par in ((True, true), (False, ldu_parameters(Pd, xi))):
        ctrl = _controller(xi, par, d0, rng, inverse=inverse)
        law = ctrl.law
        k = kernel_of(ctrl)
        for scale, spread in ((1e-3, 1.0), (0.1, 1.0), (0.1, 50.0)):   # 50: beyond the box
            x = ctrl.x0 + scale * rng.normal(size=ctrl.nstates)
            x[:law.n_theta] = ctrl.x0[:law.n_theta] * (1 + spread * scale
                                                       * rng.normal(size=law.n_theta))
            x[law.plan.est_layout["G"]] = np.concatenate(
                [(_spd(rng, q) * 1e3).ravel() for q in law.s.sizes])
            u = scale * rng.normal(size=ctrl.ninputs)
            want = ctrl.updfcn(0.0, x, u, {})
            np.testing.assert_allclose(k.update(0.0, x, u, k.params), want, rtol=1e-10,
                                       atol=1e-12 * max(1.0, float(np.abs(want).max())))
            np.testing.assert_allclose(k.output(0.0, x, u, k.params), ctrl.outfcn(0.0, x, u, {}),
                                       rtol=1e-12, atol=1e-15)


def test_discrete_least_squares_lyapunov_inequality(plant, deadzone_loop_run):
    """d_N = 0, estimates away from the truth: along the loop ``V(t+1) - V(t) <= -(1 - g/2)
    sum eps_i^2 / m_i^2 + 1/2 sum |d*_i| lambda_i (Theta~_i(t+1)^T zeta_i)^2 / m_i^2`` with
    ``V`` in the metric ``G_i(t)^-1``; ``G_i`` stays symmetric positive definite, ``tau_i``
    below the cap, and the metric learns (the information term is not vacuous)."""
    Pd, xi, true, d0 = plant
    rng = np.random.default_rng(4)
    init = ldu_parameters(Pd, xi, theta_n=np.array([[1.0, 0.01, 1.0, -0.01]] * 2))
    init = replace(init, d=true.d * 1.5)
    cap = 300.0
    ctrl = _controller(xi, true, d0, rng, cap=cap, initial=init, theta_n0=None)
    law = ctrl.law
    xs, u_ctrl = deadzone_loop_run(ctrl)
    V = law.lyapunov(xs, true)
    star = np.concatenate(true.Theta)
    bound, extra = np.empty(xs.shape[1] - 1), np.empty(xs.shape[1] - 1)
    for k in range(xs.shape[1] - 1):
        s = law.signals(xs[:, k], u_ctrl[:, k])
        bound[k] = (1 - STEP / 2) * np.sum(s["eps"] ** 2 / s["m2"])
        extra[k] = 0.0
        if not np.allclose(xs[law.plan.est_layout["tau"], k + 1],
                           xs[law.plan.est_layout["tau"], k]):
            for i, (o, q) in enumerate(zip(law.s.offsets, law.s.sizes, strict=True)):
                tt = xs[o:o + q, k + 1] - star[o:o + q]
                extra[k] += (0.5 * abs(true.d[i]) * law.ls.rate[i]
                             * (tt @ s["zeta"][o:o + q]) ** 2 / s["m2"][i])
        for i, q in enumerate(law.s.sizes):
            G = xs[law.plan.G_rows[i]:law.plan.G_rows[i] + q * q, k].reshape(q, q)
            assert np.array_equal(G, G.T) and np.linalg.eigvalsh(G).min() > 0
    dV = np.diff(V)
    tau = xs[law.plan.est_layout["tau"]]
    assert np.all(tau <= cap) and tau[:, -1].min() > 0.5 * cap   # learned up to the cap
    err = xs[:law.n_theta] - star[:, None]                       # in the metric G(0)^-1
    w = np.abs(true.d)[law.plan.row_of] / law.gT_cat
    V0 = 0.5 * np.sum(w[:, None] * err**2, axis=0)
    assert V0[-1] < 0.5 * V0[0]                                  # the estimates converge
    # neither term is vacuous against the Theta part of V
    assert bound.sum() > 0.1 * V0[0] and extra.sum() > 0.01 * V0[0]
    assert np.all(dV <= -bound + extra + 1e-12 * V[0])


def test_bad_least_squares(plant):
    _, xi, true, d0 = plant
    nt = true.structure.total
    nz = Normalisation(constant=np.ones(2), zeta=np.zeros(nt), chi=np.ones(2), eta=np.ones(1),
                       per_row=True)
    ok = LeastSquares(weight=d0, rate=d0, cap=100.0)
    kw = dict(d0=d0, gamma_theta=1.0, gamma_d=0.5, gamma_L=0.5)
    for bad, match in ((replace(ok, weight=d0 / 2), r"d0_0 = .* 2 w\^G_0"),
                       (replace(ok, rate=[-1.0, 1.0]), "rate must be finite and >= 0"),
                       (replace(ok, cap=np.inf), "cap must be finite and positive"),
                       (replace(ok, weight=[1.0]), "need 2 entries")):
        with pytest.raises(InvalidValueError, match=match):
            ldu_adaptive_controller(xi, 5, np.sign(true.d), normalisation=nz, least_squares=bad,
                                    **kw)
    with pytest.raises(InvalidValueError, match="zeta weights must be 0"):
        ldu_adaptive_controller(xi, 5, np.sign(true.d), least_squares=ok, **kw,
                                normalisation=replace(nz, zeta=np.ones(nt)))
    with pytest.raises(InvalidValueError, match="per-row normalisation"):
        ldu_adaptive_controller(xi, 5, np.sign(true.d), least_squares=ok, **kw)
    with pytest.raises(InvalidValueError, match="discrete-time LDU"):
        ldu_adaptive_controller(interactor(aircraft_lateral(outputs=("psi", "phi"))), 5,
                                np.sign(true.d), normalisation=nz, least_squares=ok)
    nominal = aircraft_lateral(outputs=("psi", "phi"), dt=0.5)
    with pytest.raises(ValueError, match="adaptation"):
        design_mrac(nominal, gains={"adaptation": "newton"})
    with pytest.raises(ValueError, match="adaptation"):
        design_mrac(aircraft_lateral(outputs=("psi", "phi")), gains={"adaptation": "least_squares"})
    with pytest.raises(ValueError, match="information_cap"):
        design_mrac(nominal, gains={"information_cap": 0.0})
