"""Numba kernels of the backlash blocks (see :mod:`adaptctl.analysis.simulation.kernels`).

Each ``*_kernel`` function returns the :class:`~adaptctl.analysis.simulation.kernels.Kernel` of one
block built by :mod:`adaptctl.blocks.backlash_systems`; the compiled functions repeat, channel by
channel, the arithmetic of :func:`adaptctl.blocks.backlash_model.play` and
:func:`adaptctl.blocks.backlash_model.backlash_inverse_regressor`, which stay the reference.
Parameter
vectors (header first):

* backlash (play operator, eqs. (5)-(6)): ``p = [M, discrete, tau, m_i, cr_i, cl_i ...]``, the
  state is the memory ``u_mem``;
* inverses (eqs. (7)-(9)): ``p = [M, discrete, tau, m_min, adaptive, theta ...]``, ``theta``
  channel-major ``[m, m cr, m cl]`` for the fixed inverse (the adaptive inverse reads the
  estimates ``thetaN`` from its inputs); the states are ``ud_mem`` (and ``side`` in discrete
  time).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from adaptctl.analysis.simulation.kernels import Kernel

__all__ = ["backlash_inverse_kernel", "backlash_kernel"]

_HEAD = 3          # M, discrete, tau
_INV_HEAD = 5      # M, discrete, tau, m_min, adaptive


@njit(cache=True)
def _play(x, v, m, cr, cl):
    """``min(max(x, m (v - cr)), m (v - cl))`` as :func:`adaptctl.blocks.backlash_model.play`."""
    lo = m * (v - cr)
    hi = m * (v - cl)
    y = x if x >= lo else lo
    return y if y <= hi else hi


@njit(cache=True)
def backlash_output(t, x, u, p):
    """Output ``clip(u_mem, m (v - cr), m (v - cl))`` channel by channel."""
    M = int(p[0])
    y = np.empty(M)
    for i in range(M):
        o = _HEAD + 3 * i
        y[i] = _play(x[i], u[i], p[o], p[o + 1], p[o + 2])
    return y


@njit(cache=True)
def backlash_update(t, x, u, p):
    """Next memory (discrete time) or its relaxation ``(clip(...) - u_mem)/tau``."""
    M = int(p[0])
    discrete = p[1] != 0.0
    tau = p[2]
    dx = np.empty(M)
    for i in range(M):
        o = _HEAD + 3 * i
        new = _play(x[i], u[i], p[o], p[o + 1], p[o + 2])
        dx[i] = new if discrete else (new - x[i]) / tau
    return dx


@njit(cache=True)
def _sigma(ud, w, side):
    """``sign(ud - w)``, ``side`` where it is 0."""
    d = ud - w
    if d > 0.0:
        return 1.0
    if d < 0.0:
        return -1.0
    return side


@njit(cache=True)
def backlash_inverse_output(t, x, u, p):
    """Inverse outputs ``v`` (fixed) or ``[v, omegaN, aN]`` (adaptive)."""
    M = int(p[0])
    discrete = p[1] != 0.0
    m_min = p[3]
    adaptive = p[4] != 0.0
    out = np.empty(5 * M if adaptive else M)
    for i in range(M):
        ud = u[i]
        if adaptive:
            o = M + 3 * i
            th0, th1, th2 = u[o], u[o + 1], u[o + 2]
        else:
            o = _INV_HEAD + 3 * i
            th0, th1, th2 = p[o], p[o + 1], p[o + 2]
        sigma = _sigma(ud, x[i], x[M + i] if discrete else 0.0)
        chi_r = 0.5 * (1.0 + sigma)
        chi_l = 0.5 * (1.0 - sigma)
        t1 = th0 if th0 >= m_min else m_min
        v = (ud + chi_r * th1 + chi_l * th2) / t1
        out[i] = v
        if adaptive:
            out[M + 3 * i] = v
            out[M + 3 * i + 1] = -chi_r
            out[M + 3 * i + 2] = -chi_l
            out[4 * M + i] = (t1 - th0) * v
    return out


@njit(cache=True)
def backlash_inverse_update(t, x, u, p):
    """Next ``[ud, side]`` (discrete; ``side`` held at ties) or ``(ud - ud_mem)/tau``."""
    M = int(p[0])
    if p[1] == 0.0:
        dx = np.empty(M)
        for i in range(M):
            dx[i] = (u[i] - x[i]) / p[2]
        return dx
    dx = np.empty(2 * M)
    for i in range(M):
        dx[i] = u[i]
        dx[M + i] = _sigma(u[i], x[i], x[M + i])
    return dx


def backlash_kernel(m, cr, cl, dt: float, tau: float) -> Kernel:
    """Kernel of :func:`adaptctl.blocks.backlash` (per-channel arrays of shape (M,)).

    Examples
    --------
    >>> k = backlash_kernel(np.ones(1), np.full(1, 0.5), np.full(1, -0.5), 1.0, 0.01)
    >>> k.output(0.0, np.zeros(1), np.array([2.0]), k.params)
    array([1.5])
    """
    m = np.asarray(m, dtype=float).reshape(-1)
    head = [m.size, float(dt != 0), tau]
    return Kernel(backlash_output, backlash_update,
                  np.concatenate([head, np.column_stack([m, cr, cl]).reshape(-1)]))


def backlash_inverse_kernel(channels: int, theta, m_min: float, dt: float,
                            tau: float) -> Kernel:
    """Kernel of :func:`adaptctl.blocks.backlash_inverse` (``theta`` of shape (M, 3)) or, with
    ``theta=None``, of :func:`adaptctl.blocks.adaptive_backlash_inverse`.

    Examples
    --------
    >>> k = backlash_inverse_kernel(1, None, 1e-3, 1.0, 0.01)
    >>> k.output(0.0, np.zeros(2), np.array([1.0, 2.0, 1.0, -1.0]), k.params)
    array([ 1.,  1., -1., -0.,  0.])
    """
    head = [channels, float(dt != 0), tau, m_min, float(theta is None)]
    rest = [] if theta is None else np.asarray(theta, dtype=float).reshape(-1)
    return Kernel(backlash_inverse_output, backlash_inverse_update,
                  np.concatenate([head, rest]))
