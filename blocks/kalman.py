"""Discrete-time Kalman filter as a python-control block (filterpy's functional filter).

For the plant ``x[k+1] = A x[k] + B u[k] + w[k]``, ``z[k] = C x[k] + D u[k] + n[k]`` with
``w ~ N(0, Q)`` and ``n ~ N(0, R)`` the block's state is the *prior* ``[x_hat(k|k-1),
vec(P(k|k-1))]`` (``vec`` stacks columns).  At each sample it

1. corrects with the measurement: ``x_hat(k|k), P(k|k) = filterpy.kalman.update(x_hat(k|k-1),
   P(k|k-1), z[k] - D u[k], R, C)`` and outputs ``x_hat(k|k)``;
2. predicts: ``x_hat(k+1|k), P(k+1|k) = filterpy.kalman.predict(x_hat(k|k), P(k|k), A, Q, u[k],
   B)``, the next state.

``P(k|k-1)`` converges, for ``(A, C)`` detectable and ``(A, Q^(1/2))`` stabilisable, to the
stabilising solution of the discrete algebraic Riccati equation
``P = A P A^T - A P C^T (C P C^T + R)^-1 C P A^T + Q`` (``scipy.linalg.solve_discrete_are(A.T,
C.T, Q, R)``).

Layout of the module: the law is written once, entry by entry, as numba-compatible Python
(:func:`kalman_correct_into`, :func:`kalman_output_into`, :func:`kalman_update_into`): it
repeats filterpy's functional ``update`` (Joseph form, ``S^-1`` by Gauss-Jordan elimination
with partial pivoting) and ``predict``, which stay the independent reference of the tests. The
python-control system (:func:`kalman_filter`) calls it on floats and its numba kernel
(:func:`kalman_kernel`) is the same functions compiled
(:func:`adaptctl.analysis.simulation.kernels.compile_laws`), so both give the same numbers,
NaN and infinities included: a non-finite prior or measurement propagates (never an exception),
and an exactly singular ``S = C P C^T + R`` (impossible for ``R`` positive definite and ``P``
positive semidefinite) gives a NaN gain. Parameter vector
(:func:`~adaptctl.analysis.simulation.kernels.pack_params` slots): ``[n, m, p]``, then ``A``,
``B``, ``C``, ``D``, ``Q``, ``R``, each row-major.
"""

from __future__ import annotations

import functools

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.simulation import AdaptiveIOSystem
from adaptctl.analysis.simulation.kernels import (
    Kernel,
    attach_kernel,
    compile_laws,
    lazy_kernel,
    pack_params,
)
from adaptctl.analysis.validation import checked_signal

__all__ = ["kalman_correct_into", "kalman_filter", "kalman_kernel", "kalman_output",
           "kalman_output_into", "kalman_params", "kalman_update", "kalman_update_into",
           "kalman_work_size"]

# slots of the parameter vector
_DIMS, _A, _B, _C, _D, _Q, _R = range(7)


def _square(name: str, value, n: int) -> np.ndarray:
    arr = np.atleast_2d(checked_signal(value, name))
    if arr.shape == (1, 1) and n != 1:
        arr = arr[0, 0] * np.eye(n)
    if arr.shape != (n, n):
        raise ShapeError(f"{name} must be a {n}x{n} matrix (or a scalar), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidValueError(f"{name} must be finite")
    if not np.allclose(arr, arr.T, rtol=1e-10, atol=1e-14):
        raise InvalidValueError(f"{name} must be symmetric, got {arr.tolist()}")
    return 0.5 * (arr + arr.T)


def _psd(name: str, arr: np.ndarray, strict: bool) -> None:
    low = float(np.min(np.linalg.eigvalsh(arr)))
    scale = max(1.0, float(np.max(np.abs(arr))))
    if (strict and low <= 0) or (not strict and low < -1e-12 * scale):
        kind = "positive definite" if strict else "positive semidefinite"
        raise InvalidValueError(f"{name} must be {kind}, smallest eigenvalue {low:g}")


def kalman_params(A, B, C, D, Q, R) -> np.ndarray:
    """The parameter vector of the law for the plant ``(A, B, C, D)`` and covariances ``Q, R``.

    ``[n, m, p]``, then the matrices, as :func:`~adaptctl.analysis.simulation.kernels.pack_params`
    slots.

    Examples
    --------
    >>> p = kalman_params([[1.0]], [[1.0]], [[1.0]], [[0.0]], [[0.1]], [[1.0]])
    >>> int(p[0]), p[-3:].tolist()               # 7 slots, the last three D, Q and R
    (7, [0.0, 0.1, 1.0])
    """
    A, B, C, D, Q, R = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D, Q, R))
    return pack_params([A.shape[0], B.shape[1], C.shape[0]], A, B, C, D, Q, R)


