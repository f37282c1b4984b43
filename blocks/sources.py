"""Reference and disturbance signal sources.

Two ways to use them:

* as ``timepts``-based arrays, the ``U`` argument of ``control.input_output_response``:
  ``step(timepts, ...)``, ``sine(timepts, ...)``, ``pulse(timepts, ...)``.  Vector parameters
  (one entry per channel) give an ``(M, len(timepts))`` array, scalar parameters a 1-D array;
  the functions are vectorised in time and also accept a scalar ``t``;
* as python-control systems without inputs, ``source(fn, outputs)``, whose outputs are
  ``fn(t)``; they join a diagram by signal name (e.g. a reference ``r[i]`` or a disturbance)
  through ``control.interconnect`` and are evaluated at the integrator's own time points.
  With ``engine="numba"`` a source whose ``fn`` numba compiles (an ``numba.njit`` function,
  or plain arithmetic on ``t`` and numpy calls numba supports) is fused into the compiled
  right-hand side (:mod:`adaptctl.blocks.source_kernels`); otherwise the loop runs on the Python
  engine with a ``NumbaFallbackWarning`` naming the source.  ``step``, ``sine`` and ``pulse``
  validate their arguments in Python and do not compile; inside a compiled ``fn`` write the
  expression itself (e.g. ``a * (t >= t0)``, ``a * np.sin(w * t)``).

Examples
--------
>>> t = np.arange(0.0, 2.0, 0.5)
>>> step(t, amplitude=[1.0, -2.0], t0=1.0)
array([[ 0.,  0.,  1.,  1.],
       [ 0.,  0., -2., -2.]])
>>> ref = source(lambda t: sine(t, amplitude=[1.0, 0.5], frequency=2.0), ["r[0]", "r[1]"])
>>> ref.output(0.0, [], [])
array([0., 0.])
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.signals import sampling_time
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.analysis.validation import checked_signal

__all__ = ["step", "sine", "pulse", "source"]


def _prepare(timepts: ArrayLike, **params) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Time array and parameters shaped to broadcast to ``(M, N)`` (or ``(N,)``)."""
    t = checked_signal(timepts, 'timepts')
    if t.ndim > 1:
        raise ShapeError(f"timepts must be a scalar or 1-D array, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise InvalidValueError("timepts must be finite")
    params = {k: checked_signal(v, k) for k, v in params.items()}
    sizes = {k: np.size(v) for k, v in params.items() if np.ndim(v) > 0}
    if len(set(sizes.values())) > 1:
        raise ShapeError(f"per-channel source parameters have inconsistent lengths: {sizes}")
    vector = bool(sizes)
    out = {}
    for key, value in params.items():
        arr = checked_signal(value, key)
        if arr.ndim > 1:
            raise ShapeError(f"{key} must be a scalar or a 1-D sequence, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise InvalidValueError(f"{key} must be finite, got {arr.tolist()}")
        if vector:
            arr = np.broadcast_to(arr, (max(sizes.values()),))
            arr = arr.reshape(-1, *([1] * t.ndim))
        out[key] = arr
    return t, out


def step(
    timepts: ArrayLike, amplitude: ArrayLike = 1.0, t0: ArrayLike = 0.0, offset: ArrayLike = 0.0
) -> np.ndarray:
    """Step ``offset + amplitude * (t >= t0)``.

    Parameters
    ----------
    timepts : array_like
        Time points (1-D) or a scalar time.
    amplitude, t0, offset : float or sequence of float
        Height, switching time and initial value, per channel if sequences.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(timepts),)`` or ``(M, len(timepts))``.

    Examples
    --------
    >>> step([0.0, 1.0, 2.0], amplitude=3.0, t0=1.0, offset=0.5)
    array([0.5, 3.5, 3.5])
    """
    t, p = _prepare(timepts, amplitude=amplitude, t0=t0, offset=offset)
    return p["offset"] + p["amplitude"] * (t >= p["t0"])


def sine(
    timepts: ArrayLike, amplitude: ArrayLike = 1.0, frequency: ArrayLike = 1.0,
    phase: ArrayLike = 0.0, offset: ArrayLike = 0.0,
) -> np.ndarray:
    """Sinusoid ``offset + amplitude * sin(frequency * t + phase)`` (frequency in rad/s).

    Parameters
    ----------
    timepts : array_like
        Time points (1-D) or a scalar time.
    amplitude, frequency, phase, offset : float or sequence of float
        Per channel if sequences.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(timepts),)`` or ``(M, len(timepts))``.

    Examples
    --------
    >>> sine([0.0, np.pi / 2], amplitude=2.0, offset=1.0)
    array([1., 3.])
    """
    t, p = _prepare(timepts, amplitude=amplitude, frequency=frequency, phase=phase,
                    offset=offset)
    return p["offset"] + p["amplitude"] * np.sin(p["frequency"] * t + p["phase"])


def pulse(
    timepts: ArrayLike, amplitude: ArrayLike = 1.0, t0: ArrayLike = 0.0, width: ArrayLike = 1.0,
    period: ArrayLike | None = None, offset: ArrayLike = 0.0,
) -> np.ndarray:
    """Rectangular pulse of ``width`` starting at ``t0``, repeated every ``period`` if given.

    The value is ``offset + amplitude`` for ``t0 <= t < t0 + width`` (modulo ``period`` after
    ``t0``) and ``offset`` otherwise.

    Parameters
    ----------
    timepts : array_like
        Time points (1-D) or a scalar time.
    amplitude, t0, width, offset : float or sequence of float
        Per channel if sequences; ``width > 0``.
    period : float or sequence of float, optional
        Repetition period, ``period > width``; a single pulse if omitted.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(timepts),)`` or ``(M, len(timepts))``.

    Raises
    ------
    ValueError
        ``width <= 0`` or ``period <= width``.

    Examples
    --------
    >>> pulse(np.arange(6.0), amplitude=2.0, t0=1.0, width=1.0, period=3.0)
    array([0., 2., 0., 0., 2., 0.])
    """
    params = dict(amplitude=amplitude, t0=t0, width=width, offset=offset)
    if period is not None:
        params["period"] = period
    t, p = _prepare(timepts, **params)
    if np.any(p["width"] <= 0):
        raise InvalidValueError(
            f"pulse width must be positive, got {np.ravel(p['width']).tolist()}")
    elapsed = t - p["t0"]
    if period is not None:
        if np.any(p["period"] <= p["width"]):
            raise InvalidValueError(
                f"pulse period must exceed the width, got period={np.ravel(p['period']).tolist()}"
                f", width={np.ravel(p['width']).tolist()}"
            )
        phase = np.mod(elapsed, p["period"])
    else:
        phase = elapsed
    on = (elapsed >= 0) & (phase < p["width"])
    return p["offset"] + p["amplitude"] * on


def source(
    fn: Callable[[float], ArrayLike], outputs: Sequence[str] | int, *, dt: float = 0,
    name: str = "source",
) -> control.NonlinearIOSystem:
    """A system without inputs whose outputs are ``fn(t)``.

    Parameters
    ----------
    fn : callable
        ``fn(t) -> array_like`` of one value per output, e.g. ``lambda t: step(t, [1, 2])``.
        If numba compiles it (e.g. ``lambda t: np.array([np.sin(t), 1.0])`` or a
        ``numba.njit`` function), the source has a kernel for the numba engine.
    outputs : sequence of str or int
        Output signal names (or their number; then named ``y[i]``).
    dt : float, optional
        0 (continuous, default) or the sampling time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        No inputs, no states; outputs ``fn(t)``.

    Raises
    ------
    ValueError
        ``fn(0)`` does not give one value per output.

    Examples
    --------
    >>> r = source(lambda t: step(t, amplitude=2.0, t0=1.0), ["r[0]"])
    >>> float(r.output(1.5, [], [])[0])
    2.0
    """
    nout = outputs if isinstance(outputs, int) else len(outputs)
    probe = np.asarray(fn(0.0), dtype=float).reshape(-1)
    if probe.size != nout:
        raise ShapeError(f"fn(0) gives {probe.size} values but {nout} outputs are declared")

    def outfcn(t, x, u, params):
        return np.asarray(fn(t), dtype=float).reshape(-1)

    sys = control.NonlinearIOSystem(
        None, outfcn, inputs=0, outputs=outputs, dt=sampling_time(dt), name=name
    )
    return attach_kernel(sys, _once(lazy_kernel("adaptctl.blocks.source_kernels",
                                                "source_kernel", fn,
                                                nout)))


def _once(factory: Callable[[], Any]) -> Callable[[], Any]:
    """``factory`` called at most once (compiling a source's function is not free)."""
    made: list[Any] = []

    def make() -> Any:
        if not made:
            made.append(factory())
        return made[0]
    return make
