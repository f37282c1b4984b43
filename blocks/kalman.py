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
"""

from __future__ import annotations

import control
import numpy as np
from filterpy.kalman import predict, update
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.simulation import AdaptiveIOSystem
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.analysis.validation import checked_signal

__all__ = ["kalman_filter"]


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
    The update and output functions are pure: both rebuild ``(x_hat, P)`` from the state
    vector and call filterpy's functional ``update`` and ``predict``.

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

    def corrected(x, u):
        xh = x[:n]
        P = x[n:].reshape(n, n, order="F")
        z = u[m:] - D @ u[:m]
        return update(xh, P, z, R, C)

    def outfcn(t, x, u, params):
        return corrected(x, u)[0]

    def updfcn(t, x, u, params):
        xh, P = corrected(x, u)
        xh, P = predict(xh, P, A, Q, u[:m], B)
        return np.concatenate((xh, (0.5 * (P + P.T)).reshape(nn, order="F")))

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
    return attach_kernel(kf, lazy_kernel("adaptctl.blocks.kalman_kernels",
                                         "kalman_kernel", A, B, C, D,
                                         Q, R))
