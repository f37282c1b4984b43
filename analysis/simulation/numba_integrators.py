"""Compiled integrators of the numba engine: fixed-step RK4, Dormand-Prince RK45, discrete steps.

The loops are written as source templates over the names ``rhs``, ``signals_all``, ``wout`` and
``finish`` of one generated module (each taking the tuple ``P`` of the blocks' parameter
vectors last) (:mod:`adaptctl.analysis.simulation.numba_codegen` appends them to
the fused right-hand side), so numba compiles each loop with the right-hand side inlined and
caches it with the rest of the module. They reproduce, operation for operation, what
:func:`scipy.integrate.solve_ivp` does with ``t_eval``:

* ``run_rk4``: :class:`adaptctl.analysis.FixedStepRK4` (constant step, last step shortened to the
  end, linear interpolation between steps at the requested times);
* ``run_rk45``: scipy's ``RK45`` (Dormand & Prince (1980) coefficients, initial step of
  Hairer, Norsett & Wanner, Sec. II.4, error norm ``rms(err / (atol + max(|y|, |y_new|)
  rtol))``, step factor ``0.9 err^(-1/5)`` clipped to ``[0.2, 10]``, the quartic dense output
  at the requested times);
* ``run_discrete``: one sample per time point, outputs and next state from one evaluation.

Each run returns a status (0 success, 1 a state or an RK45 stage became NaN/inf, 2 the step
size became too small), the time at which it stopped and the number of requested times it filled.
The helpers ``interp`` (python-control's linear input interpolation, ``interp_into`` its
in-place form) and ``same`` are compiled here once. ``run_rk4``, ``run_outputs`` and
``run_discrete`` allocate their buffers (the module's workspace of ``NWS`` entries, the stages)
once per run and evaluate through ``rhs_into``, ``output_into``, ``signals_all_ws``,
``finish_into``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["INTEGRATOR_SOURCE", "TABLEAU", "interp", "interp_into", "same"]


@njit(cache=True)
def interp(T, UT, t):
    """Inputs at ``t``: linear interpolation of the rows of ``UT`` (one per time of ``T``)."""
    return interp_into(T, UT, t, np.empty(UT.shape[1]))


@njit(cache=True)
def interp_into(T, UT, t, out):
    """:func:`interp` written into ``out``."""
    n = T.size
    idx = np.searchsorted(T, t)
    if idx < 1:
        idx = 1
    if idx > n - 1:
        idx = n - 1
    a = (t - T[idx - 1]) / (T[idx] - T[idx - 1])
    for i in range(out.size):
        out[i] = UT[idx - 1, i] * (1.0 - a) + UT[idx, i] * a
    return out


@njit(cache=True)
def same(a, b):
    """Whether two vectors are equal entry by entry (NaN equal to NaN)."""
    for i in range(a.size):
        if a[i] != b[i] and not (a[i] != a[i] and b[i] != b[i]):
            return False
    return True


@njit(cache=True)
def rms(v):
    """Root mean square of a vector (scipy's ``norm`` of the step control)."""
    return np.sqrt(np.sum(v * v) / v.size)


#: Dormand-Prince (1980) tableau, error weights and dense-output matrix, as in scipy's RK45.
DP_A = np.array([[0.0, 0, 0, 0, 0], [1 / 5, 0, 0, 0, 0], [3 / 40, 9 / 40, 0, 0, 0],
              [44 / 45, -56 / 15, 32 / 9, 0, 0],
              [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
              [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]], dtype=np.float64)
DP_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84], dtype=np.float64)
DP_C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1], dtype=np.float64)
DP_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40],
                dtype=np.float64)
DP_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933,
     87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]], dtype=np.float64)


