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
  right-hand side (:func:`source_kernel`); otherwise the loop runs on the Python engine with a
  ``NumbaFallbackWarning`` naming the source.  ``step``, ``sine`` and ``pulse``
  validate their arguments in Python and do not compile; inside a compiled ``fn`` write the
  expression itself (e.g. ``a * (t >= t0)``, ``a * np.sin(w * t)``).

Layout of the module: the array functions, then the output law of a source system, written
once as numba-compatible Python (:func:`source_values_into`, the values of ``fn(t)`` written into
the output vector): the Python ``outfcn`` of :func:`source` calls it around ``fn`` and the kernel
(:func:`source_kernel`) is the same law compiled
(:func:`adaptctl.analysis.simulation.kernels.compile_laws`) around ``fn`` compiled by numba, so
both give the same numbers for every ``t``, NaN and infinities included.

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

import functools
import hashlib
import types
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.signals import sampling_time
from adaptctl.analysis.simulation.kernels import Kernel, attach_kernel, compile_laws, lazy_kernel
from adaptctl.analysis.validation import checked_signal

__all__ = ["function_key", "pulse", "sine", "source", "source_kernel", "source_values_into", "step"]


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
    fn: Callable[[float], ArrayLike], outputs: Sequence[str] | int, *, dt: float | None = None,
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
    dt : float or None, optional
        None (default): the source has no states, so it takes the time base of the loop it
        joins (python-control's unspecified time base); 0 (continuous) or the sampling time.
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

    sys = control.NonlinearIOSystem(
        None, _source_laws(fn, nout)[0], inputs=0, outputs=outputs,
        dt=None if dt is None else sampling_time(dt), name=name)
    return attach_kernel(sys, _once(lazy_kernel(__name__, "source_kernel", fn, nout)))


def _once(factory: Callable[[], Any]) -> Callable[[], Any]:
    """``factory`` called at most once (compiling a source's function is not free); the result
    names the same kernel source (``module``, ``factory``) as ``factory``."""
    made: list[Any] = []

    def make() -> Any:
        if not made:
            made.append(factory())
        return made[0]
    make.module = getattr(factory, "module", None)
    make.factory = getattr(factory, "factory", None)
    return make


# -- the output law of a source system, written once: numba-compatible Python ----------------


def source_values_into(values, out) -> None:
    """Write ``values`` (``fn(t)`` of a source) into ``out``, flattened, as floats.

    ``values`` is a number, a sequence or an array of any shape (as ``np.asarray`` reads it);
    the values are copied unchanged, NaN and infinities included.

    Raises
    ------
    ValueError
        If ``values`` does not hold one value per entry of ``out``.

    Examples
    --------
    >>> out = np.empty(3)
    >>> source_values_into((1, 2.5, True), out)
    >>> out
    array([1. , 2.5, 1. ])
    """
    flat = np.asarray(values).ravel()
    if flat.size != len(out):
        raise ShapeError("source: fn(t) must give one value per output")
    for i in range(len(out)):
        out[i] = flat[i]


def _source_laws(fn: Callable[[float], Any], nout: int) -> tuple[Callable, Callable]:
    """The output law of ``source(fn, outputs)``: ``(output, output_into)``, kernel signatures.

    The Python system calls them with ``fn`` itself; :func:`source_kernel` compiles them made
    with ``fn`` compiled.
    """
    def source_output_into(t, x, u, p, out, work):
        source_values_into(fn(t), out)

    def source_output(t, x, u, p):
        y = np.empty(nout)
        source_values_into(fn(t), y)
        return y

    return source_output, source_output_into


_EMPTY = np.zeros(0)


@functools.cache
def _compiled() -> None:
    """Register the shared law with numba, once per process (numba is imported here)."""
    compile_laws(helpers=(source_values_into,))


def source_kernel(fn: Callable[[float], Any], nout: int) -> Kernel | None:
    """Kernel of ``source(fn, outputs)`` with ``nout`` outputs, or None if numba cannot compile
    ``fn``.

    ``fn`` is taken as it is when it is already a numba dispatcher (``numba.njit``) and
    otherwise compiled by ``numba.njit(fn)``; if that fails (or the compiled function does not
    give one number per output at ``t = 0``) the source has no kernel and
    :func:`adaptctl.analysis.compile_system` falls back to the Python engine with a
    :class:`~adaptctl.analysis.simulation.numba_codegen.NumbaFallbackWarning` naming it. The
    kernel's ``key`` (:func:`function_key`) identifies the code and the constants ``fn``
    captures, so sources with different functions never share compiled code.

    Examples
    --------
    >>> k = source_kernel(lambda t: np.array([np.sin(t), 2.0 * t]), 2)
    >>> k.output(0.5, np.zeros(0), np.zeros(0), k.params).round(6).tolist()
    [0.479426, 1.0]
    >>> source_kernel(lambda t: {"t": t}, 1) is None
    True
    """
    import numba
    from numba.core.registry import CPUDispatcher

    _compiled()
    nout = int(nout)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", numba.NumbaWarning)
            jitted = fn if isinstance(fn, CPUDispatcher) else numba.njit(fn)
            output, output_into = compile_laws(*_source_laws(jitted, nout), cache=False)
            output(0.0, _EMPTY, _EMPTY, _EMPTY)
            output_into(0.0, _EMPTY, _EMPTY, _EMPTY, np.empty(nout), _EMPTY)
    except (numba.core.errors.NumbaError, TypeError, ValueError):
        return None
    return Kernel(output, None, _EMPTY, feedthrough=False, key=function_key(fn),
                  output_into=output_into)


def function_key(fn: Any, _depth: int = 0) -> str:
    """Text identifying what numba compiles for ``fn``: its code, closure and globals used.

    The bytecode and constants of ``fn`` (and of its nested code), the values of its closure
    cells and of the globals it names (numbers, arrays by content, functions recursively,
    modules by name). Equal keys mean equal compiled code; the key is the same in every process.

    Examples
    --------
    >>> def make(a):
    ...     return lambda t: a * t
    >>> function_key(make(1.0)) == function_key(make(1.0)), function_key(make(2.0)) == \\
    ...     function_key(make(1.0))
    (True, False)
    """
    py = getattr(fn, "py_func", fn)
    code = getattr(py, "__code__", None)
    if code is None or _depth > 6:
        return _value_key(fn, _depth)
    parts = [f"{getattr(py, '__module__', '')}.{getattr(py, '__qualname__', '')}",
             _code_key(code)]
    for cell in py.__closure__ or ():
        parts.append(_value_key(cell.cell_contents, _depth + 1))
    glb = getattr(py, "__globals__", {})
    for name in sorted(_names(code)):
        if name in glb:
            parts.append(f"{name}={_value_key(glb[name], _depth + 1)}")
    return hashlib.sha256("|".join(parts).encode()).hexdigest()


def _code_key(code: types.CodeType) -> str:
    consts = [_code_key(c) if isinstance(c, types.CodeType) else repr(c)
              for c in code.co_consts]
    return code.co_code.hex() + "(" + ",".join(consts) + ")"


def _names(code: types.CodeType) -> set[str]:
    names = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            names |= _names(c)
    return names


def _value_key(value: Any, depth: int) -> str:
    if isinstance(value, types.ModuleType):
        return f"module:{value.__name__}"
    if isinstance(value, (bool, int, float, complex, str, bytes, type(None))):
        return f"{type(value).__name__}:{value!r}"
    if isinstance(value, np.ndarray):
        digest = hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest()
        return f"array:{value.dtype}:{value.shape}:{digest}"
    if isinstance(value, np.generic):
        return f"{type(value).__name__}:{value!r}"
    if isinstance(value, (tuple, list)):
        return "(" + ",".join(_value_key(v, depth + 1) for v in value) + ")"
    if callable(value) and hasattr(getattr(value, "py_func", value), "__code__"):
        return function_key(value, depth + 1)
    return f"{type(value).__module__}.{type(value).__qualname__}:{value!r}"
