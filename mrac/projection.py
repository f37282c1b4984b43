"""Box parameter projection for adaptive laws (Tao & Burkholder (2011), Section III.B).

An adaptive law ``theta' = g`` (continuous time) or ``theta(t+1) = theta(t) + g`` (discrete
time) is modified so that every estimate stays in a known box ``lower <= theta <= upper``:

* continuous time, ``theta' = g + f`` with the projection term ``f`` cancelling the components of
  ``g`` that point out of the box at a face of the box (``theta_k <= lower_k`` and ``g_k < 0``,
  or ``theta_k >= upper_k`` and ``g_k > 0``); :func:`box_projection` returns ``g + f``;
* discrete time, the updated estimate is projected onto the box (component-wise nearest point);
  :func:`box_project` does that.

For a box that contains the true parameter, both modifications can only decrease the quadratic
parameter-error term ``(theta - theta*)^T Gamma^-1 (theta - theta*)`` of a Lyapunov function with a
diagonal ``Gamma``, so the stability proofs of the unprojected laws carry over.  Infinite bounds
mean no constraint on that side.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.validation import checked_array, checked_signal

__all__ = ["ParameterBox", "box_projection", "box_project"]


class ParameterBox:
    """Validated box ``lower <= theta <= upper`` for a parameter vector.

    Parameters
    ----------
    lower, upper : array_like or float
        Bounds, broadcast to length ``size``; ``-inf`` / ``inf`` mean unbounded.
    size : int
        Number of parameters.

    Raises
    ------
    adaptctl.analysis.errors.InvalidValueError
        If a bound is NaN or not a real number, or some ``lower_k > upper_k``.
    adaptctl.analysis.errors.ShapeError
        If a bound has the wrong length.

    Examples
    --------
    >>> box = ParameterBox([0.1, -np.inf], [np.inf, 0.0], size=2)
    >>> box.contains([0.5, -1.0])
    True
    >>> box.contains([0.0, -1.0])
    False
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike, size: int) -> None:
        self.size = int(size)
        self.lower = _broadcast(lower, self.size, "lower")
        self.upper = _broadcast(upper, self.size, "upper")
        bad = np.flatnonzero(self.lower > self.upper)
        if bad.size:
            k = int(bad[0])
            raise InvalidValueError(
                f"parameter box is empty: lower[{k}] = {self.lower[k]} > upper[{k}] = "
                f"{self.upper[k]}"
            )

    @classmethod
    def unbounded(cls, size: int) -> ParameterBox:
        """The box ``R^size`` (no projection)."""
        return cls(-np.inf, np.inf, size)

    def contains(self, theta: ArrayLike, atol: float = 0.0) -> bool:
        """Whether ``theta`` lies in the box enlarged by ``atol`` on each side."""
        theta = np.asarray(theta, dtype=float)
        return bool(np.all(theta >= self.lower - atol) and np.all(theta <= self.upper + atol))

    def check(self, theta: ArrayLike, name: str = "theta") -> np.ndarray:
        """Return ``theta`` as an array, raising ``ValueError`` if it is outside the box."""
        theta = _broadcast(theta, self.size, name)
        outside = np.flatnonzero((theta < self.lower) | (theta > self.upper))
        if outside.size:
            k = int(outside[0])
            raise InvalidValueError(
                f"{name}[{k}] = {theta[k]} is outside its projection bounds "
                f"[{self.lower[k]}, {self.upper[k]}]"
            )
        return theta

    def __repr__(self) -> str:
        return f"ParameterBox(lower={self.lower.tolist()}, upper={self.upper.tolist()})"


def _broadcast(value: ArrayLike, size: int, name: str) -> np.ndarray:
    arr = checked_signal(value, name)
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    arr = arr.reshape(-1)
    if arr.size != size:
        raise ShapeError(f"{name} must have {size} entries, got {arr.size}")
    if np.any(np.isnan(arr)):
        raise InvalidValueError(f"{name} contains NaN: {arr.tolist()}")
    return arr


def _checked_box(theta: ArrayLike, lower: ArrayLike, upper: ArrayLike
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``theta`` (finite) and the bounds (no NaN, ``lower <= upper``) as float arrays."""
    theta = checked_array(theta, "theta", allow_empty=True)
    lo, hi = checked_signal(lower, "lower"), checked_signal(upper, "upper")
    for name, bound in (("lower", lo), ("upper", hi)):
        if np.any(np.isnan(bound)):
            raise InvalidValueError(f"{name} contains NaN: {bound.tolist()}")
    try:
        lo_b, hi_b, _ = np.broadcast_arrays(lo, hi, theta)
    except ValueError:
        raise ShapeError(f"bounds of shapes {lo.shape} and {hi.shape} do not broadcast to "
                         f"theta's shape {theta.shape}") from None
    bad = np.flatnonzero(lo_b > hi_b)
    if bad.size:
        k = int(bad[0])
        raise InvalidValueError(f"parameter box is empty: lower[{k}] = {lo_b.flat[k]} > "
                                f"upper[{k}] = {hi_b.flat[k]}")
    return theta, lo, hi


def box_projection(
    theta: ArrayLike, dtheta: ArrayLike, lower: ArrayLike, upper: ArrayLike
) -> np.ndarray:
    """Continuous-time projected update ``g + f`` of an adaptive law ``theta' = g``.

    The components of ``dtheta`` that would move ``theta`` further out of ``[lower, upper]`` at
    (or beyond) a face are set to zero; all others pass unchanged (Tao & Burkholder (2011),
    projection term ``f_i`` of the laws (43)-(45), (104) and (117)).

    Parameters
    ----------
    theta, dtheta : array_like
        Current estimate and the unprojected derivative.
    lower, upper : array_like
        Bounds (same shape, or broadcastable).

    Returns
    -------
    numpy.ndarray
        The projected derivative.

    Examples
    --------
    >>> box_projection([0.1, 0.5], [-1.0, -1.0], [0.1, 0.1], [1.0, 1.0])
    array([ 0., -1.])
    """
    theta, lower, upper = _checked_box(theta, lower, upper)
    g = checked_array(dtheta, "dtheta", allow_empty=True).copy()
    out = ((theta <= lower) & (g < 0.0)) | ((theta >= upper) & (g > 0.0))
    g[out] = 0.0
    return g


def box_project(theta: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> np.ndarray:
    """Discrete-time projection of an updated estimate onto the box ``[lower, upper]``.

    Examples
    --------
    >>> box_project([0.05, 2.0, 0.5], 0.1, 1.0)
    array([0.1, 1. , 0.5])
    """
    theta, lower, upper = _checked_box(theta, lower, upper)
    return np.minimum(np.maximum(theta, lower), upper)