#: Integration loops over the generated module's ``rhs``, ``signals_all``, ``wout``, ``finish``.
INTEGRATOR_SOURCE = '''
@njit(cache=True)
def initial_step(T, UT, t, y, f, t_bound, rtol, atol, max_step, order, P):
    """scipy's ``select_initial_step`` for a method of error estimator order ``order``."""
    interval = abs(t_bound - t)
    scale = atol + np.abs(y) * rtol
    d0 = rms(y / scale)
    d1 = rms(f / scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    f1 = rhs(t + h0, y + h0 * f, interp(T, UT, t + h0), P)
    d2 = rms((f1 - f) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / (order + 1))
    return min(100 * h0, h1, interval, max_step)


@njit(cache=True)
def run_rk4(T, UT, x0, h_abs, t_eval, P):
    n = x0.size
    ne = t_eval.size
    Y = np.empty((n, ne))
    WS = np.empty(NWS)                              # buffers of the whole run
    uu = np.empty(UT.shape[1])
    f, k2, k3, k4, ys = (np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                         np.empty(n))
    t = T[0]
    t_bound = T[-1]
    y = x0.copy()
    rhs_into(t, y, interp_into(T, UT, t, uu), P, WS, f)
    k = 0
    while t < t_bound:
        h = min(h_abs, t_bound - t)
        for i in range(n):
            ys[i] = y[i] + h / 2 * f[i]
        rhs_into(t + h / 2, ys, interp_into(T, UT, t + h / 2, uu), P, WS, k2)
        for i in range(n):
            ys[i] = y[i] + h / 2 * k2[i]
        rhs_into(t + h / 2, ys, uu, P, WS, k3)
        for i in range(n):
            ys[i] = y[i] + h * k3[i]
        rhs_into(t + h, ys, interp_into(T, UT, t + h, uu), P, WS, k4)
        y_new = np.empty(n)
        finite = True
        for i in range(n):
            y_new[i] = y[i] + h / 6 * (f[i] + 2 * k2[i] + 2 * k3[i] + k4[i])
            finite = finite and np.isfinite(y_new[i])
        if not finite:
            return Y, 1, t + h, k
        t_new = t + h
        hh = t_new - t
        while k < ne and t_eval[k] <= t_new:
            s = (t_eval[k] - t) / hh
            for i in range(n):
                Y[i, k] = y[i] + s * (y_new[i] - y[i])
            k += 1
        t = t_new
        y = y_new
        rhs_into(t, y, interp_into(T, UT, t, uu), P, WS, f)
    return Y, 0, t, k


@njit(cache=True)
def _rk45_step(t, y, f, h, T, UT, A, B, C, K, P):
    K[0] = f
    for s in range(1, 6):
        dy = np.zeros(y.size)
        for j in range(s):
            dy += K[j] * A[s, j]
        K[s] = rhs(t + C[s] * h, y + dy * h, interp(T, UT, t + C[s] * h), P)
    acc = np.zeros(y.size)
    for j in range(6):
        acc += K[j] * B[j]
    y_new = y + h * acc
    f_new = rhs(t + h, y_new, interp(T, UT, t + h), P)
    K[6] = f_new
    return y_new, f_new


@njit(cache=True)
def run_rk45(T, UT, x0, t_eval, rtol, atol, max_step, first_step, P):
    A, B, C, E, Pd = DP_A, DP_B, DP_C, DP_E, DP_P
    n = x0.size
    ne = t_eval.size
    Y = np.empty((n, ne))
    K = np.empty((7, n))
    t = T[0]
    t_bound = T[-1]
    y = x0.copy()
    f = rhs(t, y, interp(T, UT, t), P)
    h_abs = first_step if first_step > 0 else initial_step(T, UT, t, y, f, t_bound, rtol,
                                                           atol, max_step, 4, P)
    k = 0
    while t < t_bound:
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        while not accepted:
            if h_abs < min_step:
                return Y, 2, t, k
            t_new = t + h_abs
            if t_new - t_bound > 0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            y_new, f_new = _rk45_step(t, y, f, h, T, UT, A, B, C, K, P)
            scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            err = np.zeros(n)
            for j in range(7):
                err += K[j] * E[j]
            error_norm = rms(err * h / scale)
            if error_norm < 1:
                if error_norm == 0:
                    factor = 10.0
                else:
                    factor = min(10.0, 0.9 * error_norm ** -0.2)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            elif error_norm != error_norm:          # NaN: solve_ivp repeats the run (a kernel
                return Y, 1, t, k                   # signals a named error by NaN)
            else:
                h_abs *= max(0.2, 0.9 * error_norm ** -0.2)
                rejected = True
        Q = K.T @ Pd
        while k < ne and t_eval[k] <= t_new:
            xx = (t_eval[k] - t) / h
            p = np.empty(4)
            p[0] = xx
            for j in range(1, 4):
                p[j] = p[j - 1] * xx
            Y[:, k] = h * (Q @ p) + y
            k += 1
        t = t_new
        y = y_new
        f = f_new
        if not np.all(np.isfinite(y)):
            return Y, 1, t, k
    return Y, 0, t, k


@njit(cache=True)
def run_outputs(T, UT, times, X, P):
    Yo = np.empty((NOUT, times.size))
    WS = np.empty(NWS)
    uu = np.empty(UT.shape[1])
    xk = np.empty(X.shape[0])
    yk = np.empty(NOUT)
    for k in range(times.size):
        xk[:] = X[:, k]
        output_into(times[k], xk, interp_into(T, UT, times[k], uu), P, WS, yk)
        Yo[:, k] = yk
    return Yo


@njit(cache=True)
def run_discrete(T, UT, x0, times, P):
    X = np.empty((x0.size, times.size))
    Yo = np.empty((NOUT, times.size))
    WS = np.empty(NWS)
    uu = np.empty(UT.shape[1])
    yk = np.empty(NOUT)
    x = x0.copy()
    x_next = np.empty(x0.size)
    for k in range(times.size):
        t = times[k]
        X[:, k] = x
        z = signals_all_ws(t, x, interp_into(T, UT, t, uu), P, WS)
        Yo[:, k] = wout_into(z, yk)
        finish_into(t, x, z, P, WS, x_next)
        x, x_next = x_next, x
    return X, Yo
'''

