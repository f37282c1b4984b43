"""Projection (85)-(91) along simulated LDU loops: estimates started at and beyond the faces of
their box stay in it (continuous and discrete time), while the unprojected law points outwards.

The estimates in use are the box projection of the integrator states (``thetaN`` and the
controller's ``Theta``), so they never leave the box.  In continuous time the states
themselves can still leave it by the overshoot of one solver step, and with the large default
inverse gains (``Gamma ~ 1e6`` for the aircraft) an entry can cross the whole box in one step
when the tracking error is large; such a state is then held outside until its rate points
back in (windup), which this test shows but does not bound.
"""

import numpy as np
import pytest

from adaptctl.analysis import initial_state
from adaptctl.blocks import deadzone
from adaptctl.mrac import design_mrac
from adaptctl.mrac.closed_loop import simulate_loop
from adaptctl.plants import aircraft_lateral

TOL = 1e-9
BIAS = -0.15            # input disturbance the adaptive inverse and controller try to absorb


def _setup(dt):
    P = aircraft_lateral(outputs=("psi", "phi"), dt=dt)
    des = design_mrac(P, nonlinearity="deadzone", signal_scale=0.08)
    loop = des.closed_loop(P, deadzone([0.8, 1.2], [1.15, 0.85], [0.04, 0.06], [-0.06, -0.035],
                                       dt=dt or 0))
    labels = list(loop.state_labels)
    name = des.controller.name
    th_idx = [labels.index(f"{name}_Theta[{k}]") for k in range(des.bounds["theta"][0].size)]
    d_idx = [labels.index(f"{name}_d[{i}]") for i in range(2)]
    return des, loop, np.array(th_idx), np.array(d_idx)


def _faces(lo, hi, beyond):
    """Every other entry on its upper face, the rest on the lower one, pushed ``beyond`` out."""
    width = hi - lo
    x = np.where(np.arange(lo.size) % 2 == 0, hi + beyond * width, lo - beyond * width)
    return x


@pytest.mark.parametrize("dt", [None, 0.5], ids=["continuous", "discrete"])
@pytest.mark.parametrize("beyond", [0.0, 0.25], ids=["at-faces", "beyond-faces"])
def test_ldu_estimates_stay_in_their_box(dt, beyond):
    des, loop, th_idx, d_idx = _setup(dt)
    th_lo, th_hi = des.bounds["theta"]
    d_lo, d_hi = des.bounds["d"]
    X0 = initial_state(loop)
    X0[th_idx] = _faces(th_lo, th_hi, beyond)
    X0[d_idx] = _faces(d_lo, d_hi, beyond)
    law = des.controller.law
    step = 0.5 if dt else 0.05
    T = np.arange(0.0, (20.0 if dt else 4.0) + step / 2, step)
    r = 0.02 * np.vstack([np.sin(0.4 * T), np.sin(0.3 * T)])
    w = np.full((2, T.size), BIAS)
    resp = simulate_loop(loop, T, r, w, X0=X0, step=None if dt else 0.02)
    th = resp.states[th_idx]
    d = resp.states[d_idx]
    used = resp.outputs[[resp.output_labels.index(f"thetaN[{k}]") for k in range(8)]]
    tn = law.s.theta_n_index()
    # the estimates in use (thetaN, outputs of the controller) are always in the box
    assert np.all(used >= th_lo[tn, None] - TOL) and np.all(used <= th_hi[tn, None] + TOL)
    out = np.maximum(th - th_hi[:, None], th_lo[:, None] - th)
    d_out = np.maximum(d - d_hi[:, None], d_lo[:, None] - d)
    if dt:
        # discrete: the increment (85)-(87) is projected onto the box at every step
        assert np.all(out[:, 1:] <= TOL) and np.all(d_out[:, 1:] <= TOL)
    else:
        # continuous: the outward rate is removed at (and beyond) a face, so an entry started
        # outside never moves further out before it has come back into the box; entries
        # started at a face leave the box by at most the overshoot of one RK4 step (h = 0.02 s)
        # when they cross to the other face (under 1 % of the box width here)
        width = (th_hi - th_lo)[:, None]
        for x, lo, hi in ((th, th_lo, th_hi), (d, d_lo, d_hi)):
            upper = (np.arange(lo.size) % 2 == 0)[:, None]
            inside = np.where(upper, x < hi[:, None], x > lo[:, None])
            before = np.cumsum(inside, axis=1) == 0      # still beyond its starting face
            tol = 0.01 * (hi - lo)[:, None]
            further = np.where(upper, x > x[:, :1] + tol, x < x[:, :1] - tol)
            assert not np.any(before & further)
        if beyond == 0.0:
            assert np.all(out <= 0.01 * width)
            assert np.all(d_out <= 0.01 * (d_hi - d_lo)[:, None])
    # the run is not trivial: inverse estimates in use sit on a face for part of the run, and
    # entries leave their starting face
    lo_n, hi_n = th_lo[tn, None], th_hi[tn, None]
    on_face = np.isclose(used, lo_n, atol=1e-12) | np.isclose(used, hi_n, atol=1e-12)
    assert on_face[:, T.size // 2:].any()
    assert np.any(np.abs(th[:, -1] - th[:, 0]) > 1e-3)


@pytest.mark.parametrize("dt", [None, 0.5], ids=["continuous", "discrete"])
def test_unprojected_law_would_leave_the_box(dt):
    """Same start at the faces: the raw gradient of (86) points outwards at some faces."""
    des, _, _, _ = _setup(dt)
    th_lo, th_hi = des.bounds["theta"]
    law = des.controller.law
    x = des.controller.x0.copy()
    nt = law.n_theta
    x[:nt] = _faces(th_lo, th_hi, 0.0)
    x[law.n_est:] = 0.1 * np.random.default_rng(0).standard_normal(law.nstates - law.n_est)
    u = np.zeros(des.controller.ninputs)
    labels = list(des.controller.input_labels)
    u[[labels.index(f"e[{i}]") for i in range(2)]] = [0.01, -0.02]
    u[[labels.index(f"aN[{i}]") for i in range(2)]] = [BIAS, BIAS]
    sig = law.signals(x, u)
    m2 = np.asarray(sig["m2"])                 # one per row with the per-row normalisation
    raw = -law.law_gain * sig["eps"][law.plan.row_of] * sig["zeta"] / (
        m2[law.plan.row_of] if m2.ndim else m2)
    upper = np.arange(nt) % 2 == 0
    outward = np.where(upper, raw > 0, raw < 0) & (raw != 0)
    nxt = law.updfcn(0.0, x, u)
    if dt:
        assert np.all(nxt[:nt] <= th_hi + TOL) and np.all(nxt[:nt] >= th_lo - TOL)
    else:
        assert np.all(np.where(upper, nxt[:nt] <= 0, nxt[:nt] >= 0)[outward])
    assert outward.any()