# -- the law, written once: numba-compatible Python on floats (lists or float64 arrays) --------


def _at(p, slot):
    """Where the entries of slot ``slot`` of the parameter vector ``p`` start."""
    return int(p[1 + 3 * slot])


def _layout(n, q):
    """Offsets in the scratch of the law: ``P C^T``, ``[S | I]``, ``K``, ``y``, ``I - K C``,
    ``(I - K C) P``, ``K R`` and the end (``x_hat(k|k)`` at 0, ``P(k|k)`` at ``n``)."""
    pct = n + n * n
    aug = pct + n * q
    gain = aug + 2 * q * q
    res = gain + n * q
    ikc = res + q
    tmp = ikc + n * n
    kr = tmp + n * n
    return pct, aug, gain, res, ikc, tmp, kr, kr + n * q


def kalman_work_size(p) -> int:
    """Scratch entries the law needs for the parameter vector ``p``.

    Examples
    --------
    >>> kalman_work_size(kalman_params([[1.0]], [[1.0]], [[1.0]], [[0.0]], [[0.1]], [[1.0]]))
    10
    """
    d = _at(p, _DIMS)
    return _layout(int(p[d]), int(p[d + 2]))[-1]


def kalman_correct_into(x, u, p, work) -> None:
    """Measurement update ``filterpy.kalman.update(x_hat, P, z - D u, R, C)`` into ``work``.

    Reads the prior ``x = [x_hat(k|k-1), vec(P(k|k-1))]`` and the input ``u = [u, z]``; writes
    ``x_hat(k|k)`` to ``work[0:n]`` and ``P(k|k)`` (row-major) to ``work[n:n + n^2]``, the
    rest of :func:`kalman_work_size` entries being scratch: ``y = z - D u - C x_hat``, ``K = P
    C^T S^-1`` with ``S = C P C^T + R``, ``x_hat + K y`` and the Joseph form ``(I - K C) P (I -
    K C)^T + K R K^T``.
    """
    d = _at(p, _DIMS)
    n, m, q = int(p[d]), int(p[d + 1]), int(p[d + 2])
    oc, od, orr = _at(p, _C), _at(p, _D), _at(p, _R)
    w = 2 * q                                      # width of the augmented [S | I]
    xh, pp = 0, n                                  # x_hat(k|k), P(k|k)
    pct, aug, gain, res, ikc, tmp, kr, _ = _layout(n, q)   # [S | I] becomes [I | S^-1]
    for i in range(q):                             # y = (z - D u) - C x_hat
        acc = 0.0
        for j in range(m):
            acc += p[od + i * m + j] * u[j]
        z = u[m + i] - acc
        acc = 0.0
        for j in range(n):
            acc += p[oc + i * n + j] * x[j]
        work[res + i] = z - acc
    for i in range(n):                             # P C^T; vec(P) is column-major
        for k in range(q):
            acc = 0.0
            for j in range(n):
                acc += x[n + j * n + i] * p[oc + k * n + j]
            work[pct + i * q + k] = acc
    for k in range(q):                             # [S | I]
        for j in range(q):
            acc = 0.0
            for i in range(n):
                acc += p[oc + k * n + i] * work[pct + i * q + j]
            work[aug + k * w + j] = acc + p[orr + k * q + j]
            work[aug + k * w + q + j] = 1.0 if j == k else 0.0
    for col in range(q):                           # Gauss-Jordan, partial pivoting
        piv, best = col, abs(work[aug + col * w + col])
        for row in range(col + 1, q):
            if abs(work[aug + row * w + col]) > best:
                piv, best = row, abs(work[aug + row * w + col])
        if piv != col:
            for j in range(w):
                a, b = work[aug + col * w + j], work[aug + piv * w + j]
                work[aug + col * w + j], work[aug + piv * w + j] = b, a
        dia = work[aug + col * w + col]
        if dia == 0.0:                             # singular S: a NaN gain, not an exception
            dia = np.nan
        for j in range(w):
            work[aug + col * w + j] = work[aug + col * w + j] / dia
        for row in range(q):
            if row != col:
                f = work[aug + row * w + col]
                for j in range(w):
                    work[aug + row * w + j] = work[aug + row * w + j] - f * work[aug + col * w + j]
    for i in range(n):                             # K = P C^T S^-1, x_hat + K y
        for k in range(q):
            acc = 0.0
            for j in range(q):
                acc += work[pct + i * q + j] * work[aug + j * w + q + k]
            work[gain + i * q + k] = acc
        acc = 0.0
        for k in range(q):
            acc += work[gain + i * q + k] * work[res + k]
        work[xh + i] = x[i] + acc
    for i in range(n):                             # I - K C, K R
        for j in range(n):
            acc = 0.0
            for k in range(q):
                acc += work[gain + i * q + k] * p[oc + k * n + j]
            work[ikc + i * n + j] = (1.0 if i == j else 0.0) - acc
        for j in range(q):
            acc = 0.0
            for k in range(q):
                acc += work[gain + i * q + k] * p[orr + k * q + j]
            work[kr + i * q + j] = acc
    for i in range(n):                             # (I - K C) P
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += work[ikc + i * n + k] * x[n + j * n + k]
            work[tmp + i * n + j] = acc
    for i in range(n):                             # Joseph form
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += work[tmp + i * n + k] * work[ikc + j * n + k]
            acc2 = 0.0
            for k in range(q):
                acc2 += work[kr + i * q + k] * work[gain + j * q + k]
            work[pp + i * n + j] = acc + acc2


