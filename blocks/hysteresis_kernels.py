"""Numba kernels of the hysteresis blocks (see :mod:`adaptctl.analysis.simulation.kernels`).

Each ``*_kernel`` function returns the :class:`~adaptctl.analysis.simulation.kernels.Kernel` of one
block built by :mod:`adaptctl.blocks.hysteresis_systems`; the compiled functions repeat, channel by
channel, the arithmetic of :func:`adaptctl.blocks.hysteresis_model.hysteresis_memory`,
:func:`adaptctl.blocks.hysteresis_model.hysteresis_inverse_regressor` and
:func:`adaptctl.blocks.hysteresis_model.hysteresis_anchored_inverse_regressor`, which stay the
reference. Parameter vectors (header first):

* hysteresis (eqs. (5)-(6)): ``p = [M, discrete, tau, m_i, mt_i, cr_i, cl_i ...]``, the state
  is the memory ``q``;
* fixed inverse (eqs. (7)-(9)): ``p = [M, discrete, tau, m_min, 0, theta ...]``, ``theta``
  channel-major ``[m, m cr, m cl, mt]``; the state is the memory estimate ``q_hat``;
* adaptive (anchored) inverse: ``p = [M, discrete, tau, m_min]``, the estimates ``thetaN`` are
  its inputs; the states are the anchors ``v_r`` then the sides ``lambda``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from adaptctl.analysis.simulation.kernels import Kernel

__all__ = ["adaptive_hysteresis_inverse_kernel", "hysteresis_inverse_kernel",
           "hysteresis_kernel"]

_HEAD = 3          # M, discrete, tau
_INV_HEAD = 5      # M, discrete, tau, m_min, 0 (the fixed inverse)


@njit(cache=True)
def _memory(q, v, m, mt, cr, cl):
    """``clip(q, (m - mt) v - m cr, (m - mt) v - m cl)`` as ``hysteresis_memory``."""
    k = m - mt
    lo = k * v - m * cr
    hi = k * v - m * cl
    y = q if q >= lo else lo
    return y if y <= hi else hi


@njit(cache=True)
def hysteresis_output(t, x, u, p):
    """Output ``mt v + clip(q, ...)`` channel by channel."""
    M = int(p[0])
    y = np.empty(M)
    for i in range(M):
        o = _HEAD + 4 * i
        mt = p[o + 1]
        y[i] = mt * u[i] + _memory(x[i], u[i], p[o], mt, p[o + 2], p[o + 3])
    return y


@njit(cache=True)
def hysteresis_update(t, x, u, p):
    """Next memory (discrete time) or its relaxation ``(clip(q, ...) - q)/tau``."""
    M = int(p[0])
    discrete = p[1] != 0.0
    dx = np.empty(M)
    for i in range(M):
        o = _HEAD + 4 * i
        new = _memory(x[i], u[i], p[o], p[o + 1], p[o + 2], p[o + 3])
        dx[i] = new if discrete else (new - x[i]) / p[2]
    return dx


@njit(cache=True)
def _segment(v_in, ud, th1, th2, t1):
    """``v``, ``chi_r``, ``chi_l``: the inner segment's ``v_in`` unless a line is reached."""
    v_up = (ud + th2) / t1                       # upper line: smallest admissible v
    v_lo = (ud + th1) / t1                       # lower line: largest admissible v
    v_max = v_in if v_in >= v_up else v_up
    on_r = v_max > v_lo
    on_l = (not on_r) and v_up > v_in
    v = v_lo if on_r else v_max
    return v, 1.0 if on_r else 0.0, 1.0 if on_l else 0.0


@njit(cache=True)
def _inverse(ud, q, th0, th1, th2, th3, m_min):
    """``v``, ``chi_r``, ``chi_l``, ``t1``, ``t4`` of ``hysteresis_inverse_regressor``."""
    t1 = th0 if th0 >= m_min else m_min
    t4 = th3 if th3 >= m_min else m_min
    v, chi_r, chi_l = _segment((ud - q) / t4, ud, th1, th2, t1)
    return v, chi_r, chi_l, t1, t4


@njit(cache=True)
def hysteresis_inverse_output(t, x, u, p):
    """Fixed inverse output ``v`` channel by channel."""
    M = int(p[0])
    m_min = p[3]
    out = np.empty(M)
    for i in range(M):
        o = _INV_HEAD + 4 * i
        out[i] = _inverse(u[i], x[i], p[o], p[o + 1], p[o + 2], p[o + 3], m_min)[0]
    return out


@njit(cache=True)
def hysteresis_inverse_update(t, x, u, p):
    """Memory estimate ``ud - max(mt, m_min) v`` (discrete) or its relaxation (continuous)."""
    M = int(p[0])
    discrete = p[1] != 0.0
    m_min = p[3]
    dx = np.empty(M)
    for i in range(M):
        o = _INV_HEAD + 4 * i
        v, _, _, _, t4 = _inverse(u[i], x[i], p[o], p[o + 1], p[o + 2], p[o + 3], m_min)
        new = u[i] - t4 * v
        dx[i] = new if discrete else (new - x[i]) / p[2]
    return dx


