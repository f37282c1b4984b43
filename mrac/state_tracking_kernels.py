"""Numba kernel of the state-tracking adaptive controllers (see
:mod:`adaptctl.analysis.simulation.kernels`).

:func:`state_tracking_kernel` packs a :class:`adaptctl.mrac.state_tracking.StateTrackingLaw` (design
(a) with ``(A, B)`` known, eqs. (95)-(104), or design (b), eqs. (105)-(118), with or without an
adaptive inverse) into one flat parameter vector; the compiled ``state_tracking_update`` and
``state_tracking_output`` repeat the law's ``updfcn`` and ``outfcn``: the estimates in use
(``Theta`` clipped to its box), the regressor of controller (111) (a sparse gather of the inputs
and, without an inverse, of the later rows' ``u_d``, solved row by row from the last),
``ebar = G e_x``, the law ``Theta_i' = -s_i Gamma_i ebar_i omega_i`` (eq. (117)) with the box
projection (at the faces of the entries with a finite bound, as the law's). The loops work on a
few small arrays per call (no concatenation, no matrix products). The Python law stays the
reference; at a non-finite point it evaluates the same sparse structure (NaN for NaN).

Parameter slots (:func:`adaptctl.analysis.simulation.kernels.pack_params`): header ``[M, n_theta, n,
p, inverse]``, box ``lower``, ``upper``, ``G`` (``M x n``), ``-s Gamma`` per entry, row offsets
(``M + 1``), the indices of ``theta_N`` and the regressor map ``W`` (CSR) over the extended
vector ``[u, u_d]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from adaptctl.analysis.simulation.kernels import Kernel, pack_params

__all__ = ["state_tracking_kernel"]

_HDR, _LO, _HI, _G, _NEG_GAIN, _OFFS, _TN, _W = 0, 1, 2, 3, 4, 5, 6, 7
_M, _NT, _N, _P, _INV = range(5)


def state_tracking_kernel(law) -> Kernel:
    """Kernel of a controller of :func:`adaptctl.mrac.state_tracking_adaptive_controller` or
    :func:`adaptctl.mrac.state_tracking_known_controller` (its ``sys.law``).

    Examples
    --------
    >>> from adaptctl.mrac import state_tracking_adaptive_controller
    >>> c = state_tracking_adaptive_controller(-np.eye(2), np.eye(2), np.eye(2), [1, 1])
    >>> k = state_tracking_kernel(c.law)
    >>> u = np.arange(c.ninputs, dtype=float)
    >>> bool(np.allclose(k.output(0.0, c.x0, u, k.params), c.outfcn(0.0, c.x0, u)))
    True
    """
    s = law.s
    n, M, p, nt = s.n, s.M, s.p, law.n_theta
    nin = law._nin
    W = np.zeros((nt, nin + M))             # omega = W [u, ud]
    W[:, law._x] = law.Wx
    W[:, law._r] = law.Wr
    if s.inverse:
        W[:, law._o] = law.Wo
        W[:, law._a.start:law._a.start + M] = law.Wa
    else:
        W[:, nin:] = law.Wu
    header = [M, nt, n, p, int(s.inverse)]
    offsets = np.array(s.offsets + [nt], dtype=float)
    params = pack_params(header, law.box.lower, law.box.upper, law.G, law._neg_law_gain,
                         offsets, law._tn_idx, W, sparse=(7,))
    return Kernel(state_tracking_output, state_tracking_update, params)


@njit(cache=True)
def _slot(p, s):
    return int(p[1 + 3 * s])


@njit(cache=True)
def _int(p, s, k):
    return int(p[int(p[1 + 3 * s]) + k])


@njit(cache=True)
def _estimates(x, p, nt):
    """``Theta`` clipped to its box."""
    lo, hi = _slot(p, _LO), _slot(p, _HI)
    theta = np.empty(nt)
    for j in range(nt):
        v = x[j]
        if v < p[lo + j]:
            v = p[lo + j]
        if v > p[hi + j]:
            v = p[hi + j]
        theta[j] = v
    return theta


@njit(cache=True)
def _regressor(theta, u, p, M, nin, pn):
    """Regressor ``omega`` and ``u_d`` (controller (111)), the rows from the last up.

    ``omega_j = (W [u, ud])_j``; row ``i`` reads only the ``u_d`` of later rows, and
    ``u_d[i] = sum theta_j omega_j`` over its entries after ``theta_Ni``.
    """
    nt = theta.size
    w = np.empty(nt)
    ud = np.zeros(M)
    op, oi, ov = _slot(p, _W), _slot(p, _W + 1), _slot(p, _W + 2)
    for i in range(M - 1, -1, -1):
        j0, j1 = _int(p, _OFFS, i), _int(p, _OFFS, i + 1)
        acc = 0.0
        for j in range(j0, j1):
            wj = 0.0
            for q in range(int(p[op + j]), int(p[op + j + 1])):
                c = int(p[oi + q])
                wj += p[ov + q] * (u[c] if c < nin else ud[c - nin])
            w[j] = wj
            if j >= j0 + pn:
                acc += theta[j] * wj
        ud[i] = acc
    return w, ud


@njit(cache=True)
def _ebar(u, p, M, n):
    """``ebar = G e_x`` (the first ``n`` inputs are ``e_x``)."""
    g = _slot(p, _G)
    ebar = np.empty(M)
    for i in range(M):
        acc = 0.0
        for k in range(n):
            acc += p[g + i * n + k] * u[k]
        ebar[i] = acc
    return ebar


@njit(cache=True)
def state_tracking_update(t, x, u, p):
    """``StateTrackingLaw.updfcn``: ``Theta_i' = -s_i Gamma_i ebar_i omega_i``, box projection."""
    M, nt, n, pn = _int(p, _HDR, _M), _int(p, _HDR, _NT), _int(p, _HDR, _N), _int(p, _HDR, _P)
    theta = _estimates(x, p, nt)
    w, _ = _regressor(theta, u, p, M, u.size, pn)
    ebar = _ebar(u, p, M, n)
    gain, lo, hi = _slot(p, _NEG_GAIN), _slot(p, _LO), _slot(p, _HI)
    dx = np.empty(nt)
    for i in range(M):
        for j in range(_int(p, _OFFS, i), _int(p, _OFFS, i + 1)):
            g = p[gain + j] * ebar[i] * w[j]
            th, lj, hj = theta[j], p[lo + j], p[hi + j]
            # the faces are those of the entries with a finite bound: an estimate +-inf of an
            # entry unbounded on both sides is at no face, its law is not projected
            if (lj > -np.inf or hj < np.inf) and ((th <= lj and g < 0.0)
                                                 or (th >= hj and g > 0.0)):
                g = 0.0
            dx[j] = g
    return dx


@njit(cache=True)
def state_tracking_output(t, x, u, p):
    """``StateTrackingLaw.outfcn``: ``u_d``, ``thetaN`` (with an inverse), ``ebar``."""
    M, nt, n, pn = _int(p, _HDR, _M), _int(p, _HDR, _NT), _int(p, _HDR, _N), _int(p, _HDR, _P)
    theta = _estimates(x, p, nt)
    _, ud = _regressor(theta, u, p, M, u.size, pn)
    ebar = _ebar(u, p, M, n)
    ntn = M * pn if _int(p, _HDR, _INV) else 0
    y = np.empty(2 * M + ntn)
    for i in range(M):
        y[i] = ud[i]
        y[M + ntn + i] = ebar[i]
    for q in range(ntn):
        y[M + q] = theta[_int(p, _TN, q)]
    return y
