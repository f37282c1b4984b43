"""The range of every option of the adaptive designs, each checked by one function.

The options of :func:`adaptctl.mrac.design_mrac` (:class:`adaptctl.mrac.MRACGains`,
:class:`adaptctl.mrac.ProjectionBounds`), of :func:`adaptctl.mrac.design_state_tracking` and the
arguments of the controller factories they feed (:func:`adaptctl.mrac.ldu_adaptive_controller`,
:func:`adaptctl.mrac.sdu_adaptive_controller`) that carry the same quantity are checked here, so
that a quantity has one range wherever it enters: an adaptation gain (``Gamma_i``, ``gamma_i``,
``Gamma_L``, ``Gamma_P``, Tao & Burkholder (2011), eqs. (86)-(94)) is finite and ``>= 0`` (0
freezes), an explicit diagonal gain ``Gamma_i`` finite and ``> 0``, the eigenvalue bounds of the
SDU estimate ``P`` satisfy ``0 < lower <= upper``, a projection box (eqs. (85)-(91)) is real,
without NaN and non-empty.  Each function takes the option's name (for the message) and its
value, and returns the value in one canonical, immutable form (floats and tuples), or raises
:class:`~adaptctl.analysis.errors.InvalidValueError` /
:class:`~adaptctl.analysis.errors.ShapeError` naming the option and the offending value.

Examples
--------
>>> nonnegative("gains.L", 0.6)
0.6
>>> in_open_interval("gains.step", 2.5, 2.0)
Traceback (most recent call last):
...
adaptctl.analysis.errors.InvalidValueError: gains.step must be in (0, 2), got 2.5
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping, Sequence
from typing import Any

import numpy as np

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.validation import checked_scalar, checked_signal
from adaptctl.mrac.projection import ParameterBox

__all__ = ["check_choice", "check_known_keys", "nonnegative", "positive", "in_open_interval",
           "nonnegative_rows", "positive_rows", "row_gain_vectors", "box", "eigenvalue_bounds",
           "as_array"]

#: A vector option in canonical form: one float (the same for every row) or a tuple of floats.
Rows = float | tuple[float, ...]


def check_choice(name: str, value: Any, allowed: Collection) -> None:
    """Refuse a value outside a finite set of choices.

    Examples
    --------
    >>> check_choice("method", "qr", ("ldu", "sdu"))
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: method must be one of ['ldu', 'sdu'], got 'qr'
    """
    if value not in allowed:
        raise InvalidValueError(f"{name} must be one of {list(allowed)}, got {value!r}")


def check_known_keys(what: str, options: Mapping, known: Sequence[str]) -> None:
    """Refuse a mapping of options with a key outside ``known``, naming it and the valid keys.

    Examples
    --------
    >>> check_known_keys("gains", {"speed": 1}, ("rate", "inverse"))
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: unknown gains keys ['speed']; known: ['rate',
    'inverse']
    """
    if not isinstance(options, Mapping):
        raise InvalidValueError(f"{what} must be a mapping of option names to values, got "
                                f"{type(options).__name__}")
    unknown = sorted((k for k in options if k not in known), key=str)
    if unknown:
        raise InvalidValueError(f"unknown {what} keys {unknown}; known: {list(known)}")


def nonnegative(name: str, value: Any) -> float:
    """An adaptation gain or rate: a finite number ``>= 0`` (0 freezes)."""
    return checked_scalar(value, name, nonnegative=True)


def positive(name: str, value: Any) -> float:
    """A finite number ``> 0`` (a filter pole, a floor, a cap, a half-width)."""
    return checked_scalar(value, name, positive=True)


def in_open_interval(name: str, value: Any, upper: float) -> float:
    """A finite number in ``(0, upper)`` (a fraction of an admissible discrete gain or step)."""
    x = checked_scalar(value, name)
    if not 0 < x < upper:
        raise InvalidValueError(f"{name} must be in (0, {upper:g}), got {x!r}")
    return x


def _rows(name: str, value: Any, check: Callable[[str, Any], float]) -> Rows:
    """One float, or a tuple of floats for a vector, each entry passed through ``check``."""
    arr = checked_signal(value, name)
    if arr.ndim == 0:
        return check(name, float(arr))
    if arr.ndim != 1:
        raise ShapeError(f"{name} must be a number or a vector, got shape {arr.shape}")
    return tuple(check(f"{name}[{k}]", float(v)) for k, v in enumerate(arr))


def nonnegative_rows(name: str, value: Any) -> Rows:
    """A gain per row (``gamma_i``): one number for all rows or one per row, each ``>= 0``.

    Examples
    --------
    >>> nonnegative_rows("gains.d", [0.6, 0.0])
    (0.6, 0.0)
    """
    return _rows(name, value, nonnegative)


def positive_rows(name: str, value: Any) -> Rows:
    """A positive bound per row (``d0_i``): one number for all rows or one per row, each ``> 0``.

    Examples
    --------
    >>> positive_rows("bounds.d0", [0.3, 0.0])
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: bounds.d0[1] must be finite and positive, got 0.0
    """
    return _rows(name, value, positive)


def row_gain_vectors(name: str, value: Any) -> tuple[Rows, ...]:
    """Explicit diagonal gains ``Gamma_i`` (eq. (86)): one positive number or vector per row.

    The lengths (the number of rows ``M`` and each row's size ``q_i``) are the design's and are
    checked where it is known (:func:`as_array`).

    Examples
    --------
    >>> row_gain_vectors("gains.Gamma", [1e-3, [2e-3, 1e-3]])
    (0.001, (0.002, 0.001))
    """
    rows = isinstance(value, Sequence) and not isinstance(value, str | bytes) or (
        isinstance(value, np.ndarray) and value.ndim > 0)
    if not rows:
        raise ShapeError(f"{name} must hold one gain vector per row, got {value!r}")
    return tuple(positive_rows(f"{name}[{i}]", row) for i, row in enumerate(value))


def box(name: str, value: Any) -> tuple[Any, Any]:
    """A projection box ``(lower, upper)`` (eqs. (85)-(91)): real bounds, ``-inf``/``inf`` for
    none, no NaN, ``lower <= upper`` entry by entry (the check of
    :class:`adaptctl.mrac.ParameterBox`); each a number or nested tuples of its shape.

    Examples
    --------
    >>> box("bounds.d", ([0.1, -3.0], [3.0, -0.1]))
    ((0.1, -3.0), (3.0, -0.1))
    >>> box("bounds.d", (1.0, 0.5))
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: bounds.d: parameter box is empty: lower[0] = 1.0 >
    upper[0] = 0.5
    """
    if not _is_pair(value):
        raise ShapeError(f"{name} must be a pair (lower, upper), got {value!r}")
    lower, upper = (checked_signal(v, f"{name} {side}")
                    for v, side in zip(value, ("lower", "upper"), strict=True))
    try:
        lo, hi = np.broadcast_arrays(lower, upper)
    except ValueError:
        raise ShapeError(f"{name}: lower of shape {lower.shape} and upper of shape "
                         f"{upper.shape} do not broadcast") from None
    try:
        ParameterBox(lo.ravel(), hi.ravel(), lo.size)
    except InvalidValueError as exc:
        raise InvalidValueError(f"{name}: {exc}") from None
    return _frozen(lower), _frozen(upper)


def _is_pair(value: Any) -> bool:
    return isinstance(value, Sequence | np.ndarray) and not isinstance(value, str | bytes) \
        and len(value) == 2


def _frozen(arr: np.ndarray) -> Any:
    """A float array as a float or nested tuples of floats (hashable, immutable)."""
    if arr.ndim == 0:
        return float(arr)
    return tuple(_frozen(row) for row in arr)


def eigenvalue_bounds(name: str, value: Any) -> tuple[float, float]:
    """Eigenvalue bounds ``0 < lower <= upper`` of the SDU estimate ``P`` (eq. (94)); ``upper``
    may be ``inf``.

    Examples
    --------
    >>> eigenvalue_bounds("P_bounds", (0.5, float("inf")))
    (0.5, inf)
    """
    arr = checked_signal(value, name)
    if arr.shape != (2,):
        raise ShapeError(f"{name} must be a pair (lower, upper), got {value!r}")
    lo, hi = float(arr[0]), float(arr[1])
    if not (np.isfinite(lo) and lo > 0 and hi >= lo):
        raise InvalidValueError(f"{name} must satisfy 0 < lower <= upper, got {[lo, hi]}")
    return lo, hi


def as_array(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """A canonical option value as a float array broadcast to the design's ``shape``.

    Examples
    --------
    >>> as_array("gains.d", 0.6, (2,))
    array([0.6, 0.6])
    >>> as_array("gains.d", (0.6, 0.6, 0.6), (2,))
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.ShapeError: gains.d must be a number or have shape (2,), got shape (3,)
    """
    arr = np.asarray(value, dtype=float)
    try:
        return np.broadcast_to(arr, shape).copy()
    except ValueError:
        raise ShapeError(f"{name} must be a number or have shape {tuple(shape)}, got shape "
                         f"{arr.shape}") from None