@njit(cache=True)
def _anchored(ud, anchor, side, th0, th1, th2, th3, m_min):
    """``v``, ``chi_r``, ``chi_l``, ``t1``, ``t4`` of ``hysteresis_anchored_inverse_regressor``."""
    t1 = th0 if th0 >= m_min else m_min
    t4 = th3 if th3 >= m_min else m_min
    base = t1 * anchor - side * th1 - (1.0 - side) * th2
    v, chi_r, chi_l = _segment(anchor + (ud - base) / t4, ud, th1, th2, t1)
    return v, chi_r, chi_l, t1, t4


@njit(cache=True)
def anchored_inverse_output(t, x, u, p):
    """Adaptive inverse outputs ``[v, omegaN, aN]`` from ``u = [ud, thetaN]``."""
    M = int(p[0])
    m_min = p[3]
    out = np.empty(6 * M)
    for i in range(M):
        o = M + 4 * i
        th0, th1, th2, th3 = u[o], u[o + 1], u[o + 2], u[o + 3]
        anchor, side = x[i], x[M + i]
        v, chi_r, chi_l, t1, t4 = _anchored(u[i], anchor, side, th0, th1, th2, th3, m_min)
        chi_t = 1.0 - chi_r - chi_l
        first = (chi_r + chi_l) * v + chi_t * anchor
        inner = chi_t * (v - anchor)
        out[i] = v
        out[o] = first
        out[o + 1] = -chi_r - chi_t * side
        out[o + 2] = -chi_l - chi_t * (1.0 - side)
        out[o + 3] = inner
        out[5 * M + i] = (t1 - th0) * first + (t4 - th3) * inner
    return out


@njit(cache=True)
def anchored_inverse_update(t, x, u, p):
    """Next anchor and side (discrete time) or their relaxation (continuous time)."""
    M = int(p[0])
    discrete = p[1] != 0.0
    m_min = p[3]
    dx = np.empty(2 * M)
    for i in range(M):
        o = M + 4 * i
        anchor, side = x[i], x[M + i]
        v, chi_r, chi_l, _, _ = _anchored(u[i], anchor, side, u[o], u[o + 1], u[o + 2],
                                          u[o + 3], m_min)
        new_anchor = v if (chi_r + chi_l) != 0.0 else anchor
        new_side = 1.0 if chi_r != 0.0 else (0.0 if chi_l != 0.0 else side)
        if discrete:
            dx[i], dx[M + i] = new_anchor, new_side
        else:
            dx[i], dx[M + i] = (new_anchor - anchor) / p[2], (new_side - side) / p[2]
    return dx


def hysteresis_kernel(m, mt, cr, cl, dt: float, tau: float) -> Kernel:
    """Kernel of :func:`adaptctl.blocks.hysteresis` (per-channel arrays of shape (M,)).

    Examples
    --------
    >>> one = np.ones(1)
    >>> k = hysteresis_kernel(one, 0.5 * one, 0.5 * one, -0.5 * one, 1.0, 0.01)
    >>> k.output(0.0, np.zeros(1), np.array([2.0]), k.params)
    array([1.5])
    """
    m = np.asarray(m, dtype=float).reshape(-1)
    head = [m.size, float(dt != 0), tau]
    return Kernel(hysteresis_output, hysteresis_update,
                  np.concatenate([head, np.column_stack([m, mt, cr, cl]).reshape(-1)]))


def hysteresis_inverse_kernel(channels: int, theta, m_min: float, dt: float,
                              tau: float) -> Kernel:
    """Kernel of :func:`adaptctl.blocks.hysteresis_inverse` (``theta`` of shape (M, 4)).

    Examples
    --------
    >>> k = hysteresis_inverse_kernel(1, [[1.0, 0.5, -0.5, 0.5]], 1e-3, 1.0, 0.01)
    >>> k.output(0.0, np.zeros(1), np.array([0.25]), k.params)
    array([0.5])
    """
    head = [channels, float(dt != 0), tau, m_min, 0.0]
    return Kernel(hysteresis_inverse_output, hysteresis_inverse_update,
                  np.concatenate([head, np.asarray(theta, dtype=float).reshape(-1)]))


def adaptive_hysteresis_inverse_kernel(channels: int, m_min: float, dt: float,
                                       tau: float) -> Kernel:
    """Kernel of :func:`adaptctl.blocks.adaptive_hysteresis_inverse` (the anchored inverse).

    Examples
    --------
    >>> k = adaptive_hysteresis_inverse_kernel(1, 1e-3, 1.0, 0.01)
    >>> k.output(0.0, np.array([1.0, 1.0]), np.array([0.25, 1.0, 0.5, -0.5, 0.5]), k.params)
    array([ 0.5,  1. , -1. , -0. , -0.5,  0. ])
    """
    return Kernel(anchored_inverse_output, anchored_inverse_update,
                  np.array([channels, float(dt != 0), tau, m_min], dtype=float))