#: Globals of the generated modules besides the kernels.
TABLEAU = dict(DP_A=DP_A, DP_B=DP_B, DP_C=DP_C, DP_E=DP_E, DP_P=DP_P)


def batch_source(n_params: int) -> str:
    """Source of the batch runners over ``n_params`` stacked parameter arrays ``PP0, ...``.

    ``run_*_batch`` run the single-sample integrator for every row ``i`` (sample ``i``'s
    parameter vectors are the rows ``PP0[i], PP1[i], ...``) in a ``numba.prange`` loop: the
    same compiled arithmetic per sample as one by one, the samples spread over the cores.
    """
    pp = ", ".join(f"PP{j}" for j in range(n_params))
    row = "(" + ", ".join(f"PP{j}[i]" for j in range(n_params)) + ",)"
    return f'''
@njit(parallel=True, cache=True)
def run_rk4_batch(T, UT, X0, h_abs, t_eval, {pp}):
    N = X0.shape[0]
    XS = np.full((N, X0.shape[1], t_eval.size), np.nan)
    YS = np.full((N, NOUT, t_eval.size), np.nan)
    ST = np.zeros(N, dtype=np.int64)
    KS = np.zeros(N, dtype=np.int64)
    for i in prange(N):
        P = {row}
        X, st, ts, k = run_rk4(T, UT[i], X0[i], h_abs, t_eval, P)
        XS[i, :, :k] = X[:, :k]
        YS[i, :, :k] = run_outputs(T, UT[i], t_eval[:k], np.ascontiguousarray(X[:, :k]), P)
        ST[i] = st
        KS[i] = k
    return XS, YS, ST, KS


@njit(parallel=True, cache=True)
def run_rk45_batch(T, UT, X0, t_eval, rtol, atol, max_step, first_step, {pp}):
    N = X0.shape[0]
    XS = np.full((N, X0.shape[1], t_eval.size), np.nan)
    YS = np.full((N, NOUT, t_eval.size), np.nan)
    ST = np.zeros(N, dtype=np.int64)
    KS = np.zeros(N, dtype=np.int64)
    for i in prange(N):
        P = {row}
        X, st, ts, k = run_rk45(T, UT[i], X0[i], t_eval, rtol, atol, max_step, first_step, P)
        XS[i, :, :k] = X[:, :k]
        YS[i, :, :k] = run_outputs(T, UT[i], t_eval[:k], np.ascontiguousarray(X[:, :k]), P)
        ST[i] = st
        KS[i] = k
    return XS, YS, ST, KS


@njit(parallel=True, cache=True)
def run_discrete_batch(T, UT, X0, times, {pp}):
    N = X0.shape[0]
    XS = np.empty((N, X0.shape[1], times.size))
    YS = np.empty((N, NOUT, times.size))
    for i in prange(N):
        P = {row}
        X, Y = run_discrete(T, UT[i], X0[i], times, P)
        XS[i] = X
        YS[i] = Y
    return XS, YS
'''
