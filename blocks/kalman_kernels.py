"""Numba kernel of :func:`adaptctl.blocks.kalman_filter` (see
:mod:`adaptctl.analysis.simulation.kernels`).

The compiled functions repeat filterpy's functional ``update`` (Joseph form) and ``predict``
as :func:`adaptctl.blocks.kalman_filter` calls them, which stays the reference. Parameter vector
(:func:`~adaptctl.analysis.simulation.kernels.pack_params` slots): ``[n, m, p]``, then ``A``, ``B``,
``C``, ``D``, ``Q``, ``R``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from adaptctl.analysis.simulation.kernels import Kernel, pack_params
from adaptctl.analysis.simulation.numba_params import index, matrix

__all__ = ["kalman_kernel", "kalman_output", "kalman_update"]

_DIMS, _A, _B, _C, _D, _Q, _R = range(7)


@njit(cache=True)
def _corrected(x, u, p):
    """``filterpy.kalman.update(x_hat, P, z - D u, R, C)``: the estimate ``x_hat(k|k)`` and
    ``P(k|k)`` from the prior in ``x`` and the measurement in ``u``."""
    n, m = index(p, _DIMS, 0), index(p, _DIMS, 1)
    C, D, R = matrix(p, _C), matrix(p, _D), matrix(p, _R)
    xh = x[:n].copy()
    P = np.ascontiguousarray(x[n:n + n * n].reshape((n, n)).T)     # vec(P) is column-major
    z = u[m:] - D @ u[:m]
    y = z - C @ xh
    PCt = P @ C.T
    S = C @ PCt + R
    K = PCt @ np.linalg.inv(S)
    xh = xh + K @ y
    I_KC = np.eye(n) - K @ C
    P = (I_KC @ P) @ I_KC.T + (K @ R) @ K.T
    return xh, P


@njit(cache=True)
def kalman_output(t, x, u, p):
    """The filtered estimate ``x_hat(k|k)``."""
    return _corrected(x, u, p)[0]


@njit(cache=True)
def kalman_update(t, x, u, p):
    """The next prior ``[x_hat(k+1|k), vec(P(k+1|k))]`` (``filterpy.kalman.predict``)."""
    n, m = index(p, _DIMS, 0), index(p, _DIMS, 1)
    A, B, Q = matrix(p, _A), matrix(p, _B), matrix(p, _Q)
    xh, P = _corrected(x, u, p)
    xh = A @ xh + B @ u[:m]
    P = (A @ P) @ A.T + Q
    Ps = 0.5 * (P + P.T)
    out = np.empty(n + n * n)
    out[:n] = xh
    for j in range(n):
        for i in range(n):
            out[n + j * n + i] = Ps[i, j]
    return out


def kalman_kernel(A, B, C, D, Q, R) -> Kernel:
    """Kernel of :func:`adaptctl.blocks.kalman_filter` for the plant ``(A, B, C, D)`` and
    covariances.

    Examples
    --------
    >>> import numpy as np
    >>> k = kalman_kernel([[1.0]], [[1.0]], [[1.0]], [[0.0]], [[0.1]], [[1.0]])
    >>> k.output(0.0, np.array([0.0, 1.0]), np.array([0.0, 2.0]), k.params)   # P = R
    array([1.])
    """
    A, B, C, D, Q, R = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D, Q, R))
    dims = [A.shape[0], B.shape[1], C.shape[0]]
    return Kernel(kalman_output, kalman_update, pack_params(dims, A, B, C, D, Q, R))
