"""Numba kernels of the actuator blocks (see :mod:`adaptctl.analysis.simulation.kernels`).

Each ``*_kernel`` function returns the :class:`~adaptctl.analysis.simulation.kernels.Kernel` of one
block built by :mod:`adaptctl.blocks.deadzone_systems`; the compiled functions repeat the arithmetic
of the Python functions of :mod:`adaptctl.blocks.deadzone_model` (``_characteristic_values``,
``_inverse_values``), which stay the reference. Parameter vectors:

* dead-zone ``N(v)`` (eq. (5)): ``p = [m_r, m_l, b_r, b_l]`` per channel;
* fixed inverse (eqs. (7)-(8)): ``p = [m_min, theta]`` with ``theta`` channel-major, 4 per
  channel ``[m_r, m_r b_r, m_l, m_l b_l]``;
* adaptive inverse (eqs. (7)-(9)): ``p = [m_min]``, the estimates are the inputs ``thetaN``.

Each output function ``*_output`` has an in-place form ``*_output_into`` (the optional
``output_into`` of the kernel protocol) that writes into the engine's signal vector and
allocates nothing.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from adaptctl.analysis.simulation.kernels import Kernel

__all__ = ["adaptive_deadzone_inverse_kernel", "deadzone_inverse_kernel", "deadzone_kernel"]


@njit(cache=True)
def deadzone_output_into(t, x, u, p, out, work):
    """Dead-zone characteristic channel by channel (eq. (5)), written into ``out``."""
    for i in range(u.size):
        v = u[i]
        m_r, m_l, b_r, b_l = p[4 * i], p[4 * i + 1], p[4 * i + 2], p[4 * i + 3]
        if v >= b_r:
            out[i] = m_r * (v - b_r)
        elif v <= b_l:
            out[i] = m_l * (v - b_l)
        else:
            out[i] = 0.0


@njit(cache=True)
def deadzone_output(t, x, u, p):
    """Dead-zone characteristic channel by channel (eq. (5))."""
    y = np.empty(u.size)
    deadzone_output_into(t, x, u, p, y, y)
    return y


@njit(cache=True)
def _inverse_into(ud, theta, m_min, full, out):
    M = ud.size
    for i in range(M):
        u = ud[i]
        th0, th1, th2, th3 = theta[4 * i], theta[4 * i + 1], theta[4 * i + 2], theta[4 * i + 3]
        t1 = m_min if th0 < m_min else th0
        t3 = m_min if th2 < m_min else th2
        chi_r = 1.0 if u > 0 else 0.0
        chi_l = 1.0 if u < 0 else 0.0
        v = chi_r * (u + th1) / t1 + chi_l * (u + th3) / t3
        out[i] = v
        if full:
            w0, w2 = chi_r * v, chi_l * v
            out[M + 4 * i] = w0
            out[M + 4 * i + 1] = -chi_r
            out[M + 4 * i + 2] = w2
            out[M + 4 * i + 3] = -chi_l
            out[5 * M + i] = (t1 - th0) * w0 + (t3 - th2) * w2


@njit(cache=True)
def deadzone_inverse_output_into(t, x, u, p, out, work):
    """Fixed dead-zone inverse ``v`` (eqs. (7)-(8)) with ``theta = p[1:]``, into ``out``."""
    _inverse_into(u, p[1:], p[0], False, out)


@njit(cache=True)
def deadzone_inverse_output(t, x, u, p):
    """Fixed dead-zone inverse ``v`` (eqs. (7)-(8)) with ``theta = p[1:]``."""
    out = np.empty(u.size)
    _inverse_into(u, p[1:], p[0], False, out)
    return out


@njit(cache=True)
def adaptive_deadzone_inverse_output_into(t, x, u, p, out, work):
    """Adaptive inverse outputs ``[v, omegaN, aN]`` from ``u = [ud, thetaN]`` (eqs. (7)-(9)),
    written into ``out``."""
    M = u.size // 5
    _inverse_into(u[:M], u[M:], p[0], True, out)


@njit(cache=True)
def adaptive_deadzone_inverse_output(t, x, u, p):
    """Adaptive inverse outputs ``[v, omegaN, aN]`` from ``u = [ud, thetaN]`` (eqs. (7)-(9))."""
    M = u.size // 5
    out = np.empty(6 * M)
    _inverse_into(u[:M], u[M:], p[0], True, out)
    return out


def deadzone_kernel(mr, ml, br, bl) -> Kernel:
    """Kernel of :func:`adaptctl.blocks.deadzone` with per-channel parameters (arrays of shape
    (M,)).

    Examples
    --------
    >>> k = deadzone_kernel(np.ones(1), np.ones(1), np.full(1, 0.5), np.full(1, -0.5))
    >>> k.output(0.0, np.zeros(0), np.array([1.5]), k.params)
    array([1.])
    """
    p = np.column_stack([mr, ml, br, bl]).reshape(-1)
    return Kernel(deadzone_output, None, p, output_into=deadzone_output_into)


def deadzone_inverse_kernel(theta, m_min: float) -> Kernel:
    """Kernel of :func:`adaptctl.blocks.deadzone_inverse` (``theta`` of shape (M, 4)).

    Examples
    --------
    >>> k = deadzone_inverse_kernel(np.array([[2.0, 1.0, 1.0, -0.5]]), 1e-300)
    >>> k.output(0.0, np.zeros(0), np.array([1.0]), k.params)
    array([1.])
    """
    return Kernel(deadzone_inverse_output, None,
                  np.concatenate([[m_min], np.asarray(theta, dtype=float).reshape(-1)]),
                  output_into=deadzone_inverse_output_into)


def adaptive_deadzone_inverse_kernel(m_min: float) -> Kernel:
    """Kernel of :func:`adaptctl.blocks.adaptive_deadzone_inverse`.

    Examples
    --------
    >>> k = adaptive_deadzone_inverse_kernel(1e-3)
    >>> k.output(0.0, np.zeros(0), np.array([1.0, 2.0, 1.0, 1.0, -0.5]), k.params)
    array([ 1.,  1., -1.,  0., -0.,  0.])
    """
    return Kernel(adaptive_deadzone_inverse_output, None, np.array([m_min], dtype=float),
                  output_into=adaptive_deadzone_inverse_output_into)
