"""Compiled accessors of the flat parameter vectors of
:func:`adaptctl.analysis.simulation.kernels.pack_params`.

``vector(p, s)`` and ``matrix(p, s)`` are views of slot ``s``; ``offset(p, s)`` is where its
entries start in ``p``; ``index(p, s, k)`` is its ``k``-th entry as an integer;
``csr_matvec(p, s, x)`` multiplies the sparse matrix stored from slot ``s`` (``indptr``,
``indices``, ``data``) by ``x``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["csr_matvec", "index", "matrix", "offset", "scalar", "vector"]


@njit(cache=True, inline="always")
def offset(p, s):
    """Position of slot ``s``'s first entry in ``p``."""
    return int(p[1 + 3 * s])


@njit(cache=True)
def vector(p, s):
    """Slot ``s`` as a flat view."""
    o = offset(p, s)
    n = int(p[2 + 3 * s]) * int(p[3 + 3 * s])
    return p[o:o + n]


@njit(cache=True)
def matrix(p, s):
    """Slot ``s`` as a 2-D view."""
    o = offset(p, s)
    r, c = int(p[2 + 3 * s]), int(p[3 + 3 * s])
    return p[o:o + r * c].reshape((r, c))


@njit(cache=True)
def scalar(p, s):
    """First entry of slot ``s``."""
    return p[offset(p, s)]


@njit(cache=True)
def index(p, s, k):
    """Entry ``k`` of slot ``s`` as an integer."""
    return int(p[offset(p, s) + k])


@njit(cache=True)
def csr_matvec(p, s, x):
    """``A @ x`` for the CSR matrix ``A`` stored in slots ``s, s + 1, s + 2``."""
    op, oi, ov = offset(p, s), offset(p, s + 1), offset(p, s + 2)
    rows = int(p[2 + 3 * s]) * int(p[3 + 3 * s]) - 1
    out = np.empty(rows)
    for r in range(rows):
        acc = 0.0
        for j in range(int(p[op + r]), int(p[op + r + 1])):
            acc += p[ov + j] * x[int(p[oi + j])]
        out[r] = acc
    return out