def kalman_output_into(t, x, u, p, out, work) -> None:
    """The filtered estimate ``x_hat(k|k)``, written into ``out``."""
    kalman_correct_into(x, u, p, work)
    for i in range(int(p[_at(p, _DIMS)])):
        out[i] = work[i]


def kalman_output(t, x, u, p) -> np.ndarray:
    """:func:`kalman_output_into` into a new array."""
    y = np.empty(int(p[_at(p, _DIMS)]))
    kalman_output_into(t, x, u, p, y, np.empty(kalman_work_size(p)))
    return y


def kalman_update_into(t, x, u, p, out, work) -> None:
    """The next prior ``[x_hat(k+1|k), vec(P(k+1|k))]`` (``filterpy.kalman.predict``) into ``out``.

    ``x_hat(k+1|k) = A x_hat(k|k) + B u`` and ``P(k+1|k) = A P(k|k) A^T + Q``, symmetrised
    (``(P + P^T) / 2``).
    """
    kalman_correct_into(x, u, p, work)
    d = _at(p, _DIMS)
    n, m, q = int(p[d]), int(p[d + 1]), int(p[d + 2])
    oa, ob, oq = _at(p, _A), _at(p, _B), _at(p, _Q)
    pp = n
    ap, pn = _layout(n, q)[4:6]                    # A P(k|k), P(k+1|k): over I - K C, (I - K C) P
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += p[oa + i * n + j] * work[j]
        acc2 = 0.0
        for j in range(m):
            acc2 += p[ob + i * m + j] * u[j]
        out[i] = acc + acc2
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += p[oa + i * n + k] * work[pp + k * n + j]
            work[ap + i * n + j] = acc
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += work[ap + i * n + k] * p[oa + j * n + k]
            work[pn + i * n + j] = acc + p[oq + i * n + j]
    for j in range(n):
        for i in range(n):
            out[n + j * n + i] = 0.5 * (work[pn + i * n + j] + work[pn + j * n + i])


def kalman_update(t, x, u, p) -> np.ndarray:
    """:func:`kalman_update_into` into a new array."""
    n = int(p[_at(p, _DIMS)])
    dx = np.empty(n + n * n)
    kalman_update_into(t, x, u, p, dx, np.empty(kalman_work_size(p)))
    return dx


@functools.cache
def _compiled() -> dict[str, object]:
    """The law's functions compiled (numba is imported on the first kernel)."""
    laws = (kalman_output, kalman_output_into, kalman_update, kalman_update_into)
    compiled = compile_laws(*laws, helpers=(_at, _layout, kalman_work_size, kalman_correct_into,
                                            kalman_output_into, kalman_update_into))
    return {law.__name__: fn for law, fn in zip(laws, compiled, strict=True)}


def kalman_kernel(A, B, C, D, Q, R) -> Kernel:
    """Kernel of :func:`kalman_filter` for the plant ``(A, B, C, D)`` and covariances.

    Examples
    --------
    >>> k = kalman_kernel([[1.0]], [[1.0]], [[1.0]], [[0.0]], [[0.1]], [[1.0]])
    >>> k.output(0.0, np.array([0.0, 1.0]), np.array([0.0, 2.0]), k.params)   # P = R
    array([1.])
    """
    c = _compiled()
    p = kalman_params(A, B, C, D, Q, R)
    return Kernel(c["kalman_output"], c["kalman_update"], p,
                  output_into=c["kalman_output_into"], update_into=c["kalman_update_into"],
                  work_size=kalman_work_size(p))


# -- python-control system --------------------------------------------------------------------


