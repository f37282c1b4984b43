"""Compiled Radau IIA (order 5) of the numba engine: scipy's ``Radau``, operation for operation.

:data:`RADAU_SOURCE` is appended to every generated module of
:mod:`adaptctl.analysis.simulation.numba_codegen` after
:data:`~adaptctl.analysis.simulation.numba_integrators.INTEGRATOR_SOURCE` (over its ``rhs``,
``interp``, ``initial_step`` and the parameter tuple ``P``) and compiled there, so the stiff
loops (the robot loop under the ADD controller at a small attenuation level) run without a
Python call per stage. ``run_radau`` reproduces what :func:`scipy.integrate.solve_ivp` does
with ``method="Radau"`` and ``t_eval``
(Hairer & Wanner, *Solving Ordinary Differential Equations II*, Sec. IV.8, as implemented in
``scipy.integrate._ivp.radau``):

* the simplified Newton iteration on the collocation system in the eigenbasis of the Butcher
  matrix (one real and one complex LU of ``mu / h I - J`` per Jacobian and step size), at most
  ``NEWTON_MAXITER`` iterations, its convergence-rate tests and tolerance
  ``max(10 eps / rtol, min(0.03, sqrt(rtol)))``;
* the Jacobian by scipy's ``num_jac`` (forward differences, the step factors adapted from one
  evaluation to the next) unless it is still current, recomputed after a slow Newton
  convergence;
* the embedded third-order error estimate (with the extra solve after a rejection), the
  two-step step-size predictor ``predict_factor``, the step kept when the change would be
  below 20 %, the initial step of ``select_initial_step`` for order 3;
* the collocation polynomial as dense output at the requested times and as the initial guess
  of the next step.

LU factorisations are Gaussian elimination with partial pivoting (for the complex matrix the
pivot is chosen by ``|re| + |im|`` as LAPACK's ``zgetrf`` does), so the run agrees with scipy's
to round-off. Status as the other compiled integrators: 0 success, 1 NaN/inf in the state or in a
stage (where scipy's Radau would shrink the step, the run stops: a kernel returns NaN where
its block's Python function raises a named error, and :func:`adaptctl.analysis.simulate` repeats the
run with :func:`scipy.integrate.solve_ivp` on the checked right-hand side, which raises it or
shrinks the step as scipy does), 2 step size too small.
"""

from __future__ import annotations

import numpy as np

__all__ = ["RADAU_CONSTANTS", "RADAU_SOURCE"]

_S6 = 6 ** 0.5

#: scipy's Radau constants (``scipy.integrate._ivp.radau``), globals of the generated modules.
RADAU_CONSTANTS = dict(
    RADAU_C=np.array([(4 - _S6) / 10, (4 + _S6) / 10, 1]),
    RADAU_E=np.array([-13 - 7 * _S6, -13 + 7 * _S6, -1]) / 3,
    RADAU_MU_REAL=3 + 3 ** (2 / 3) - 3 ** (1 / 3),
    RADAU_MU_COMPLEX=(3 + 0.5 * (3 ** (1 / 3) - 3 ** (2 / 3))
                      - 0.5j * (3 ** (5 / 6) + 3 ** (7 / 6))),
    RADAU_T=np.array([
        [0.09443876248897524, -0.14125529502095421, 0.03002919410514742],
        [0.25021312296533332, 0.20412935229379994, -0.38294211275726192],
        [1, 1, 0]]),
    RADAU_TI=np.array([
        [4.17871859155190428, 0.32768282076106237, 0.52337644549944951],
        [-4.17871859155190428, -0.32768282076106237, 0.47662355450055044],
        [0.50287263494578682, -2.57192694985560522, 0.59603920482822492]]),
    RADAU_P=np.array([
        [13 / 3 + 7 * _S6 / 3, -23 / 3 - 22 * _S6 / 3, 10 / 3 + 5 * _S6],
        [13 / 3 - 7 * _S6 / 3, -23 / 3 + 22 * _S6 / 3, 10 / 3 - 5 * _S6],
        [1 / 3, -8 / 3, 10 / 3]]),
)

#: The compiled Radau, over the generated module's ``rhs``, ``interp`` and ``rms``.
RADAU_SOURCE = '''
@njit(cache=True)
def _radau_lu(A, pivot_abs1):
    """In-place LU with partial pivoting (LAPACK getrf's pivots); returns the pivot rows."""
    n = A.shape[0]
    piv = np.empty(n, dtype=np.int64)
    for k in range(n):
        p = k
        best = -1.0
        for i in range(k, n):
            a = A[i, k]
            m = abs(a.real) + abs(a.imag) if pivot_abs1 else abs(a)
            if m > best:
                best = m
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        if A[k, k] != 0:
            for i in range(k + 1, n):
                A[i, k] = A[i, k] / A[k, k]
            for i in range(k + 1, n):
                lik = A[i, k]
                if lik != 0:
                    for j in range(k + 1, n):
                        A[i, j] -= lik * A[k, j]
    return piv


@njit(cache=True)
def _radau_solve(LU, piv, b):
    n = b.size
    x = b.copy()
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = x[k]
            x[k] = x[p]
            x[p] = tmp
    for i in range(n):
        acc = x[i]
        for j in range(i):
            acc -= LU[i, j] * x[j]
        x[i] = acc
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for j in range(i + 1, n):
            acc -= LU[i, j] * x[j]
        x[i] = acc / LU[i, i]
    return x


@njit(cache=True)
def _radau_f(T, UT, t, y, P):
    return rhs(t, y, interp(T, UT, t), P)


@njit(cache=True)
def _radau_num_jac(T, UT, t, y, f, threshold, factor, P):
    """scipy's num_jac (dense): the Jacobian and the next step factors."""
    n = y.size
    eps = np.finfo(np.float64).eps
    reject, small, big = eps ** 0.875, eps ** 0.75, eps ** 0.25
    factor = factor.copy()
    y_scale = np.empty(n)
    h = np.empty(n)
    for i in range(n):
        sign = 1.0 if f[i] >= 0 else -1.0
        y_scale[i] = sign * max(threshold[i], abs(y[i]))
        h[i] = (y[i] + factor[i] * y_scale[i]) - y[i]
        while h[i] == 0:
            factor[i] *= 10
            h[i] = (y[i] + factor[i] * y_scale[i]) - y[i]
    diff = np.empty((n, n))
    max_diff = np.empty(n)
    scale = np.empty(n)
    for j in range(n):
        yj = y.copy()
        yj[j] = y[j] + h[j]
        fj = _radau_f(T, UT, t, yj, P)
        col = fj - f
        m = np.argmax(np.abs(col))
        md = abs(col[m])
        sc = max(abs(f[m]), abs(fj[m]))
        if md < reject * sc:
            new_factor = 10 * factor[j]
            h_new = (y[j] + new_factor * y_scale[j]) - y[j]
            yj[j] = y[j] + h_new
            fj2 = _radau_f(T, UT, t, yj, P)
            col2 = fj2 - f
            m2 = np.argmax(np.abs(col2))
            md2 = abs(col2[m2])
            sc2 = max(abs(f[m2]), abs(fj2[m2]))
            if md * sc2 < md2 * sc:
                factor[j] = new_factor
                h[j] = h_new
                col = col2
                sc = sc2
                md = md2
        diff[:, j] = col
        max_diff[j] = md
        scale[j] = sc
    for j in range(n):
        diff[:, j] /= h[j]
        if max_diff[j] < small * scale[j]:
            factor[j] *= 10
        elif max_diff[j] > big * scale[j]:
            factor[j] *= 0.1
        factor[j] = max(factor[j], 1e3 * eps)
    return diff, factor


@njit(cache=True)
def _radau_factor(h_abs, h_abs_old, error_norm, error_norm_old, two_step):
    if not two_step or error_norm == 0:
        multiplier = 1.0
    else:
        multiplier = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    if error_norm == 0:
        return np.inf
    return min(1.0, multiplier) * error_norm ** -0.25


@njit(cache=True)
def _radau_lus(J, h):
    n = J.shape[0]
    A = -J.copy()
    Ac = np.empty((n, n), dtype=np.complex128)
    mr = RADAU_MU_REAL / h
    mc = RADAU_MU_COMPLEX / h
    for i in range(n):
        for j in range(n):
            Ac[i, j] = -J[i, j]
        A[i, i] += mr
        Ac[i, i] += mc
    piv = _radau_lu(A, False)
    pivc = _radau_lu(Ac, True)
    return A, piv, Ac, pivc


@njit(cache=True)
def _radau_newton(T, UT, t, y, h, Z0, scale, tol, LUr, pivr, LUc, pivc, P):
    """scipy's solve_collocation_system: (converged, iterations, Z, rate)."""
    n = y.size
    Mr = RADAU_MU_REAL / h
    Mc = RADAU_MU_COMPLEX / h
    W = RADAU_TI @ Z0
    Z = Z0.copy()
    F = np.empty((3, n))
    dW = np.empty((3, n))
    dW_norm_old = -1.0
    rate = -1.0
    converged = False
    k = 0
    for k in range(6):
        finite = True
        for i in range(3):
            F[i] = _radau_f(T, UT, t + h * RADAU_C[i], y + Z[i], P)
            if not np.all(np.isfinite(F[i])):
                finite = False
        if not finite:
            return False, -1, Z, rate              # NaN/inf: the run stops (status 1)
        f_real = np.empty(n)
        f_complex = np.empty(n, dtype=np.complex128)
        for j in range(n):
            f_real[j] = (F[0, j] * RADAU_TI[0, 0] + F[1, j] * RADAU_TI[0, 1]
                         + F[2, j] * RADAU_TI[0, 2]) - Mr * W[0, j]
            f_complex[j] = (F[0, j] * (RADAU_TI[1, 0] + 1j * RADAU_TI[2, 0])
                            + F[1, j] * (RADAU_TI[1, 1] + 1j * RADAU_TI[2, 1])
                            + F[2, j] * (RADAU_TI[1, 2] + 1j * RADAU_TI[2, 2])) \\
                - Mc * (W[1, j] + 1j * W[2, j])
        dW_real = _radau_solve(LUr, pivr, f_real)
        dW_complex = _radau_solve(LUc, pivc, f_complex)
        dW[0] = dW_real
        dW[1] = dW_complex.real
        dW[2] = dW_complex.imag
        dW_norm = rms((dW / scale).reshape(-1))
        if dW_norm_old >= 0:
            rate = dW_norm / dW_norm_old
        if rate >= 0 and (rate >= 1 or rate ** (6 - k) / (1 - rate) * dW_norm > tol):
            break
        W += dW
        Z = RADAU_T @ W
        if dW_norm == 0 or (rate >= 0 and rate / (1 - rate) * dW_norm < tol):
            converged = True
            break
        dW_norm_old = dW_norm
    return converged, k + 1, Z, rate


@njit(cache=True)
def run_radau(T, UT, x0, t_eval, rtol, atol, max_step, first_step, P):
    n = x0.size
    ne = t_eval.size
    Y = np.empty((n, ne))
    eps = np.finfo(np.float64).eps
    t = T[0]
    t_bound = T[-1]
    y = x0.copy()
    f = _radau_f(T, UT, t, y, P)
    h_abs = first_step if first_step > 0 else initial_step(T, UT, t, y, f, t_bound, rtol,
                                                           atol, max_step, 3, P)
    newton_tol = max(10 * eps / rtol, min(0.03, rtol ** 0.5))
    jac_factor = np.full(n, eps ** 0.5)
    J, jac_factor = _radau_num_jac(T, UT, t, y, f, atol, jac_factor, P)
    current_jac = True
    have_lu = False
    LUr, pivr, LUc, pivc = _radau_lus(J, 1.0)
    stored_h = h_abs                                # the solver's h_abs, h_abs_old, ...
    stored_h_old = 0.0
    stored_err_old = 0.0
    has_old = False                                 # ... None until the first step
    h_abs_old = 0.0
    error_norm_old = 0.0
    have_sol = False
    Q = np.zeros((n, 3))
    sol_t_old = t
    sol_h = 1.0
    sol_y_old = y.copy()
    k = 0
    while t < t_bound:
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        two_step = False
        if stored_h > max_step:
            h_abs = max_step
        elif stored_h < min_step:
            h_abs = min_step
        else:
            h_abs = stored_h
            two_step = has_old
            h_abs_old = stored_h_old
            error_norm_old = stored_err_old
        rejected = False
        accepted = False
        error_norm = 0.0
        safety = 0.0
        n_iter = 0
        rate = -1.0
        Z = np.zeros((3, n))
        y_new = y
        t_new = t
        h = h_abs
        while not accepted:
            if h_abs < min_step:
                return Y, 2, t, k
            h = h_abs
            t_new = t + h
            if t_new - t_bound > 0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            Z0 = np.zeros((3, n))
            if have_sol:
                for i in range(3):
                    xx = (t + h * RADAU_C[i] - sol_t_old) / sol_h
                    p = np.array([xx, xx * xx, xx * xx * xx])
                    Z0[i] = Q @ p + sol_y_old - y
            scale = atol + np.abs(y) * rtol
            converged = False
            while not converged:
                if not have_lu:
                    LUr, pivr, LUc, pivc = _radau_lus(J, h)
                    have_lu = True
                converged, n_iter, Z, rate = _radau_newton(
                    T, UT, t, y, h, Z0, scale, newton_tol, LUr, pivr, LUc, pivc, P)
                if n_iter < 0:
                    return Y, 1, t, k
                if not converged:
                    if current_jac:
                        break
                    J, jac_factor = _radau_num_jac(T, UT, t, y, f, atol, jac_factor, P)
                    current_jac = True
                    have_lu = False
            if not converged:
                h_abs *= 0.5
                have_lu = False
                continue
            y_new = y + Z[2]
            ZE = (Z[0] * RADAU_E[0] + Z[1] * RADAU_E[1] + Z[2] * RADAU_E[2]) / h
            error = _radau_solve(LUr, pivr, f + ZE)
            scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            error_norm = rms(error / scale)
            safety = 0.9 * (2 * 6 + 1) / (2 * 6 + n_iter)
            if rejected and error_norm > 1:
                error = _radau_solve(LUr, pivr, _radau_f(T, UT, t, y + error, P) + ZE)
                error_norm = rms(error / scale)
            if error_norm > 1:
                factor = _radau_factor(h_abs, h_abs_old, error_norm, error_norm_old,
                                       two_step)
                h_abs *= max(0.2, safety * factor)
                have_lu = False
                rejected = True
            else:
                accepted = True
        recompute_jac = n_iter > 2 and rate > 1e-3
        factor = _radau_factor(h_abs, h_abs_old, error_norm, error_norm_old, two_step)
        factor = min(10.0, safety * factor)
        if not recompute_jac and factor < 1.2:
            factor = 1.0
        else:
            have_lu = False
        f_new = _radau_f(T, UT, t_new, y_new, P)
        if recompute_jac:
            J, jac_factor = _radau_num_jac(T, UT, t_new, y_new, f_new, atol, jac_factor, P)
            current_jac = True
        else:
            current_jac = False
        stored_h_old = stored_h
        stored_err_old = error_norm
        has_old = True
        stored_h = h_abs * factor
        Q = Z.T @ RADAU_P
        sol_t_old = t
        sol_h = t_new - t
        sol_y_old = y
        have_sol = True
        while k < ne and t_eval[k] <= t_new:
            xx = (t_eval[k] - t) / sol_h
            p = np.array([xx, xx * xx, xx * xx * xx])
            Y[:, k] = Q @ p + y
            k += 1
        t = t_new
        y = y_new
        f = f_new
        if not np.all(np.isfinite(y)):
            return Y, 1, t, k
    return Y, 0, t, k
'''
