"""Checks of numeric arguments, with messages that name the argument and the offending value.

Every public entry point of the library passes its numeric arguments through these checks, so
bad input (NaN/inf, ``None``/JSON ``null``, complex numbers, strings, ragged or empty arrays,
wrong shapes, models above :data:`MAX_STATES`) ends in an
:class:`~adaptctl.analysis.errors.AdaptctlError`
subclass that names the condition and the value:

* :class:`~adaptctl.analysis.errors.InvalidValueError`: not a real finite number, or out of range;
* :class:`~adaptctl.analysis.errors.ShapeError`: ragged, empty or wrongly shaped;
* :class:`~adaptctl.analysis.errors.SizeLimitError`: a state-space model with more than
  :data:`MAX_STATES` states or :data:`MAX_CHANNELS` inputs/outputs.
"""

from __future__ import annotations

import math
import numbers

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError, ShapeError, SizeLimitError

__all__ = [
    "MAX_CHANNELS",
    "MAX_STATES",
    "check_size",
    "checked_array",
    "checked_dt",
    "checked_scalar",
    "checked_signal",
    "checked_state_data",
    "checked_statespace",
    "checked_vector",
]

#: Largest number of states of a model accepted by the library's analyses (a 2000-state plant
#: made ``interactor`` run for minutes; see ``benchmarks/size_limits.py``).
MAX_STATES = 1000
#: Largest number of inputs or outputs of a model.
MAX_CHANNELS = 100