def _values(value, size: int, what: str, name: str) -> list[float]:
    """The state or input vector of the filter as floats; ``ValueError`` for a wrong length."""
    arr = checked_signal(value, what)
    if arr.shape != (size,):
        raise ShapeError(f"{name}: {what} must have shape ({size},), got {arr.shape}")
    return arr.tolist()


def kalman_filter(
    sys_d: control.StateSpace,
    Q: ArrayLike,
    R: ArrayLike,
    x0: ArrayLike | None = None,
    P0: ArrayLike | None = None,
    *,
    name: str = "kalman",
) -> control.NonlinearIOSystem:
    """Kalman state estimator for a discrete-time plant, as a ``NonlinearIOSystem``.

    Parameters
    ----------
    sys_d : control.StateSpace
        Discrete-time plant (``dt > 0``) with ``n`` states, ``m`` inputs and ``p`` measured
        outputs.
    Q : array_like
        Process-noise covariance ``n x n`` (symmetric positive semidefinite; a scalar means
        ``Q I``).
    R : array_like
        Measurement-noise covariance ``p x p`` (symmetric positive definite; scalar allowed).
    x0 : array_like, optional
        Prior mean of ``x[0]`` (default zeros).
    P0 : array_like, optional
        Prior covariance of ``x[0]`` (default the identity).
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Discrete system (same ``dt``) with inputs the plant inputs followed by the measurements
        (labelled with the plant's input and output labels), outputs ``xhat[i]`` (the filtered
        estimate ``x_hat(k|k)``) and states ``xhat_prior[i]`` then ``P[i,j]`` (``vec(P)``,
        column-major).  ``kf.x0`` is ``[x0, vec(P0)]``, the ``X0`` to simulate with.

    Raises
    ------
    ValueError
        Continuous-time plant, or ``Q``, ``R``, ``x0``, ``P0`` of wrong shape or definiteness.

    Notes
    -----
    The update and output functions are pure: both evaluate the law of the module
    (:func:`kalman_update_into`, :func:`kalman_output_into`, filterpy's functional ``update``
    and ``predict`` entry by entry) on the state vector, the numba kernel being the same law
    compiled.

    Examples
    --------
    >>> G = control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]], dt=1.0)
    >>> kf = kalman_filter(G, Q=0.1, R=1.0)
    >>> kf.input_labels, kf.output_labels, kf.state_labels
    (['u[0]', 'y[0]'], ['xhat[0]'], ['xhat_prior[0]', 'P[0,0]'])
    >>> float(kf.output(0, kf.x0, [0.0, 2.0])[0])  # P0 = R: halfway to z
    1.0
    """
    if not isinstance(sys_d, control.StateSpace):
        raise InvalidValueError(f"sys_d must be a control.StateSpace, got {type(sys_d).__name__}")
    if not sys_d.isdtime(strict=True):
        raise InvalidValueError(f"sys_d must be discrete time (dt > 0), got dt={sys_d.dt}")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys_d.A, sys_d.B, sys_d.C, sys_d.D))
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    Q = _square("Q", Q, n)
    R = _square("R", R, p)
    _psd("Q", Q, strict=False)
    _psd("R", R, strict=True)
    x0 = np.zeros(n) if x0 is None else checked_signal(x0, 'x0').reshape(-1)
    if x0.size != n:
        raise ShapeError(f"x0 must have {n} entries, got {x0.size}")
    P0 = np.eye(n) if P0 is None else _square("P0", P0, n)
    _psd("P0", P0, strict=False)
    nn = n * n
    packed = kalman_params(A, B, C, D, Q, R).tolist()
    work_size = kalman_work_size(packed)

    def outfcn(t, x, u, params):
        out = [0.0] * n
        kalman_output_into(t, _values(x, n + nn, "x", name), _values(u, m + p, "u", name),
                           packed, out, [0.0] * work_size)
        return np.array(out)

    def updfcn(t, x, u, params):
        out = [0.0] * (n + nn)
        kalman_update_into(t, _values(x, n + nn, "x", name), _values(u, m + p, "u", name),
                           packed, out, [0.0] * work_size)
        return np.array(out)

    kf = AdaptiveIOSystem(
        updfcn,
        outfcn,
        x0=np.concatenate((x0, P0.reshape(nn, order="F"))),
        inputs=list(sys_d.input_labels) + list(sys_d.output_labels),
        outputs=vector_names("xhat", n),
        states=vector_names("xhat_prior", n)
        + [f"P[{i},{j}]" for j in range(n) for i in range(n)],
        dt=sys_d.dt,
        name=name,
    )
    return attach_kernel(kf, lazy_kernel(__name__, "kalman_kernel", A, B, C, D, Q, R))
