"""Validation and broadcasting of per-channel nonlinearity parameters (internal)."""

from __future__ import annotations

import numpy as np

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.validation import checked_signal

__all__ = [
    "DEFAULT_M_MIN",
    "DEFAULT_TAU",
    "channel_array",
    "channel_arrays",
    "resolve_channels",
    "check_scalars",
    "check_crossings",
    "check_positive",
    "check_m_min",
    "check_tau",
    "stack_last",
]

#: Default projection floor for slope estimates used by the adaptive inverses.
DEFAULT_M_MIN = 1e-3

#: Default relaxation time constant of the continuous-time memory nonlinearities [s].
DEFAULT_TAU = 1e-2


def channel_array(name: str, value, channels: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite float array of shape ``(M,)``.

    Scalars are broadcast to ``channels`` entries (1 if ``channels`` is None); a sequence must
    have exactly ``channels`` entries when ``channels`` is given.
    """
    arr = checked_signal(value, f"parameter {name}")
    if arr.ndim > 1:
        raise ShapeError(
            f"parameter {name} must be a scalar or a 1-D sequence, got shape {arr.shape}"
        )
    if arr.ndim == 0:
        arr = np.full(1 if channels is None else channels, float(arr))
    elif channels is not None and arr.size != channels:
        raise ShapeError(
            f"parameter {name} has {arr.size} entries but {channels} channels are required"
        )
    if arr.size == 0:
        raise ShapeError(f"parameter {name} is empty")
    if not np.all(np.isfinite(arr)):
        raise InvalidValueError(f"parameter {name} must be finite, got {arr.tolist()}")
    return arr


def resolve_channels(**params) -> int:
    """Channel count ``M`` of per-channel parameters: the length of the first sequence given.

    Raises ``ValueError`` naming the first parameter whose length differs from that count.
    """
    channels = None
    first = None
    for key, value in params.items():
        if np.ndim(value) == 0:
            continue
        size = int(np.size(value))
        if channels is None:
            channels, first = size, key
        elif size != channels:
            raise ShapeError(
                f"parameter {key} has {size} entries but {first} has {channels}: inconsistent "
                "lengths of the per-channel parameters"
            )
    return 1 if channels is None else channels


def channel_arrays(channels: int | None = None, **params) -> tuple[np.ndarray, ...]:
    """:func:`channel_array` of every keyword parameter, in order, with a common channel count.

    The count is ``channels`` if given, else :func:`resolve_channels` of the parameters.
    """
    params = {key: checked_signal(value, f"parameter {key}") for key, value in params.items()}
    if channels is None:
        channels = resolve_channels(**params)
    return tuple(channel_array(key, value, channels) for key, value in params.items())


def check_scalars(kind: str, **params) -> None:
    """Raise ``ValueError`` naming the first parameter of a one-channel ``kind`` not a scalar."""
    for name, value in params.items():
        checked_signal(value, f"parameter {name} of {kind}")
        if np.ndim(value) != 0:
            raise InvalidValueError(f"parameter {name} of {kind} must be a scalar, got {value!r}")


def check_crossings(cr: np.ndarray, cl: np.ndarray) -> None:
    """Raise ``ValueError`` unless the right crossing ``cr`` exceeds the left one ``cl``."""
    if np.any(cr <= cl):
        raise InvalidValueError(
            f"parameter cr (right crossing) must exceed cl (left crossing), got cr={cr.tolist()}"
            f", cl={cl.tolist()}"
        )


def check_positive(name: str, arr: np.ndarray, strict: bool = True) -> None:
    """Raise ``ValueError`` naming ``name`` unless every entry is positive (or non-negative)."""
    bad = arr <= 0 if strict else arr < 0
    if np.any(bad):
        rel = "positive" if strict else "non-negative"
        raise InvalidValueError(f"parameter {name} must be {rel}, got {arr.tolist()}")


def check_m_min(m_min: float) -> float:
    """Validate the projection floor ``m_min > 0``."""
    m_min = float(m_min)
    if not np.isfinite(m_min) or m_min <= 0:
        raise InvalidValueError(
            f"projection floor m_min must be a positive finite number, got {m_min}")
    return m_min



def check_tau(tau: float) -> float:
    """Validate a relaxation time constant ``tau > 0``."""
    tau = float(tau)
    if not np.isfinite(tau) or tau <= 0:
        raise InvalidValueError(f"relaxation time constant tau must be positive, got {tau}")
    return tau



def stack_last(*cols) -> np.ndarray:
    """Stack broadcastable arrays along a new last axis (a faster ``np.stack(..., axis=-1)``)."""
    shapes = [np.shape(c) for c in cols]
    shape = shapes[0]
    if any(s != shape for s in shapes):          # broadcasting only when the shapes differ
        shape = np.broadcast_shapes(*shapes)
    out = np.empty(shape + (len(cols),))
    for j, col in enumerate(cols):
        out[..., j] = col
    return out
