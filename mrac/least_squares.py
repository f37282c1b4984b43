"""Normalised least-squares adaptation of the discrete-time LDU rows (eqs. (86), (88), (91)).

The gradient law (86) moves every entry of ``Theta_i`` along its own filtered regressor
``zeta_ik`` with a fixed diagonal gain.  When the entries of ``zeta_i`` are strongly correlated
-- the states, the command and the inverse's regressor of a loop driven by a few sinusoids --
it converges in a few directions and creeps in the others: on the 747 at ``dt = 0.5`` s the
controller parameter error goes from 0.107 to 0.094 in 1200 samples and the tracking error
stays at a few 1e-4 rad.  The least-squares form gives each row a gain *matrix* ``G_i``, a
state of the controller, which learns the correlation of ``zeta_i``:

* normalisation: ``m_i^2 = c_i + w^G_i zeta_i^T G_i zeta_i + w^chi_i chi_i^2 + sum w^eta
  etabar^2`` (the zeta part of :class:`adaptctl.mrac.Normalisation` replaced by the ``G_i`` metric);
* increment: ``Theta_i(t+1) = Pi_i[Theta_i(t) - sign(d*_i) G_i zeta_i eps_i / m_i^2]`` with
  ``Pi_i`` the projection onto the box (91) in the metric ``G_i^-1``
  (:func:`metric_projection`);
* information: ``G_i(t+1)^-1 = G_i(t)^-1 + lambda_i zeta_i zeta_i^T / m_i^2`` (the
  Sherman-Morrison form ``G - lambda G zeta zeta^T G / (m^2 + lambda zeta^T G zeta)``) while
  the accumulated information ``tau_i = sum lambda_i zeta_i^T G_i(0) zeta_i / m_i^2`` stays at
  most ``cap``; after that ``G_i`` is frozen and the law is a gradient law with the matrix
  gain ``G_i``.

``G_i(0)`` is the diagonal gain ``Gamma_i`` of the gradient law; entries with zero gain stay
frozen.  With ``V = 1/2 sum_i (|d*_i| Theta~_i^T G_i^-1 Theta~_i + d~_i^2 / gamma_i +
theta~_L,i^T Gamma_L^-1 theta~_L,i)`` (eq. (90) with ``G_i`` for ``Gamma_i``; ``G_i^-1`` on the
entries that adapt) and ``d0_i <= g w^G_i`` (``g < 2``, and the ``chi``, ``etabar`` weights as
in :mod:`adaptctl.mrac.normalisation`):

    ``V(t+1) - V(t) <= -(1 - g/2) sum_i eps_i^2 / m_i^2
    + 1/2 sum_i |d*_i| lambda_i (Theta~_i(t+1)^T zeta_i)^2 / m_i^2``

(the projection in the metric of ``V`` does not increase it).  The last term is what the
information adds; its sum over all time is at most ``1/2 |d*_i| cap R_i^2`` with ``R_i`` the
``G_i(0)^-1``-radius of the box, so ``sum eps_i^2 / m_i^2`` is finite as for the gradient law.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptctl.analysis.errors import InvalidValueError

__all__ = ["LeastSquares", "metric_projection", "information_update"]


@dataclass(frozen=True)
class LeastSquares:
    """Parameters of the least-squares adaptation of the LDU rows (module docstring).

    Parameters
    ----------
    weight : ndarray, shape (M,)
        ``w^G_i > 0``, the weight of ``zeta_i^T G_i zeta_i`` in ``m_i^2``; admissible when
        ``d0_i < 2 w^G_i``.
    rate : ndarray, shape (M,)
        ``lambda_i >= 0``, the information rate (0 keeps ``G_i = G_i(0)``: the gradient law).
    cap : float
        Bound of the accumulated information ``tau_i`` (> 0).

    Examples
    --------
    >>> ls = LeastSquares(weight=[1.2, 1.0], rate=[1.2, 1.0], cap=1e4)
    >>> ls.checked(2).weight.tolist()
    [1.2, 1.0]
    """

    weight: np.ndarray
    rate: np.ndarray
    cap: float

    def checked(self, M: int) -> LeastSquares:
        """This adaptation as float arrays, validated for ``M`` rows.

        Raises
        ------
        adaptctl.analysis.errors.InvalidValueError
            Wrong sizes, a weight that is not finite and positive, a negative or non-finite
            rate, or a cap that is not finite and positive.
        """
        w = np.asarray(self.weight, dtype=float).reshape(-1)
        r = np.asarray(self.rate, dtype=float).reshape(-1)
        if w.size != M or r.size != M:
            raise InvalidValueError(f"least_squares weight and rate need {M} entries each, got "
                                    f"{w.size} and {r.size}")
        if not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise InvalidValueError(f"least_squares.weight must be finite and positive, got "
                                    f"{w.tolist()}")
        if not np.all(np.isfinite(r)) or np.any(r < 0):
            raise InvalidValueError(f"least_squares.rate must be finite and >= 0, got "
                                    f"{r.tolist()}")
        cap = float(self.cap)
        if not (np.isfinite(cap) and cap > 0):
            raise InvalidValueError(f"least_squares.cap must be finite and positive, got {cap}")
        return LeastSquares(w, r, cap)


def information_update(G: np.ndarray, zeta: np.ndarray, g0: np.ndarray, rate: float,
                       m2: float, tau: float, cap: float, out: np.ndarray) -> float:
    """``G(t+1)`` into ``out`` and the new accumulated information ``tau`` (module docstring).

    ``G`` is ``(n, n)`` symmetric, ``g0`` the diagonal of ``G(0)``.  The update is skipped
    (``out = G``) when it would take ``tau`` beyond ``cap``.  Plain loops, so that the compiled
    kernel (:mod:`adaptctl.mrac.kernels`) runs the same arithmetic.

    Examples
    --------
    >>> G, z = np.eye(2), np.array([1.0, 0.0])
    >>> out = np.empty((2, 2))
    >>> information_update(G, z, np.ones(2), 1.0, 1.0, 0.0, 10.0, out)
    1.0
    >>> out.tolist()                     # (I + z z^T)^-1
    [[0.5, 0.0], [0.0, 1.0]]
    """
    n = zeta.shape[0]
    inc = 0.0
    for k in range(n):
        inc += g0[k] * zeta[k] * zeta[k]
    inc *= rate / m2
    if rate == 0.0 or tau + inc > cap:
        for j in range(n):
            for k in range(n):
                out[j, k] = G[j, k]
        return float(tau)
    v = np.zeros(n)
    q = 0.0
    for j in range(n):
        acc = 0.0
        for k in range(n):
            acc += G[j, k] * zeta[k]
        v[j] = acc
        q += zeta[j] * acc
    c = rate / (m2 + rate * q)
    for j in range(n):                            # the upper triangle, mirrored: symmetric
        for k in range(j, n):
            val = G[j, k] - c * v[j] * v[k]
            out[j, k] = val
            out[k, j] = val
    return float(tau + inc)


def metric_projection(x: np.ndarray, G: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                      out: np.ndarray) -> None:
    """Projection of ``x`` onto the box ``[lo, hi]`` in the metric ``G^-1`` into ``out``.

    ``argmin (theta - x)^T G^-1 (theta - x)`` over the box, by the primal active-set method
    for a strictly convex quadratic programme (Nocedal & Wright, *Numerical Optimization*,
    Algorithm 16.3) from the clipped ``x``: every iterate is in the box, and the method ends
    when the minimiser over the free entries has every bound multiplier of the right sign.
    Entries with ``G_jj = 0`` (frozen) are left as they are (they never leave the box).  ``G``
    symmetric positive definite on the other entries.  ``out`` may be ``x`` (in place): ``x``
    is copied before ``out`` changes, and a point inside the box is returned as it is.  Plain
    loops, so that the compiled kernel (:mod:`adaptctl.mrac.kernels`) runs the same arithmetic.

    A point outside the box whose gradient is not finite -- an entry NaN, or infinite where its
    side of the box is unbounded, or a non-finite metric: a diverging loop -- has no projection
    computed: the entries outside the box stay at the bound they overshoot (where an infinite
    overshoot's projection tends), the others are NaN.  No linear solve then sees a non-finite
    matrix (numba's ``np.linalg`` raises on one, numpy's returns what LAPACK makes of it).

    Examples
    --------
    >>> G = np.array([[1.0, 0.9], [0.9, 1.0]])
    >>> out = np.empty(2)
    >>> metric_projection(np.array([2.0, 0.0]), G, np.zeros(2), np.ones(2), out)
    >>> out.round(3).tolist()            # the correlated entry moves along
    [1.0, 0.0]
    """
    n = x.shape[0]
    na, outside = 0, False
    for j in range(n):
        out[j] = x[j]
        if G[j, j] > 0.0:
            na += 1
            if x[j] < lo[j] or x[j] > hi[j]:
                outside = True
    if not outside:
        return
    idx = np.zeros(na, dtype=np.int64)            # the entries that adapt
    c = 0
    for j in range(n):
        if G[j, j] > 0.0:
            idx[c] = j
            c += 1
    xa, la, ha = np.empty(na), np.empty(na), np.empty(na)
    th = np.empty(na)
    state = np.zeros(na, dtype=np.int64)          # -1 at lo, +1 at hi, 0 free
    for a in range(na):
        xa[a], la[a], ha[a] = x[idx[a]], lo[idx[a]], hi[idx[a]]
        th[a] = min(max(xa[a], la[a]), ha[a])
        if xa[a] < la[a]:
            state[a] = -1
        elif xa[a] > ha[a]:
            state[a] = 1
    Ga = np.empty((na, na))
    finite = True
    for a in range(na):
        for b in range(na):
            Ga[a, b] = G[idx[a], idx[b]]
            if not Ga[a, b] - Ga[a, b] == 0.0:
                finite = False
    H = np.linalg.inv(Ga) if finite else Ga
    g = np.empty(na)
    for _ in range(10 * na + 10):
        for a in range(na):                        # gradient H (theta - x)
            acc = 0.0
            for b in range(na):
                acc += H[a, b] * (th[b] - xa[b])
            g[a] = acc
            if not acc - acc == 0.0:
                finite = False
        if not finite:                             # no projection: the free entries NaN
            for a in range(na):
                if state[a] == 0:
                    th[a] = np.nan
            break
        nf = 0
        for a in range(na):
            if state[a] == 0:
                nf += 1
        free = np.zeros(nf, dtype=np.int64)
        c = 0
        for a in range(na):
            if state[a] == 0:
                free[c] = a
                c += 1
        if nf:                                     # step to the minimiser over the free set
            Hf, rhs = np.empty((nf, nf)), np.empty(nf)
            for a in range(nf):
                rhs[a] = -g[free[a]]
                for b in range(nf):
                    Hf[a, b] = H[free[a], free[b]]
            step = np.linalg.solve(Hf, rhs)
            alpha, block, side = 1.0, -1, 0
            for a in range(nf):
                f, s = free[a], step[a]
                if s < 0.0 and th[f] + alpha * s < la[f]:
                    alpha, block, side = (la[f] - th[f]) / s, f, -1
                elif s > 0.0 and th[f] + alpha * s > ha[f]:
                    alpha, block, side = (ha[f] - th[f]) / s, f, 1
            for a in range(nf):
                th[free[a]] += alpha * step[a]
            if block >= 0:                         # a bound blocks: it joins the working set
                th[block] = la[block] if side < 0 else ha[block]
                state[block] = side
                continue
            for a in range(na):
                acc = 0.0
                for b in range(na):
                    acc += H[a, b] * (th[b] - xa[b])
                g[a] = acc
        worst, jw = 0.0, -1                        # multipliers: g >= 0 at lo, <= 0 at hi
        for a in range(na):
            s = -g[a] if state[a] < 0 else (g[a] if state[a] > 0 else 0.0)
            if s > worst:
                worst, jw = s, a
        if jw < 0:
            break
        state[jw] = 0
    for a in range(na):
        out[idx[a]] = th[a]
