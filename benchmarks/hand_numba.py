"""Hand-written numba model of the aircraft-mrac closed loop: the baseline of the numba engine.

The loop of ``adaptctl.scenarios.aircraft_mrac`` (747 lateral plant, LDU adaptive controller
with adaptive dead-zone inverse, dead-zones, reference model) written as one njit right-hand
side by hand, the signal routing spelled out (two controller/inverse passes settle the
``ud <-> (omegaN, aN)`` coupling, as in ``benchmarks/simulate.py``), integrated by a hand-written
njit RK4 with the scenario's step and linear interpolation at the time points. The blocks' own
arithmetic is the library's kernels in their in-place forms (``adaptctl.mrac.kernels``,
``adaptctl.blocks.deadzone``); every buffer (signals, kernel scratch, RK4 stages) is allocated once
per simulation. What the engine adds on top of the kernels (generated wiring, the generic settle
loop, the generic integrators) is what ``vs_hand`` measures.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.blocks.deadzone import adaptive_deadzone_inverse_output_into, deadzone_output_into
from adaptctl.mrac.kernels import output_tracking_output_into, output_tracking_update_into

NX = 103


@njit(cache=True)
def _signals(t, x, rw, C, Cm, cp, ip, dp, cin, cy, iy, u, w):
    """Controller inputs ``cin``, controller and inverse outputs ``cy``, ``iy``, actuator ``u``."""
    xc = x[5:99]
    empty = x[0:0]
    for i in range(2):
        a = 0.0
        for j in range(5):
            a += C[i, j] * x[j]
        b = 0.0
        for j in range(4):
            b += Cm[i, j] * x[99 + j]
        cin[i] = a - b
    cin[2:7] = x[0:5]
    cin[7:9] = rw[0:2]
    cin[9:19] = 0.0
    for _ in range(2):                      # ud <-> (omegaN, aN): two passes settle it
        output_tracking_output_into(t, xc, cin, cp, cy, w)
        adaptive_deadzone_inverse_output_into(t, empty, cy[0:10], ip, iy, w)
        cin[9:19] = iy[2:12]
    deadzone_output_into(t, empty, iy[0:2], dp, u, w)


@njit(cache=True)
def _rhs(t, x, rw, A, B, C, Am, Bm, Cm, cp, ip, dp, dx, cin, cy, iy, u, w):
    _signals(t, x, rw, C, Cm, cp, ip, dp, cin, cy, iy, u, w)
    for i in range(5):
        a = 0.0
        for j in range(5):
            a += A[i, j] * x[j]
        dx[i] = a + (B[i, 0] * u[0] + B[i, 1] * u[1] + B[i, 2] * rw[2] + B[i, 3] * rw[3])
    output_tracking_update_into(t, x[5:99], cin, cp, dx[5:99], w)
    for i in range(4):
        a = 0.0
        for j in range(4):
            a += Am[i, j] * x[99 + j]
        dx[99 + i] = a + (Bm[i, 0] * rw[0] + Bm[i, 1] * rw[1])


@njit(cache=True)
def _u(T, UT, t, out):
    idx = min(max(np.searchsorted(T, t), 1), T.size - 1)
    a = (t - T[idx - 1]) / (T[idx] - T[idx - 1])
    for i in range(out.size):
        out[i] = UT[idx - 1, i] * (1.0 - a) + UT[idx, i] * a


@njit(cache=True)
def simulate_hand(T, UT, x0, h, A, B, C, Am, Bm, Cm, cp, ip, dp, nwork):
    """States and outputs at the times ``T``; RK4 of step ``h``."""
    X = np.empty((NX, T.size))
    Y = np.empty((22, T.size))
    K = np.empty((4, NX))
    ys = np.empty(NX)
    rw = np.empty(UT.shape[1])
    cin, cy, iy, u, w = np.empty(19), np.empty(12), np.empty(12), np.empty(2), np.empty(nwork)
    t, y = T[0], x0.copy()
    k = 0
    while k < T.size and T[k] <= t:
        X[:, k] = y
        k += 1
    while t < T[-1]:
        hh = min(h, T[-1] - t)
        for s in range(4):
            c = 0.0 if s == 0 else (hh / 2 if s < 3 else hh)
            if s == 0:
                ys[:] = y
            else:
                for i in range(NX):
                    ys[i] = y[i] + c * K[s - 1, i]
            _u(T, UT, t + c, rw)
            _rhs(t + c, ys, rw, A, B, C, Am, Bm, Cm, cp, ip, dp, K[s], cin, cy, iy, u, w)
        y_new = np.empty(NX)
        for i in range(NX):
            y_new[i] = y[i] + hh / 6 * (K[0, i] + 2 * K[1, i] + 2 * K[2, i] + K[3, i])
        while k < T.size and T[k] <= t + hh:
            X[:, k] = y + (T[k] - t) / hh * (y_new - y)
            k += 1
        t, y = t + hh, y_new
    for k in range(T.size):
        xk = np.ascontiguousarray(X[:, k])
        _signals(T[k], xk, UT[k], C, Cm, cp, ip, dp, cin, cy, iy, u, w)
        Y[0:2, k] = C[0:2] @ xk[0:5]
        Y[2:4, k] = Cm @ xk[99:103]
        Y[4:6, k] = cin[0:2]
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
    kc = kernel_of(ctrl)
    cp = kc.params
    ip = kernel_of(blk["adaptive_deadzone_inverse"]).params
    dp = kernel_of(blk["actuator"]).params
    T = np.ascontiguousarray(problem["timepts"], dtype=float)
    UT = np.ascontiguousarray(np.asarray(problem["inputs"], dtype=float).T)
    x0 = np.ascontiguousarray(problem["X0"], dtype=float)

    def run(dp=dp):
        return simulate_hand(T, UT, x0, step, *mats, cp, ip, dp, max(kc.work_size, 1))
    return run
