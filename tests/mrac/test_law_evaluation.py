"""Per-call evaluation of the MRAC adaptive laws for M = 1, 2, 3 channels and at the box faces.

Tao & Burkholder (2011), eqs. (66)-(94) (output tracking, LDU and SDU estimators) and
eqs. (105)-(118) (state tracking).  The expected values are rebuilt here from the documented
signal definitions only -- the filter chains are located by their state names, the regressor
``omega_i = [-omega_Ni, eta_i, x, r]`` and ``u_d`` are formed row by row, ``h_i = 1/f_i`` and
``H xi_m`` are evaluated from the companion states -- never from the laws' index arrays, so an
indexing regression of the vectorised evaluation shows up as a mismatch.  Closed-loop
simulations on random square minimum-phase plants pin the error-model identities.
"""

from __future__ import annotations

from dataclasses import replace

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.linalg import solve_continuous_lyapunov

from adaptctl.analysis import interactor
from adaptctl.blocks import adaptive_deadzone_inverse, deadzone
from adaptctl.mrac import (
    closed_loop,
    ldu_adaptive_controller,
    ldu_parameters,
    sdu_adaptive_controller,
    sdu_parameters,
    simulate_loop,
    state_tracking_adaptive_controller,
    state_tracking_known_controller,
)

P_INV = 4                                            # dead-zone inverse: 4 parameters/channel
TN_LO = np.array([0.05, 0.0, 0.05, -1.0])            # box of each channel's theta_N
TN_HI = np.array([3.0, 1.0, 3.0, 0.0])


# --------------------------------------------------------------------------------------------
# random plants


def _transfer(P: control.StateSpace, s: complex) -> np.ndarray:
    return np.asarray(P.C) @ np.linalg.solve(s * np.eye(P.nstates) - P.A, P.B)


def random_square_plant(seed: int, M: int, discrete: bool = False,
                        minimum_phase: bool = True) -> control.StateSpace:
    """Square strictly proper plant (n = M + 2).

    The last output row is generic, of higher relative degree (``c B = 0``) or, for M >= 2,
    dependent on the first at the first Markov parameter (a non-diagonal interactor).
    """
    rng = np.random.default_rng(seed)
    n = M + 2
    for _ in range(500):
        if discrete:
            A = rng.standard_normal((n, n))
            A *= 0.8 / np.abs(np.linalg.eigvals(A)).max()
        else:
            A = rng.standard_normal((n, n)) / np.sqrt(n) - np.eye(n)
        B = rng.standard_normal((n, M))
        C = rng.standard_normal((M, n))
        null = np.linalg.svd(B.T)[2][M:]
        kind = rng.integers(3) if M > 1 else rng.integers(2)
        if kind == 1:                                # last row of relative degree >= 2
            C[-1] = rng.standard_normal(null.shape[0]) @ null
        elif kind == 2:                              # C[-1] B parallel to C[0] B
            C[-1] = rng.uniform(0.5, 2.0) * C[0] + rng.standard_normal(null.shape[0]) @ null
        P = control.ss(A, B, C, np.zeros((M, M)), dt=0.1 if discrete else 0)
        z = P.zeros()
        if minimum_phase and z.size:
            ok = np.all(np.abs(z) < 0.85) if discrete else np.all(np.real(z) < -0.1)
            if not ok:
                continue
        if np.linalg.cond(_transfer(P, 1.7 + 0.3j if discrete else 0.7 + 0.3j)) > 1e4:
            continue
        xi = interactor(P)
        minors = [np.linalg.det(xi.Kp[:k, :k]) for k in range(1, M + 1)]
        if min(abs(m) for m in minors) < 1e-2:
            continue
        return P
    raise AssertionError("no suitable random plant found")     # pragma: no cover


# --------------------------------------------------------------------------------------------
# independent reconstruction of the output-tracking laws


def _sizes(M: int, n: int, p: int, triangular: bool = True) -> list[int]:
    """Lengths of Theta_i = [theta_Ni, phi_i, Phi_1i, Phi_2i] (structure (66))."""
    eta = [((M - 1 - i) * (p + 1) if p else M - 1 - i) if triangular else 0 for i in range(M)]
    return [p + eta[i] + n + M for i in range(M)]


def _rows(vec: np.ndarray, sizes: list[int]) -> list[np.ndarray]:
    out, k = [], 0
    for q in sizes:
        out.append(vec[k:k + q])
        k += q
    return out


