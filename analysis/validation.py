"""Checks of numeric arguments, with messages that name the argument and the offending value."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["checked_vector"]


def checked_vector(value: ArrayLike, name: str, length: int, *, positive: bool = False,
                   broadcast: bool = False) -> np.ndarray:
    """A float vector of ``length`` finite entries (all ``> 0`` if ``positive``).

    Parameters
    ----------
    value : array_like
        The argument.
    name : str
        Its name, for the error message.
    length : int
        Required length.
    positive : bool, optional
        Require every entry to be positive.
    broadcast : bool, optional
        Accept a scalar and repeat it ``length`` times.

    Returns
    -------
    ndarray, shape (length,)

    Raises
    ------
    ValueError
        If the shape is wrong, an entry is not finite, or (``positive``) an entry is ``<= 0``.

    Examples
    --------
    >>> checked_vector(2.0, "c", 3, positive=True, broadcast=True)
    array([2., 2., 2.])
    >>> checked_vector([1.0, -1.0], "gain", 2, positive=True)
    Traceback (most recent call last):
    ...
    ValueError: gain must be finite and positive, got [1.0, -1.0]
    """
    arr = np.asarray(value, dtype=float)
    if broadcast and arr.ndim == 0:
        arr = np.full(length, float(arr))
    if arr.shape != (length,):
        raise ValueError(f"{name} must have length {length}, got shape {arr.shape}")
    if positive and not (np.all(np.isfinite(arr)) and np.all(arr > 0)):
        raise ValueError(f"{name} must be finite and positive, got {arr.tolist()}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr
