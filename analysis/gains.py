"""Empirical L2 gains and dissipation checks along simulated trajectories.

For a nonlinear closed loop no frequency-domain bound is available, but a simulation gives
evidence: the energy ratio ``sqrt(int |y|^2 dt / int |w|^2 dt)`` is a lower bound on the L2 gain
from ``w`` to ``y`` (from a zero initial state), and when a storage function ``V(x)`` is known the
dissipation inequality ``dV/dt + |y|^2 - gamma^2 |w|^2 <= 0`` can be checked pointwise.  This is
the empirical side of the finite-gain property of Abareghi (2015), Definition 3.1
(``int |y|^2 <= gamma^2 int |w|^2`` from a zero initial state), which the dissipation
inequality implies by integration, as in the backstepping designs there (inequalities (3-9),
(4-37)).

Signals follow the python-control convention: a signal array has shape ``(nsignals, ntimes)``;
a one-dimensional array of length ``ntimes`` is one signal.  Integrals use the trapezoidal rule
on the (possibly non-uniform) time grid.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import trapezoid

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.validation import checked_scalar, checked_signal

__all__ = ["l2_gain", "signal_energy", "dissipation_rate", "dissipation_margin"]


def _timepts(timepts: ArrayLike) -> np.ndarray:
    t = checked_signal(timepts, "timepts")
    if t.ndim != 1 or t.size < 2:
        raise ShapeError(f"timepts must be a 1-D array of at least 2 points, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise InvalidValueError("timepts must be finite, got a non-finite entry")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise InvalidValueError(
            f"timepts must be strictly increasing, got t[{k}]={t[k]} followed by "
            f"t[{k + 1}]={t[k + 1]}"
        )
    return t


def _signal(values: ArrayLike, ntimes: int, name: str) -> np.ndarray:
    """Signal as a (nsignals, ntimes) float array, validated against the time grid."""
    x = checked_signal(values, name)
    if x.ndim == 1:
        x = x[np.newaxis, :]
    if x.ndim != 2:
        raise ShapeError(f"{name} must have shape (nsignals, ntimes), got shape {x.shape}")
    if x.shape[1] != ntimes:
        hint = " (transpose it: signals are rows)" if x.shape[0] == ntimes else ""
        raise ShapeError(
            f"{name} must have {ntimes} samples along its last axis to match timepts, "
            f"got shape {x.shape}{hint}"
        )
    if not np.all(np.isfinite(x)):
        raise InvalidValueError(f"{name} must be finite, got a non-finite sample")
    return x


def signal_energy(timepts: ArrayLike, x: ArrayLike) -> float:
    """Energy ``int |x(t)|^2 dt`` of a sampled signal (trapezoidal rule).

    Parameters
    ----------
    timepts : array_like, shape (N,)
        Strictly increasing sample times.
    x : array_like, shape (k, N) or (N,)
        Samples, one row per signal component.

    Returns
    -------
    float
        The squared L2 norm of ``x`` over ``[timepts[0], timepts[-1]]``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> round(signal_energy(t, np.ones((2, t.size))), 12)
    2.0
    """
    t = _timepts(timepts)
    xs = _signal(x, t.size, "x")
    return float(trapezoid(np.sum(xs**2, axis=0), t))


def l2_gain(timepts: ArrayLike, w: ArrayLike, y: ArrayLike) -> float:
    """Empirical L2 gain ``sqrt(int |y|^2 dt / int |w|^2 dt)`` of one simulated trajectory.

    From a zero initial state this is a lower bound on the L2 (for linear systems, H-infinity)
    gain from ``w`` to ``y``; cf. the finite-gain definition of Abareghi (2015),
    Definition 3.1.

    Parameters
    ----------
    timepts : array_like, shape (N,)
        Strictly increasing sample times.
    w : array_like, shape (m, N) or (N,)
        Input (disturbance) samples.
    y : array_like, shape (p, N) or (N,)
        Output samples on the same grid.

    Returns
    -------
    float
        The energy ratio's square root.

    Raises
    ------
    ValueError
        If the grid or the signals are malformed, or ``w`` has zero energy.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 1001)
    >>> w = np.sin(t)
    >>> round(l2_gain(t, w, 3.0 * w), 12)
    3.0
    """
    t = _timepts(timepts)
    ew = signal_energy(t, w)
    ey = signal_energy(t, y)
    if not ew > 0.0:
        raise InvalidValueError(f"the input w must have positive energy, got int |w|^2 dt = {ew}")
    return float(np.sqrt(ey / ew))


def dissipation_rate(
    timepts: ArrayLike,
    V: ArrayLike,
    y: ArrayLike,
    w: ArrayLike,
    gamma: float,
    Vdot: ArrayLike | None = None,
) -> np.ndarray:
    """Pointwise supply balance ``dV/dt + |y|^2 - gamma^2 |w|^2`` along a trajectory.

    Parameters
    ----------
    timepts : array_like, shape (N,)
        Strictly increasing sample times.
    V : array_like, shape (N,)
        Storage function evaluated along the trajectory.
    y, w : array_like, shape (p, N) / (m, N) or (N,)
        Output and disturbance samples.
    gamma : float
        Candidate gain, ``gamma > 0``.
    Vdot : array_like, shape (N,), optional
        Exact ``dV/dt`` along the trajectory.  If omitted it is estimated by second-order finite
        differences (``numpy.gradient`` on the non-uniform grid), whose error is
        ``O(h^2 |V'''|)``.

    Returns
    -------
    ndarray, shape (N,)
        The dissipation inequality holds where the entries are ``<= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 5)
    >>> dissipation_rate(t, np.zeros(5), np.ones(5), np.ones(5), 2.0)
    array([-3., -3., -3., -3., -3.])
    """
    t = _timepts(timepts)
    gamma = checked_scalar(gamma, "gamma")
    if not (np.isfinite(gamma) and gamma > 0.0):
        raise ShapeError(f"gamma must be a positive finite number, got {gamma}")
    v = _signal(V, t.size, "V")
    if v.shape[0] != 1:
        raise ShapeError(f"V must be a scalar storage function (shape (N,)), got shape {v.shape}")
    if Vdot is None:
        vdot = np.gradient(v[0], t, edge_order=2) if t.size > 2 else np.gradient(v[0], t)
    else:
        vd = _signal(Vdot, t.size, "Vdot")
        if vd.shape[0] != 1:
            raise ShapeError(f"Vdot must have shape (N,), got shape {vd.shape}")
        vdot = vd[0]
    ys = _signal(y, t.size, "y")
    ws = _signal(w, t.size, "w")
    return vdot + np.sum(ys**2, axis=0) - gamma**2 * np.sum(ws**2, axis=0)


def dissipation_margin(
    timepts: ArrayLike,
    V: ArrayLike,
    y: ArrayLike,
    w: ArrayLike,
    gamma: float,
    Vdot: ArrayLike | None = None,
) -> float:
    """Largest value of ``dV/dt + |y|^2 - gamma^2 |w|^2`` along a trajectory.

    A non-positive margin means the storage function ``V`` certifies, along this trajectory,
    the dissipation inequality behind the L2-gain bound ``gamma``; integrating it gives the
    finite-gain estimate of Abareghi (2015), Definition 3.1 (cf. the backstepping
    inequalities (3-9) and (4-37) there).  See
    :func:`dissipation_rate` for the arguments.

    Returns
    -------
    float
        ``max_t (dV/dt + |y|^2 - gamma^2 |w|^2)``.

    Examples
    --------
    Scalar system ``x' = -x + w``, ``y = x`` with storage ``V = x^2`` and ``gamma = 1``:
    ``V' + y^2 - w^2 = -(x - w)^2 <= 0``.

    >>> import numpy as np
    >>> t = np.linspace(0.0, 5.0, 501)
    >>> w = np.sin(3 * t)
    >>> x = (3 * np.exp(-t) + np.sin(3 * t) - 3 * np.cos(3 * t)) / 10
    >>> Vdot = 2 * x * (-x + w)
    >>> dissipation_margin(t, x**2, x, w, 1.0, Vdot=Vdot) <= 0.0
    True
    """
    return float(np.max(dissipation_rate(timepts, V, y, w, gamma, Vdot=Vdot)))