def _regressors(thetas, x, r, omega_n, a_n, p, triangular=True):
    """omega_i and u_d of eq. (66), from the last row up (eta_i holds later u_d without inverse)."""
    M = len(thetas)
    ud = np.zeros(M)
    omegas = [None] * M
    for i in range(M - 1, -1, -1):
        if not triangular:
            eta = []
        elif p:
            eta = [v for j in range(i + 1, M) for v in (*omega_n[j], a_n[j])]
        else:
            eta = list(ud[i + 1:])
        head = list(-omega_n[i]) if p else []
        w = np.array(head + eta + list(x) + list(r), dtype=float)
        omegas[i] = w
        ud[i] = thetas[i][p:] @ w[p:]
    return omegas, ud


def _chains(labels: list[str]) -> dict[str, np.ndarray]:
    """State indices of every filter chain, keyed by the label prefix (``fz1_3`` ...)."""
    out: dict[str, list[int]] = {}
    for k, lab in enumerate(labels):
        if lab.startswith("f"):
            out.setdefault(lab.split("[")[0], []).append(k)
    return {key: np.array(v) for key, v in out.items()}


def _named(labels: list[str], prefix: str) -> np.ndarray:
    return np.array([k for k, lab in enumerate(labels) if lab.startswith(prefix + "[")], dtype=int)


def _filtered(W: np.ndarray, s: float, pcoef: np.ndarray, f: np.ndarray) -> float:
    """p(D)/f(D) [s] from the states W = [w, Dw, ..., D^(n-1) w] of w = 1/f(D) [s]."""
    n = f.size - 1
    low = f[::-1][:n]                                # f_0 .. f_(n-1)
    top = s - low @ W                                # D^n w
    pc = np.trim_zeros(np.asarray(pcoef, float), "f")[::-1]     # p_0, p_1, ...
    assert pc.size <= n + 1
    val = sum(pc[j] * W[j] for j in range(min(pc.size, n)))
    return float(val + (pc[n] * top if pc.size == n + 1 else 0.0))


def _chain_next(W: np.ndarray, s: float, f: np.ndarray) -> np.ndarray:
    """D[W] of the companion chain (derivative, or next state in discrete time)."""
    n = f.size - 1
    out = np.empty(n)
    out[:-1] = W[1:]
    out[-1] = s - f[::-1][:n] @ W
    return out


class Case:
    """A controller with the parameters needed to rebuild its law by hand."""

    def __init__(self, ctrl, *, estimator, xi, filters, M, n, p, signs, gT, gd=None, gL=0.0,
                 gP=0.0, Ds=None, tlo, thi, dlo=None, dhi=None, discrete=False):
        self.__dict__.update(locals())
        del self.__dict__["self"]
        self.sizes = _sizes(M, n, p)
        self.nt = sum(self.sizes)
        lab = list(ctrl.state_labels)
        self.lab = lab
        self.chains = _chains(lab)
        self.iTheta = _named(lab, "Theta")
        self.id = _named(lab, "d")
        self.iL = _named(lab, "thetaL")
        self.iP = np.array([k for k, s in enumerate(lab) if s.startswith("P[")], dtype=int)
        inl = list(ctrl.input_labels)
        self.ie, self.ix, self.ir = (_named(inl, s) for s in ("e", "x", "r"))
        self.io, self.ia = _named(inl, "omegaN"), _named(inl, "aN")


