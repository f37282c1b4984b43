"""Hand-written numba model of the aircraft-mrac closed loop: the baseline of the numba engine.

The loop of ``adaptctl.scenarios.aircraft_mrac`` (747 lateral plant, LDU adaptive controller
with adaptive dead-zone inverse, dead-zones, reference model) written as one njit right-hand
side by hand, the signal routing spelled out (two controller/inverse passes settle the
``ud <-> (omegaN, aN)`` coupling, as in ``benchmarks/simulate.py``), integrated by a hand-written
njit RK4 with the scenario's step and linear interpolation at the time points. The blocks' own
arithmetic is the library's kernels (``mrac.kernels``, ``blocks.kernels``): what the engine adds
on top of them (generated wiring, the generic settle loop, the generic integrators) is what
``vs_hand`` measures.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from analysis.simulation.kernels import kernel_of
from blocks.kernels import adaptive_deadzone_inverse_output, deadzone_output
from mrac.kernels import output_tracking_output, output_tracking_update

EMPTY = np.zeros(0)


@njit(cache=True)
def _signals(t, x, rw, A, B, C, Am, Bm, Cm, cp, ip, dp):
    xp, xc, xm = x[0:5], x[5:99], x[99:103]
    y = C @ xp
    e = y[0:2] - Cm @ xm
    cin = np.zeros(19)
    cin[0:2] = e
    cin[2:7] = xp
    cin[7:9] = rw[0:2]
    empty = np.zeros(0)
    cy = np.empty(12)
    iy = np.empty(12)
    for _ in range(2):                      # ud <-> (omegaN, aN): two passes settle it
        cy = output_tracking_output(t, xc, cin, cp)
        iy = adaptive_deadzone_inverse_output(t, empty, cy[0:10], ip)
        cin[9:19] = iy[2:12]
    u = deadzone_output(t, empty, iy[0:2], dp)
    return y, e, cin, cy, iy, u


@njit(cache=True)
def _rhs(t, x, rw, A, B, C, Am, Bm, Cm, cp, ip, dp):
    xp, xc, xm = x[0:5], x[5:99], x[99:103]
    _, _, cin, _, _, u = _signals(t, x, rw, A, B, C, Am, Bm, Cm, cp, ip, dp)
    dx = np.empty(103)
    uw = np.empty(4)
    uw[0:2] = u
    uw[2:4] = rw[2:4]
    dx[0:5] = A @ xp + B @ uw
    dx[5:99] = output_tracking_update(t, xc, cin, cp)
    dx[99:103] = Am @ xm + Bm @ rw[0:2]
    return dx


@njit(cache=True)
def _u(T, UT, t):
    idx = min(max(np.searchsorted(T, t), 1), T.size - 1)
    a = (t - T[idx - 1]) / (T[idx] - T[idx - 1])
    return UT[idx - 1] * (1.0 - a) + UT[idx] * a


@njit(cache=True)
def simulate_hand(T, UT, x0, h, A, B, C, Am, Bm, Cm, cp, ip, dp):
    """States and outputs at the times ``T``; RK4 of step ``h``."""
    X = np.empty((103, T.size))
    Y = np.empty((22, T.size))
    t, y = T[0], x0.copy()
    k = 0
    while k < T.size and T[k] <= t:
        X[:, k] = y
        k += 1
    while t < T[-1]:
        hh = min(h, T[-1] - t)
        k1 = _rhs(t, y, _u(T, UT, t), A, B, C, Am, Bm, Cm, cp, ip, dp)
        k2 = _rhs(t + hh / 2, y + hh / 2 * k1, _u(T, UT, t + hh / 2), A, B, C, Am, Bm, Cm,
                  cp, ip, dp)
        k3 = _rhs(t + hh / 2, y + hh / 2 * k2, _u(T, UT, t + hh / 2), A, B, C, Am, Bm, Cm,
                  cp, ip, dp)
        k4 = _rhs(t + hh, y + hh * k3, _u(T, UT, t + hh), A, B, C, Am, Bm, Cm, cp, ip, dp)
        y_new = y + hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        while k < T.size and T[k] <= t + hh:
            X[:, k] = y + (T[k] - t) / hh * (y_new - y)
            k += 1
        t, y = t + hh, y_new
    for k in range(T.size):
        yy, e, _, cy, iy, u = _signals(T[k], X[:, k], UT[k], A, B, C, Am, Bm, Cm, cp, ip, dp)
        Y[0:2, k] = yy[0:2]
        Y[2:4, k] = Cm @ X[99:103, k]
        Y[4:6, k] = e
        Y[6:8, k] = iy[0:2]
        Y[8:10, k] = u
        Y[10:22, k] = cy
    return X, Y


def aircraft_mrac_hand(problem, step):
    """``run()`` of the hand model of ``problem`` (a ``simulation_problem`` of aircraft-mrac):
    returns ``(states, outputs)`` at its time points."""
    loop = problem["sys"]
    blk = {s.name: s for s in loop.syslist}
    plant, ctrl, ref = blk["plant"], blk["ldu_controller"], blk["reference_model"]
    assert [s.nstates for s in loop.syslist] == [5, 94, 4, 0, 0, 0]
    mats = [np.ascontiguousarray(m, dtype=float) for m in
            (plant.A, plant.B, plant.C, ref.A, ref.B, ref.C)]
    mats[2] = np.ascontiguousarray(mats[2][:2])          # y = C x (the x outputs are x)
    cp = kernel_of(ctrl).params
    ip = kernel_of(blk["adaptive_deadzone_inverse"]).params
    dp = kernel_of(blk.get("deadzone", blk.get("actuator"))).params   # the dead-zone actuator
    T = np.ascontiguousarray(problem["timepts"], dtype=float)
    UT = np.ascontiguousarray(np.asarray(problem["inputs"], dtype=float).T)
    x0 = np.ascontiguousarray(problem["X0"], dtype=float)

    def run(dp=dp):
        return simulate_hand(T, UT, x0, step, *mats, cp, ip, dp)
    return run