def _preview(value, limit: int = 80) -> str:
    """Short ``repr`` of an offending value for an error message."""
    text = repr(value.tolist() if isinstance(value, np.ndarray) else value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def checked_array(value: ArrayLike, name: str, *, ndim: int | None = None,
                  shape: tuple[int | None, ...] | None = None,
                  allow_empty: bool = False) -> np.ndarray:
    """``value`` as a float array of real finite numbers, or a named error.

    Parameters
    ----------
    value : array_like
        The argument (nested lists, an array, a number).
    name : str
        Its name, for the error message.
    ndim : int, optional
        Required number of dimensions.
    shape : tuple, optional
        Required shape; ``None`` entries match any length.
    allow_empty : bool, optional
        Accept an array with no entries.

    Returns
    -------
    ndarray of float

    Raises
    ------
    InvalidValueError
        ``None``/``null``, strings, booleans, complex or non-finite entries.
    ShapeError
        A ragged nesting, an empty array, or the wrong ``ndim``/``shape``.

    Examples
    --------
    >>> checked_array([[1, 2], [3, 4]], "A", shape=(2, 2))
    array([[1., 2.],
           [3., 4.]])
    >>> checked_array([[1.0, None]], "A")
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: A must hold numbers, got a null/None entry in [[1.0,
    None]]
    >>> checked_array([[1.0, 2.0], [3.0]], "A")
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.ShapeError: A is ragged (rows of different lengths): [[1.0, 2.0],
    [3.0]]
    """
    if isinstance(value, str | bytes):
        raise InvalidValueError(f"{name} must be numeric, got the string {_preview(value)}")
    if value is None:
        raise InvalidValueError(f"{name} must hold numbers, got None/null")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        raise ShapeError(f"{name} is ragged (rows of different lengths): "
                         f"{_preview(value)}") from None
    if arr.dtype == object:
        flat = list(arr.ravel())
        if any(v is None for v in flat):
            raise InvalidValueError(
                f"{name} must hold numbers, got a null/None entry in {_preview(value)}")
        if any(isinstance(v, list | tuple | np.ndarray) for v in flat):
            raise ShapeError(f"{name} is ragged (rows of different lengths): {_preview(value)}")
        if any(isinstance(v, complex | np.complexfloating) for v in flat):
            raise InvalidValueError(f"{name} must be real, got complex entries {_preview(value)}")
        if not all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in flat):
            raise InvalidValueError(f"{name} must hold numbers, got {_preview(value)}")
        arr = arr.astype(float)
    kind = arr.dtype.kind
    if kind == "c":
        raise InvalidValueError(f"{name} must be real, got complex entries {_preview(arr)}")
    if kind == "b":
        raise InvalidValueError(f"{name} must hold numbers, got booleans {_preview(arr)}")
    if kind not in "iuf":
        raise InvalidValueError(f"{name} must hold numbers, got {_preview(value)} "
                                f"(dtype {arr.dtype})")
    arr = arr.astype(float)
    if ndim is not None and arr.ndim != ndim:
        raise ShapeError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if shape is not None and (arr.ndim != len(shape) or any(
            want is not None and got != want for got, want in zip(arr.shape, shape,
                                                                   strict=True))):
        want = "(" + ", ".join("any" if w is None else str(w) for w in shape) + ")"
        raise ShapeError(f"{name} must have shape {want}, got shape {arr.shape}")
    if arr.size == 0 and not allow_empty:
        raise ShapeError(f"{name} must not be empty, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidValueError(f"{name} must be finite, got {_preview(arr)}")
    return arr


def checked_signal(value: ArrayLike, name: str) -> np.ndarray:
    """A signal sample (or samples) as a float array; NaN and inf are kept.

    Unlike :func:`checked_array` the values need not be finite: a non-finite sample is how a
    diverging simulation shows, and the blocks propagate it so that the divergence detection
    sees it (never mapping it to a finite value).  ``None``, strings, booleans and complex
    numbers are refused with :class:`~adaptctl.analysis.errors.InvalidValueError` (numpy would raise
    ``TypeError`` or silently drop the imaginary part).

    Examples
    --------
    >>> checked_signal([1.0, float("nan")], "v")
    array([ 1., nan])
    >>> checked_signal(1 + 2j, "v")
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: v must be real, got complex (1+2j)
    """
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        return value.astype(float, copy=False)
    if isinstance(value, float):
        return np.asarray(value)
    if isinstance(value, str | bytes) or value is None:
        raise InvalidValueError(f"{name} must be a real number or array, got {_preview(value)}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        raise ShapeError(f"{name} is ragged: {_preview(value)}") from None
    kind = arr.dtype.kind
    if kind == "c" or (kind == "O" and any(isinstance(v, complex | np.complexfloating)
                                            for v in arr.ravel())):
        raise InvalidValueError(f"{name} must be real, got complex {_preview(value)}")
    if kind == "b" or kind not in "iufO":
        raise InvalidValueError(f"{name} must hold real numbers, got {_preview(value)}")
    if kind == "O":
        if not all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                   for v in arr.ravel()):
            raise InvalidValueError(f"{name} must hold real numbers, got {_preview(value)}")
    return arr.astype(float)


def checked_scalar(value, name: str, *, positive: bool = False, nonnegative: bool = False,
                   upper: float | None = None) -> float:
    """A real finite number (``> 0`` if ``positive``, ``>= 0`` if ``nonnegative``, at most
    ``upper``), or :class:`~adaptctl.analysis.errors.InvalidValueError`.

    Examples
    --------
    >>> checked_scalar("2", "t_final")
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: t_final must be a real number, got '2'
    >>> checked_scalar(float("nan"), "gain", positive=True)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: gain must be finite and positive, got nan
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidValueError(f"{name} must be a real number, got {_preview(value)}")
    x = float(value)
    if positive and not (math.isfinite(x) and x > 0):
        raise InvalidValueError(f"{name} must be finite and positive, got {x!r}")
    if nonnegative and not (math.isfinite(x) and x >= 0):
        raise InvalidValueError(f"{name} must be finite and nonnegative, got {x!r}")
    if not math.isfinite(x):
        raise InvalidValueError(f"{name} must be finite, got {x!r}")
    if upper is not None and x > upper:
        raise InvalidValueError(f"{name} must be at most {upper:g}, got {x!r}")
    return x


def checked_dt(dt, name: str = "dt") -> float | bool | None:
    """A sampling period: ``None``/``0`` (continuous), ``True`` (unspecified) or a finite
    positive number; :class:`~adaptctl.analysis.errors.InvalidValueError` otherwise.

    Examples
    --------
    >>> checked_dt(0.1), checked_dt(None), checked_dt(True)
    (0.1, None, True)
    >>> checked_dt(-0.5)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: dt must be None, 0, True or a finite period > 0, got
    -0.5
    """
    if dt is None or dt is True:
        return dt
    if isinstance(dt, bool) or not isinstance(dt, numbers.Real):
        raise InvalidValueError(
            f"{name} must be None, 0, True or a finite period > 0, got {_preview(dt)}")
    x = float(dt)
    if x == 0:
        return 0
    if not (math.isfinite(x) and x > 0):
        raise InvalidValueError(
            f"{name} must be None, 0, True or a finite period > 0, got {x!r}")
    return x


def check_size(nstates: int, nchannels: int, name: str = "plant",
               max_states: int = MAX_STATES) -> None:
    """Raise :class:`~adaptctl.analysis.errors.SizeLimitError` for a model above the limits.

    Examples
    --------
    >>> check_size(5000, 2)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.SizeLimitError: plant has 5000 states, above the limit of 1000 states
    """
    if nstates > max_states:
        raise SizeLimitError(
            f"{name} has {nstates} states, above the limit of {max_states} states")
    if nchannels > MAX_CHANNELS:
        raise SizeLimitError(
            f"{name} has {nchannels} inputs/outputs, above the limit of {MAX_CHANNELS}")


def checked_statespace(sys, name: str = "plant", *,
                       max_states: int = MAX_STATES) -> control.StateSpace:
    """``sys`` as a ``control.StateSpace`` with real finite matrices, a valid ``dt`` and at
    most ``max_states`` states; a transfer function is realised with ``control.ss``.

    Raises
    ------
    InvalidValueError
        Not an LTI system, a non-finite or complex matrix entry, or a bad ``dt``.
    SizeLimitError
        More than ``max_states`` states or :data:`MAX_CHANNELS` inputs/outputs.

    Examples
    --------
    >>> import control, numpy as np
    >>> checked_statespace(control.tf([1], [1, 1])).nstates
    1
    >>> checked_statespace(control.ss([[np.nan]], [[1.0]], [[1.0]], 0))
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: plant.A must be finite, got [[nan]]
    """
    if isinstance(sys, control.TransferFunction):
        check_size(0, max(sys.ninputs, sys.noutputs), name, max_states)
        for poly in [p for row in sys.num for p in row] + [p for row in sys.den for p in row]:
            checked_array(poly, f"{name} transfer-function coefficients")
        sys = control.ss(sys)
    if not isinstance(sys, control.StateSpace):
        raise InvalidValueError(
            f"{name} must be a control.StateSpace or TransferFunction, got "
            f"{type(sys).__name__}")
    A, B, C = (checked_array(getattr(sys, label), f"{name}.{label}", allow_empty=True)
               for label in "ABC")
    D = checked_array(sys.D, f"{name}.D", allow_empty=True)
    shapes = [np.shape(M) for M in (A, B, C, D)]
    n = A.shape[0] if A.ndim == 2 else -1
    if (any(len(s) != 2 for s in shapes) or A.shape != (n, n) or B.shape[0] != n
            or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1])):
        raise ShapeError(
            f"{name} has inconsistent shapes A {A.shape}, B {B.shape}, C {C.shape}, D "
            f"{D.shape} (need A (n, n), B (n, m), C (p, n), D (p, m))")
    check_size(max(A.shape or (0,)), max(B.shape[-1:] + C.shape[:1] or (0,)), name, max_states)
    checked_dt(sys.dt, f"{name}.dt")
    return sys


def checked_state_data(A: ArrayLike, B: ArrayLike, Am: ArrayLike, Bm: ArrayLike
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, A_m, B_m)`` of a state-tracking design as float matrices of consistent shapes
    ``(n, n), (n, M), (n, n), (n, M)``, or a named error.

    Examples
    --------
    >>> A, B, Am, Bm = checked_state_data([[0.0]], [[1.0]], [[-1.0]], [[1.0]])
    >>> checked_state_data([[0.0]], [[1.0]], [[-1.0]], [[1.0, 2.0]])
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.ShapeError: Bm must have shape (1, 1), got shape (1, 2)
    """
    A = checked_array(A, "A", ndim=2)
    n = A.shape[0]
    A = checked_array(A, "A", shape=(n, n))
    B = checked_array(B, "B", shape=(n, None))
    Am = checked_array(Am, "Am", shape=(n, n))
    Bm = checked_array(Bm, "Bm", shape=(n, B.shape[1]))
    return A, B, Am, Bm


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
    ShapeError
        If the shape is wrong.
    InvalidValueError
        If an entry is not a real finite number or (``positive``) an entry is ``<= 0``.

    Examples
    --------
    >>> checked_vector(2.0, "c", 3, positive=True, broadcast=True)
    array([2., 2., 2.])
    >>> checked_vector([1.0, -1.0], "gain", 2, positive=True)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: gain must be finite and positive, got [1.0, -1.0]
    """
    if isinstance(value, str | bytes) or value is None:
        raise InvalidValueError(f"{name} must be numeric, got {_preview(value)}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        raise ShapeError(f"{name} must have length {length}, got the ragged "
                         f"{_preview(value)}") from None
    if arr.dtype.kind == "c":
        raise InvalidValueError(f"{name} must be real, got complex entries {_preview(arr)}")
    try:
        arr = arr.astype(float)
    except (ValueError, TypeError):
        raise InvalidValueError(f"{name} must hold numbers, got {_preview(value)}") from None
    if broadcast and arr.ndim == 0:
        arr = np.full(length, float(arr))
    if arr.shape != (length,):
        raise ShapeError(f"{name} must have length {length}, got shape {arr.shape}")
    if positive and not (np.all(np.isfinite(arr)) and np.all(arr > 0)):
        raise InvalidValueError(f"{name} must be finite and positive, got {arr.tolist()}")
    if not np.all(np.isfinite(arr)):
        raise InvalidValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr
