"""Stable error filters ``h_i = 1/f_i(D)`` of the MRAC error models (Tao & Burkholder (2011),
filters ``h_i(D)`` and ``H(D) xi_m(D)`` of eqs. (75)-(80)).

A filter ``1/f(D)``, ``f(D) = D^n + f_(n-1) D^(n-1) + ... + f_0``, applied to ``k`` signals at once
is realised in companion (phase-variable) form with states ``W = [w, D w, ..., D^(n-1) w]`` per
signal: ``D[W_j] = W_(j+1)`` and ``D[W_(n-1)] = s - sum_j f_j W_j``.  ``D`` is ``d/dt`` in
continuous
time and the advance operator in discrete time, so the same arrays serve both (discrete
``f(z) = z^n`` is a chain of ``n`` delays).  Then ``h[s] = w = W_0`` and, for any polynomial ``p``
of degree at most ``n``, the proper filter ``p(D)/f(D)`` applied to ``s`` is
``sum_(j<n) p_j W_j + p_n (s - sum_j f_j W_j)`` -- which is how ``H(D) xi_m(D)[e]`` is computed from
``e`` without differentiating it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["monic_stable", "companion_derivative", "proper_filter_output", "default_filters"]


def monic_stable(coeffs: ArrayLike, dt: float | None = None, name: str = "f") -> np.ndarray:
    """Validate a monic stable polynomial (highest power first) and return it as an array.

    Raises
    ------
    ValueError
        If it is not monic, has degree 0 or is not stable (roots in the open left half plane;
        discrete: inside the open unit disc).

    Examples
    --------
    >>> monic_stable([1.0, 2.0, 1.0])
    array([1., 2., 1.])
    """
    c = np.atleast_1d(np.asarray(coeffs, dtype=float))
    if c.ndim != 1 or c.size < 2:
        raise ValueError(f"{name} must be a polynomial of degree >= 1, got {c.tolist()}")
    if not np.isfinite(c).all() or c[0] != 1.0:
        raise ValueError(f"{name} must be monic (leading coefficient 1), got {c.tolist()}")
    roots = np.roots(c)
    discrete = dt is True or (dt is not None and dt is not False and dt > 0)
    unstable = np.abs(roots) >= 1.0 if discrete else roots.real >= 0.0
    if np.any(unstable):
        where = "inside the unit circle" if discrete else "in the open left half plane"
        raise ValueError(f"{name} = {c.tolist()} must have all roots {where}, got {roots}")
    return c


def companion_derivative(W: np.ndarray, s: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``D[W]`` for the companion realisation of ``1/f(D)``.

    Parameters
    ----------
    W : ndarray, shape (k, n)
        Filter states of ``k`` signals, ``W[:, j] = D^j w``.
    s : ndarray, shape (k,)
        Filter inputs.
    f : ndarray, shape (n + 1,)
        Monic polynomial, highest power first.

    Examples
    --------
    >>> companion_derivative(np.array([[1.0, 2.0]]), np.array([3.0]), np.array([1.0, 3.0, 2.0]))
    array([[ 2., -5.]])
    """
    dW = np.empty_like(W)
    dW[:, :-1] = W[:, 1:]
    dW[:, -1] = s - W @ f[:0:-1]
    return dW


def proper_filter_output(W: np.ndarray, s: np.ndarray, p: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Output of ``p(D)/f(D)`` applied to the signals whose ``1/f`` states are ``W``.

    ``p`` (highest power first) must have degree at most ``deg f``.

    Examples
    --------
    >>> W = np.array([[1.0, 2.0]]); s = np.array([3.0]); f = np.array([1.0, 3.0, 2.0])
    >>> proper_filter_output(W, s, np.array([1.0, 0.0, 0.0]), f)  # D^2 w
    array([-5.])
    """
    n = f.size - 1
    if p.size - 1 > n:
        raise ValueError(f"p(D)/f(D) is improper: deg p = {p.size - 1} > deg f = {n}")
    pp = np.zeros(n + 1)
    pp[n + 1 - p.size:] = p
    low = pp[:0:-1]  # p_0 .. p_(n-1)
    top = pp[0]
    return W @ (low - top * f[:0:-1]) + top * s


def default_filters(row_degrees: list[int], diagonal: list[np.ndarray], dt: float | None,
                    a: float = 1.0) -> list[np.ndarray]:
    """Default ``f_i``: degree ``n_i`` = largest row degree of ``xi_m`` in rows ``1..i``.

    Continuous time ``f_i = d_i(D) (D + a)^(n_i - deg d_i)`` (so ``f_1 = d_1``); discrete time
    ``f_i = D^(n_i)`` (a chain of delays).

    Examples
    --------
    >>> [f.tolist() for f in default_filters([2, 3], [np.array([1., 2., 1.])] * 2, None)]
    [[1.0, 2.0, 1.0], [1.0, 3.0, 3.0, 1.0]]
    """
    out = []
    for i in range(len(row_degrees)):
        n_i = max(row_degrees[: i + 1])
        if dt:
            f = np.zeros(n_i + 1)
            f[0] = 1.0
        else:
            f = np.asarray(diagonal[i], dtype=float)
            for _ in range(n_i - (f.size - 1)):
                f = np.polymul(f, [1.0, a])
        out.append(f)
    return out