def make_case(rng, xi, M, n, *, estimator, inverse, discrete=False, d_box=None) -> Case:
    p = P_INV if inverse else 0
    sizes = _sizes(M, n, p)
    signs = rng.choice([-1.0, 1.0], size=M)
    gT = [rng.uniform(0.2, 1.8, q) for q in sizes]            # per-entry gains, < 2 / d0 = 2
    box = dict(theta_n_bounds=(TN_LO, TN_HI)) if inverse else {}
    deg = list(xi.degrees)
    if estimator == "ldu":
        filters = []
        for i in range(M):
            ni = max(deg[:i + 1]) + int(rng.integers(0, 2))
            roots = rng.uniform(-0.6, 0.6, ni) if discrete else -rng.uniform(0.5, 3.0, ni)
            filters.append(np.poly(roots))
        gd = rng.uniform(0.2, 1.8, M)
        gL = float(rng.uniform(0.2, 1.8))
        if d_box is None:                            # the default: d_i on its sign side
            dlo, dhi = np.where(signs > 0, 1e-6, -np.inf), np.where(signs > 0, np.inf, -1e-6)
        else:                                        # finite: |d_i| in [lo, hi]
            dlo = np.where(signs > 0, d_box[0], -d_box[1])
            dhi = np.where(signs > 0, d_box[1], -d_box[0])
        ctrl = ldu_adaptive_controller(
            xi, n, signs, n_params=P_INV, inverse=inverse, filters=filters, gamma_theta=gT,
            gamma_L=gL, gamma_d=list(gd), d_bounds=(dlo, dhi),
            d0=np.ones(M) if discrete else None, **box)
        return Case(ctrl, estimator="ldu", xi=xi, filters=[np.asarray(f) for f in filters],
                    M=M, n=n, p=p, signs=signs, gT=gT, gd=gd, gL=gL, tlo=_theta_lo(sizes, p),
                    thi=_theta_hi(sizes, p), dlo=np.asarray(dlo), dhi=np.asarray(dhi),
                    discrete=discrete)
    f = np.poly(-rng.uniform(0.5, 3.0, max(deg) + int(rng.integers(0, 2))))
    gammas = rng.uniform(0.3, 2.0, M)
    gP = float(rng.uniform(0.2, 1.8))
    ctrl = sdu_adaptive_controller(xi, n, signs, gammas=gammas, n_params=P_INV, inverse=inverse,
                                   gamma_theta=gT, gamma_P=gP, common_filter=f, **box)
    return Case(ctrl, estimator="sdu", xi=xi, filters=[f] * M, M=M, n=n, p=p, signs=signs,
                gT=gT, gP=gP, Ds=signs * gammas, tlo=_theta_lo(sizes, p), thi=_theta_hi(sizes, p))


def _theta_lo(sizes, p):
    return np.concatenate([np.r_[TN_LO[:p], np.full(q - p, -np.inf)] for q in sizes])


def _theta_hi(sizes, p):
    return np.concatenate([np.r_[TN_HI[:p], np.full(q - p, np.inf)] for q in sizes])


def expected_output_tracking(c: Case, x: np.ndarray, u: np.ndarray):
    """(outputs, unprojected update, signals) of the law, from the documented formulas."""
    M, p, xi = c.M, c.p, np.asarray(c.xi.coeffs, float)
    theta = np.clip(x[c.iTheta], c.tlo, c.thi)
    thetas = _rows(theta, c.sizes)
    e, xs, r = u[c.ie], u[c.ix], u[c.ir]
    om = u[c.io].reshape(M, p) if p else None
    a = u[c.ia] if p else None
    omegas, ud = _regressors(thetas, xs, r, om, a, p)
    ch = c.chains
    nxt = np.zeros_like(x)
    zetas, chi, ebar, etabar = [], np.zeros(M), np.zeros(M), []
    for i in range(M):
        f = c.filters[i]
        # xi_m rows k filtered by h_i: LDU rows 1..i (row i -> ebar_i, earlier -> etabar_i);
        # SDU row i only.  Chain fe{i}_{m} filters e_m for row i.
        ks = range(i + 1) if c.estimator == "ldu" else [i]
        vals = {}
        for k in ks:
            vals[k] = sum(_filtered(x[ch[f"fe{i}_{m}"]], e[m], xi[k, m], f) for m in range(k + 1))
        ebar[i] = vals[i]
        etabar.append(np.array([vals[k] for k in range(i)]) if c.estimator == "ldu" else None)
        zeta = np.array([x[ch[f"fz{i}_{k}"]][0] for k in range(c.sizes[i])])
        zetas.append(zeta)
        chi[i] = thetas[i] @ zeta - x[ch[f"fc{i}"]][0]
        for m in range(M if c.estimator == "sdu" else i + 1):
            nxt[ch[f"fe{i}_{m}"]] = _chain_next(x[ch[f"fe{i}_{m}"]], e[m], f)
        for k in range(c.sizes[i]):
            nxt[ch[f"fz{i}_{k}"]] = _chain_next(x[ch[f"fz{i}_{k}"]], omegas[i][k], f)
        nxt[ch[f"fc{i}"]] = _chain_next(x[ch[f"fc{i}"]], thetas[i] @ omegas[i], f)
    zz = sum(float(z @ z) for z in zetas)
    if c.estimator == "ldu":
        d = x[c.id]                                  # used as it is (not clipped)
        tl = _rows(x[c.iL], list(range(M)))
        eps = np.array([ebar[i] + tl[i] @ etabar[i] + d[i] * chi[i] for i in range(M)])
        m2 = 1 + zz + chi @ chi + sum(float(v @ v) for v in etabar)
        dTheta = np.concatenate([-c.signs[i] * c.gT[i] * eps[i] * zetas[i] / m2 for i in range(M)])
        nxt[c.iTheta] = dTheta
        nxt[c.id] = -c.gd * eps * chi / m2
        if M > 1:
            nxt[c.iL] = np.concatenate([-c.gL * eps[i] * etabar[i] / m2 for i in range(1, M)])
        sig = dict(etabar=np.concatenate(etabar), d=d, thetaL=x[c.iL])
    else:
        Pm = x[c.iP].reshape(M, M)
        eps = Pm @ ebar + c.Ds * chi
        m2 = 1 + zz + chi @ chi + ebar @ ebar
        nxt[c.iTheta] = np.concatenate([-c.Ds[i] * c.gT[i] * eps[i] * zetas[i] / m2
                                        for i in range(M)])
        nxt[c.iP] = (-c.gP * 0.5 * (np.outer(eps, ebar) + np.outer(ebar, eps)) / m2).ravel()
        sig = dict(P=Pm)
    tn = np.concatenate([t[:p] for t in thetas]) if p else np.zeros(0)
    sig.update(theta=theta, omega=np.concatenate(omegas), ud=ud, zeta=np.concatenate(zetas),
               chi=chi, ebar=ebar, eps=eps, m2=m2)
    return np.concatenate([ud, tn, eps]), nxt, sig


def _proj_spec(c: Case):
    """Indices of the projected estimates with their bounds (Theta and, for LDU, d)."""
    idx = [c.iTheta] + ([c.id] if c.estimator == "ldu" else [])
    lo = [c.tlo] + ([c.dlo] if c.estimator == "ldu" else [])
    hi = [c.thi] + ([c.dhi] if c.estimator == "ldu" else [])
    return np.concatenate(idx), np.concatenate(lo), np.concatenate(hi)


def expected_update(c: Case, x: np.ndarray, raw: np.ndarray) -> tuple[np.ndarray, int, int]:
    """Projected update from the raw one, with counts of the face cases met.

    Continuous time: the component pointing out of the box at (or beyond) a face is zeroed, the
    others pass; counts (outward zeroed, inward kept at a face).  Discrete time: the next
    estimate ``est + g`` is clipped into the box; counts (clipped entries, 0).
    """
    idx, lo, hi = _proj_spec(c)
    out = raw.copy()
    if c.discrete:
        # the estimates in use: Theta clipped to its box, d and theta_L as they are
        est = x.copy()
        est[c.iTheta] = np.clip(x[c.iTheta], c.tlo, c.thi)
        est_idx = np.concatenate([idx, c.iL])
        out[est_idx] = est[est_idx] + raw[est_idx]
        clipped = int(np.count_nonzero((out[idx] < lo) | (out[idx] > hi)))
        out[idx] = np.clip(out[idx], lo, hi)
        return out, clipped, 0
    outward = inward = 0
    for j, l_, h_ in zip(idx, lo, hi, strict=True):
        at_lo, at_hi = x[j] <= l_, x[j] >= h_
        if (at_lo and raw[j] < 0) or (at_hi and raw[j] > 0):
            out[j] = 0.0
            outward += 1
        elif (at_lo and raw[j] > 0) or (at_hi and raw[j] < 0):
            inward += 1
    return out, outward, inward


def random_state(rng, c: Case, face: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Controller state (estimates in the box; ``face``: many on or beyond a bound) and input."""
    ctrl = c.ctrl
    x = rng.standard_normal(ctrl.nstates)
    x[c.iTheta] = rng.standard_normal(c.nt)
    tn = np.isfinite(c.tlo)
    x[c.iTheta[tn]] = rng.uniform(c.tlo[tn], np.where(np.isfinite(c.thi), c.thi, 2.0)[tn])
    if c.estimator == "ldu":
        x[c.id] = c.signs * rng.uniform(0.3, 2.0, c.M)
    else:
        S = rng.standard_normal((c.M, c.M))
        x[c.iP] = (S + S.T + 3 * np.eye(c.M)).ravel()
    if face:
        idx, lo, hi = _proj_spec(c)
        for j, l_, h_ in zip(idx, lo, hi, strict=True):
            faces = [v for v in (l_, h_) if np.isfinite(v)]
            if not faces or rng.random() < 0.2:
                continue
            b = faces[int(rng.integers(len(faces)))]
            beyond = rng.choice([0.0, 0.0, 0.3]) * (1 if b == h_ else -1)
            x[j] = b + beyond
    u = rng.standard_normal(ctrl.ninputs)
    if c.p:
        u[c.io] = np.abs(u[c.io])                 # dead-zone regressor entries are >= 0
    return x, u


@st.composite
def interactors(draw, M, discrete=False):
    seed = draw(st.integers(0, 2**31 - 1))
    return interactor(random_square_plant(seed, M, discrete, minimum_phase=False))


_SETTINGS = dict(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# --------------------------------------------------------------------------------------------
# 1. error-model identities along simulated trajectories


def _loop_signal(loop, resp, name):
    return resp.outputs[[k for k, lab in enumerate(loop.output_labels)
                         if lab.startswith(name + "[")]]


def _controller_states(loop, ctrl, resp):
    off = sum(s.nstates for s in loop.syslist[:loop.syslist.index(ctrl)])
    return resp.states[off:off + ctrl.nstates]


def _design(P, xi, estimator, th, gammas, initial, theta_n0, discrete):
    M = P.ninputs
    frozen = dict(gamma_theta=0.0)
    if estimator == "ldu":
        true = ldu_parameters(P, xi, theta_n=th)
        extra = dict(d0=2 * np.abs(true.d)) if discrete else {}
        signs = np.sign(true.d)

        def ctrl(init):
            return ldu_adaptive_controller(
                xi, P.nstates, signs, inverse=th is not None, initial=init, theta_n0=theta_n0,
                gamma_L=0.0, gamma_d=0.0, **frozen, **extra)
    else:
        true = sdu_parameters(P, xi, theta_n=th, gammas=gammas)
        signs = np.sign(np.diag(true.Ds))

        def ctrl(init):
            return sdu_adaptive_controller(
                xi, P.nstates, signs, gammas=gammas, inverse=th is not None, initial=init,
                theta_n0=theta_n0, gamma_P=0.0, **frozen)
    assert M == len(signs)
    return true, ctrl(true if initial is None else initial(true))


@pytest.mark.parametrize("M,seed", [(1, 0), (2, 12), (3, 13)])   # non-diagonal xi_m at M >= 2
@pytest.mark.parametrize("estimator,inverse,discrete", [
    ("ldu", True, False), ("ldu", False, False), ("ldu", True, True), ("ldu", False, True),
    ("sdu", True, False), ("sdu", False, False)])
def test_error_model_identities_along_trajectories(M, seed, estimator, inverse, discrete):
    """Frozen at the matching values (dead-zone exactly inverted): eps = 0 and e = 0.  Frozen at
    wrong values with d_N = 0: LDU ``eps_i = theta~_L,i^T etabar_i + d*_i Theta~_i^T zeta_i``,
    SDU ``eps = P~ ebar + D_s Theta~^T zeta`` (chi = 0 for frozen estimates), while e != 0."""
    P = random_square_plant(seed, M, discrete)
    xi = interactor(P)
    Wm = xi.reference_model()
    dt = P.dt if discrete else 0
    rng = np.random.default_rng(seed)
    T = np.arange(100) * dt if discrete else np.linspace(0.0, 5.0, 101)
    r = np.vstack([np.sin((0.4 + 0.3 * i) * T + i) + 0.5 * np.sin(1.3 * T) for i in range(M)])
    kw = {} if discrete else dict(rtol=1e-10, atol=1e-12)
    gammas = rng.uniform(0.3, 2.0, M)
    mr, ml = rng.uniform(0.7, 1.3, M), rng.uniform(0.7, 1.3, M)
    br, bl = rng.uniform(0.02, 0.05, M), -rng.uniform(0.02, 0.05, M)
    blocks = {}
    # (a) the known-parameter loop: the matching controller with the exact inverse
    if inverse:
        th = np.column_stack([mr, mr * br, ml, ml * bl])
        blocks = dict(nonlinearity=deadzone(mr, ml, br, bl, dt=dt),
                      inverse=adaptive_deadzone_inverse(M, dt=dt))
    true, ctrl = _design(P, xi, estimator, th if inverse else None, gammas, None,
                         th if inverse else None, discrete)
    loop = closed_loop(P, ctrl, Wm, **blocks)
    resp = simulate_loop(loop, T, r, **kw)
    ym = _loop_signal(loop, resp, "y_m")
    scale = np.abs(ym).max()
    assert scale > 0.05
    if inverse:
        v = _loop_signal(loop, resp, "v")
        assert np.abs(v).max() > 2 * br.max()                   # the dead-zones are crossed
    assert np.abs(_loop_signal(loop, resp, "e")).max() < 1e-8 * scale
    assert np.abs(_loop_signal(loop, resp, "eps")).max() < 1e-8 * scale

    # (b) wrong frozen estimates, d_N = 0 (dead-zone without break points)
    def perturbed(tr):
        Theta = [t + 0.05 * rng.standard_normal(t.size) for t in tr.Theta]
        if inverse:
            for t in Theta:
                t[:P_INV] = [1.0, 0.03, 1.0, -0.04]
        if estimator == "ldu":
            return replace(tr, Theta=Theta, d=tr.d * 1.2, thetaL=[t + 0.3 for t in tr.thetaL])
        S = 0.1 * rng.standard_normal((M, M))
        return replace(tr, Theta=Theta, P=tr.P + S + S.T)

    if inverse:
        th0 = np.column_stack([mr, 0 * mr, ml, 0 * ml])
        blocks = dict(nonlinearity=deadzone(mr, ml, 0, 0, dt=dt),
                      inverse=adaptive_deadzone_inverse(M, dt=dt))
    true, ctrl = _design(P, xi, estimator, th0 if inverse else None, gammas, perturbed, None,
                         discrete)
    loop = closed_loop(P, ctrl, Wm, **blocks)
    resp = simulate_loop(loop, T, r, **kw)
    xc = _controller_states(loop, ctrl, resp)
    e = _loop_signal(loop, resp, "e")
    eps = _loop_signal(loop, resp, "eps")
    law = ctrl.law
    rows = np.repeat(np.arange(M), [t.size for t in true.Theta])
    thstar = np.concatenate(true.Theta)
    pred = np.zeros_like(eps)
    u = np.zeros(ctrl.ninputs)
    ie = _named(list(ctrl.input_labels), "e")
    for k in range(T.size):
        u[ie] = e[:, k]
        sig = law.signals(xc[:, k], u)                  # zeta, etabar, ebar of the filters
        tz = np.bincount(rows, (sig["theta"] - thstar) * sig["zeta"], minlength=M)
        np.testing.assert_allclose(sig["chi"], 0.0, atol=1e-9 * (1 + np.abs(sig["zeta"]).max()))
        if estimator == "ldu":
            pred[:, k] = true.d * tz
            j = 0
            for i in range(1, M):
                tl = sig["thetaL"][j:j + i] - true.thetaL[i]
                pred[i, k] += tl @ sig["etabar"][j:j + i]
                j += i
        else:
            pred[:, k] = (sig["P"] - true.P) @ sig["ebar"] + np.diag(true.Ds) * tz
    assert np.abs(e).max() > 1e-3 * scale              # a non-trivial tracking error ...
    assert np.abs(eps).max() > 1e-4 * scale
    np.testing.assert_allclose(eps, pred, rtol=1e-7,   # ... predicted by the error model
                               atol=1e-8 * max(1.0, np.abs(eps).max()))


# --------------------------------------------------------------------------------------------
# 2. outfcn / updfcn against the documented formulas at random states


@pytest.mark.parametrize("M", [1, 2, 3])
@pytest.mark.parametrize("estimator,inverse,discrete", [
    ("ldu", True, False), ("ldu", False, False), ("ldu", True, True), ("ldu", False, True),
    ("sdu", True, False), ("sdu", False, False)])
@settings(**_SETTINGS)
@given(seed=st.integers(0, 2**31 - 1), data=st.data())
def test_output_tracking_law_matches_documented_formulas(M, estimator, inverse, discrete, seed,
                                                         data):
    """u_d = Theta_i^T omega_i (without theta_Ni), eps, m^2 and every state update, per row."""
    xi = data.draw(interactors(M, discrete))
    rng = np.random.default_rng(seed)
    n = M + 2
    c = make_case(rng, xi, M, n, estimator=estimator, inverse=inverse, discrete=discrete)
    law = c.ctrl.law
    for _ in range(3):
        x, u = random_state(rng, c)
        y_exp, raw, sig = expected_output_tracking(c, x, u)
        np.testing.assert_allclose(c.ctrl.output(0.0, x, u), y_exp, rtol=1e-10, atol=1e-10)
        upd_exp, _, _ = expected_update(c, x, raw)
        np.testing.assert_allclose(c.ctrl.dynamics(0.0, x, u), upd_exp, rtol=1e-10, atol=1e-10)
        got = law.signals(x, u)
        for key in ("theta", "omega", "ud", "zeta", "chi", "ebar", "eps"):
            np.testing.assert_allclose(got[key], sig[key], rtol=1e-10, atol=1e-10, err_msg=key)
        assert got["m2"] == pytest.approx(sig["m2"], rel=1e-12)
        if estimator == "ldu":
            np.testing.assert_allclose(got["etabar"], sig["etabar"], rtol=1e-10, atol=1e-10)
        # the update law from the returned pieces: Theta' = -s_i Gamma_i eps_i zeta_i / m^2
        gain = (c.signs if estimator == "ldu" else c.Ds)
        rows = np.repeat(np.arange(M), c.sizes)
        g = -gain[rows] * np.concatenate(c.gT) * got["eps"][rows] * got["zeta"] / got["m2"]
        np.testing.assert_allclose(raw[c.iTheta], g, rtol=1e-10, atol=1e-12)


# --------------------------------------------------------------------------------------------
# 3. box projection at the faces (theta_bounds and, LDU, d_bounds)


@pytest.mark.parametrize("M", [1, 2, 3])
@pytest.mark.parametrize("estimator,discrete", [("ldu", False), ("ldu", True), ("sdu", False)])
@settings(**_SETTINGS)
@given(seed=st.integers(0, 2**31 - 1), data=st.data())
def test_output_tracking_projection_at_faces(M, estimator, discrete, seed, data):
    """Estimates on and beyond the bounds: outward derivative zero, inward unchanged, and in
    discrete time the next estimate clipped into the box."""
    xi = data.draw(interactors(M, discrete))
    rng = np.random.default_rng(seed)
    c = make_case(rng, xi, M, M + 2, estimator=estimator, inverse=True, discrete=discrete,
                  d_box=(0.5, 2.0))
    idx, lo, hi = _proj_spec(c)
    counts = np.zeros(2, dtype=int)
    for _ in range(8):
        x, u = random_state(rng, c, face=True)
        y_exp, raw, _ = expected_output_tracking(c, x, u)
        np.testing.assert_allclose(c.ctrl.output(0.0, x, u), y_exp, rtol=1e-10, atol=1e-10)
        upd_exp, a, b = expected_update(c, x, raw)
        counts += (a, b)
        got = c.ctrl.dynamics(0.0, x, u)
        np.testing.assert_allclose(got, upd_exp, rtol=1e-10, atol=1e-12)
        if discrete:
            assert np.all(got[idx] >= lo) and np.all(got[idx] <= hi)
        else:
            outward = ((x[idx] <= lo) & (raw[idx] < 0)) | ((x[idx] >= hi) & (raw[idx] > 0))
            assert np.all(got[idx][outward] == 0.0)
            np.testing.assert_allclose(got[idx][~outward], raw[idx][~outward], rtol=1e-10,
                                       atol=1e-12)
    assert counts[0] > 0                         # outward components met (clipped: discrete)
    if not discrete:
        assert counts[1] > 0                     # inward components at a face met


# --------------------------------------------------------------------------------------------
# 4. state-tracking laws


def _stable(rng, n):
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    return A - (np.abs(np.linalg.eigvals(A)).max() + 0.5) * np.eye(n)


def _state_case(rng, M, design, inverse, bounds):
    n = M + 2
    Am = _stable(rng, n)
    p = P_INV if inverse else 0
    box = dict(theta_n_bounds=bounds) if inverse else {}
    Pl = solve_continuous_lyapunov(Am.T, -np.eye(n))       # P A_m + A_m^T P = -I
    if design == "unknown":
        Bm = rng.standard_normal((n, M))
        L0 = np.eye(M) + np.tril(rng.standard_normal((M, M)), -1)
        signs = rng.choice([-1.0, 1.0], size=M)
        sizes = _sizes(M, n, p)
        gT = [rng.uniform(0.2, 3.0, q) for q in sizes]
        ctrl = state_tracking_adaptive_controller(Am, Bm, L0, signs, n_params=P_INV,
                                                  inverse=inverse, gamma_theta=gT, **box)
        G = (Bm @ L0).T @ Pl
        triangular = True
    else:
        B = rng.standard_normal((n, M))
        A = Am - B @ rng.standard_normal((M, n))
        K2 = rng.standard_normal((M, M)) + 2 * np.eye(M)
        gamma = float(rng.uniform(0.2, 3.0))
        ctrl = state_tracking_known_controller(A, B, Am, B @ K2, n_params=P_INV, gamma=gamma,
                                               **box)
        sizes = _sizes(M, n, p, triangular=False)
        gT = [np.r_[np.full(p, gamma), np.zeros(q - p)] for q in sizes]
        signs, G, triangular = np.ones(M), B.T @ Pl, False
    np.testing.assert_allclose(ctrl.P, Pl, rtol=1e-8, atol=1e-10)
    lo = np.concatenate([np.r_[np.asarray(bounds[0])[:p] if p else [], np.full(q - p, -np.inf)]
                         for q in sizes])
    hi = np.concatenate([np.r_[np.asarray(bounds[1])[:p] if p else [], np.full(q - p, np.inf)]
                         for q in sizes])
    return dict(ctrl=ctrl, n=n, p=p, M=M, sizes=sizes, gT=np.concatenate(gT), signs=signs, G=G,
                triangular=triangular, lo=lo, hi=hi)


def _expected_state(c, x, u):
    M, p = c["M"], c["p"]
    inl = list(c["ctrl"].input_labels)
    ex, xs, r = (u[_named(inl, s)] for s in ("ex", "x", "r"))
    om = u[_named(inl, "omegaN")].reshape(M, p) if p else None
    a = u[_named(inl, "aN")] if p else None
    theta = np.clip(x, c["lo"], c["hi"])
    thetas = _rows(theta, c["sizes"])
    omegas, ud = _regressors(thetas, xs, r, om, a, p, c["triangular"])
    ebar = c["G"] @ ex
    rows = np.repeat(np.arange(M), c["sizes"])
    raw = -c["signs"][rows] * c["gT"] * ebar[rows] * np.concatenate(omegas)
    tn = np.concatenate([t[:p] for t in thetas]) if p else np.zeros(0)
    return np.concatenate([ud, tn, ebar]), raw


@pytest.mark.parametrize("M", [1, 3])
@pytest.mark.parametrize("design,inverse", [("unknown", True), ("unknown", False),
                                            ("known", True)])
@settings(**_SETTINGS)
@given(seed=st.integers(0, 2**31 - 1))
def test_state_tracking_law_formulas_and_faces(M, design, inverse, seed):
    """u_d of controller (111), ebar = G e_x, Theta_i' = -s_i Gamma_i ebar_i omega_i and the box
    projection of the theta_N laws at (and beyond) the faces."""
    rng = np.random.default_rng(seed)
    bounds = ([0.05, 0.0, 0.05, -1.0], [3.0, 1.0, 3.0, 0.0])
    c = _state_case(rng, M, design, inverse, bounds)
    ctrl = c["ctrl"]
    lo, hi = c["lo"], c["hi"]
    bounded = np.isfinite(lo)
    counts = np.zeros(2, dtype=int)
    for k in range(8):
        x = rng.standard_normal(ctrl.nstates)
        x[bounded] = rng.uniform(lo[bounded], np.minimum(hi[bounded], 2.0))
        face = k % 2 == 1 and inverse
        if face:                                  # on a face or 0.3 beyond it
            pick = bounded & (rng.random(x.size) < 0.8)
            up = rng.random(x.size) < 0.5
            off = rng.choice([0.0, 0.3], size=x.size)
            x[pick & up] = hi[pick & up] + off[pick & up]
            x[pick & ~up] = lo[pick & ~up] - off[pick & ~up]
        u = rng.standard_normal(ctrl.ninputs)
        y_exp, raw = _expected_state(c, x, u)
        np.testing.assert_allclose(ctrl.output(0.0, x, u), y_exp, rtol=1e-10, atol=1e-10)
        outward = ((x <= lo) & (raw < 0)) | ((x >= hi) & (raw > 0))
        inward = ((x <= lo) & (raw > 0)) | ((x >= hi) & (raw < 0))
        counts += (np.count_nonzero(outward), np.count_nonzero(inward))
        got = ctrl.dynamics(0.0, x, u)
        np.testing.assert_allclose(got, np.where(outward, 0.0, raw), rtol=1e-10, atol=1e-12)
        assert np.all(got[outward] == 0.0)
        if not face:
            assert not np.any(outward)
    if inverse:
        assert counts[0] > 0 and counts[1] > 0
