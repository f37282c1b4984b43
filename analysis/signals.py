"""Signal names and time bases, the python-control way, in one place.

Vector signals are named ``prefix[0] ... prefix[n-1]`` as python-control names them
(:func:`control.summing_junction` with ``dimension``, ``control.interconnect`` slices
``"u[0:2]"``). Time bases follow python-control's convention: ``0`` continuous, a positive number
the sampling period, ``True`` discrete with unspecified period, ``None`` either; checks are built
on :func:`control.isdtime` and :func:`control.common_timebase`.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np

from adaptctl.analysis.errors import InvalidValueError

__all__ = ["common_timebase", "is_discrete", "sampling_time", "vector_names"]


def vector_names(prefix: str, count: int) -> list[str]:
    """Indexed signal names ``prefix[0]``, ..., ``prefix[count-1]``.

    Examples
    --------
    >>> vector_names("y_m", 2)
    ['y_m[0]', 'y_m[1]']
    """
    return [f"{prefix}[{i}]" for i in range(int(count))]


def sampling_time(dt: Any) -> float | bool:
    """A validated python-control time base: ``0`` (continuous), ``True`` or a period ``> 0``.

    ``None`` and ``False`` mean continuous here (the library's blocks are built for one time
    base, not for "either").

    Raises
    ------
    ValueError
        If ``dt`` is negative, not finite or not a number.

    Examples
    --------
    >>> sampling_time(None), sampling_time(True), sampling_time(0.5)
    (0, True, 0.5)
    """
    if dt is None or dt is False:
        return 0
    if dt is True:
        return True
    try:
        value = float(dt)
    except (TypeError, ValueError):
        raise InvalidValueError(
            f"sampling time dt must be 0 (continuous), True or a positive period, got {dt!r}"
        ) from None
    if not np.isfinite(value) or value < 0:
        raise InvalidValueError(
            f"sampling time dt must be 0 (continuous), True or a positive period, got {dt!r}")
    return value


def is_discrete(sys_or_dt: Any) -> bool:
    """Whether a system, or a time base, is discrete (strictly: ``None`` is not).

    Examples
    --------
    >>> import control
    >>> is_discrete(control.ss(0.5, 1, 1, 0, dt=0.1)), is_discrete(0), is_discrete(True)
    (True, False, True)
    """
    if isinstance(sys_or_dt, control.InputOutputSystem):
        return bool(control.isdtime(sys_or_dt, strict=True))
    return bool(sampling_time(sys_or_dt))


def common_timebase(*systems: Any) -> float | bool | None:
    """The common time base of systems (or time bases), or ``ValueError`` naming the mismatch.

    Parameters
    ----------
    *systems : InputOutputSystem or time base
        Systems (their ``dt``) or raw time bases; ``None`` entries are skipped.

    Returns
    -------
    float, True or None
        As :func:`control.common_timebase` combines them (``None`` if nothing was given).

    Raises
    ------
    ValueError
        If two of them cannot be combined (continuous with discrete, or two periods).

    Examples
    --------
    >>> import control
    >>> common_timebase(control.ss(-1, 1, 1, 0), 0)
    0
    >>> common_timebase(control.ss(0.5, 1, 1, 0, dt=0.1, name="plant"), 0)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: time bases differ: plant has dt=0.1, dt=0 given
    """
    dt: Any = None
    seen: list[str] = []
    for item in systems:
        if item is None:
            continue
        if isinstance(item, control.InputOutputSystem):
            this, label = item.dt, f"{item.name} has dt={item.dt!r}"
        else:
            this, label = item, f"dt={item!r} given"
        try:
            dt = this if dt is None else control.common_timebase(dt, this)
        except ValueError:
            raise InvalidValueError(f"time bases differ: {', '.join(seen + [label])}") from None
        seen.append(label)
    return dt
