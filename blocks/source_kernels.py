"""Numba kernel of a :func:`adaptctl.blocks.source` system (see
:mod:`adaptctl.analysis.simulation.kernels`).

The outputs of ``source(fn, outputs)`` are ``fn(t)``, an arbitrary Python callable; the numba
engine can fuse it only if numba compiles it. :func:`source_kernel` takes ``fn`` itself when it
is already a numba dispatcher (``numba.njit``) and otherwise tries ``numba.njit(fn)``; if that
fails (or the compiled function does not return one number per output) the source has no kernel
and :func:`adaptctl.analysis.compile_system` falls back to the Python engine with a
:class:`~adaptctl.analysis.simulation.numba_codegen.NumbaFallbackWarning` naming it. The kernel's
``key`` (:func:`function_key`) identifies the code and the constants ``fn`` captures, so sources
with different functions never share compiled code.
"""

from __future__ import annotations

import hashlib
import types
import warnings
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numba.core.registry import CPUDispatcher

from adaptctl.analysis.simulation.kernels import Kernel

__all__ = ["function_key", "source_kernel"]

_EMPTY = np.zeros(0)


def _output_of(fn, nout: int):
    """The kernel output ``(t, x, u, p) -> fn(t)`` as a float vector of ``nout`` entries."""
    @numba.njit
    def source_output(t, x, u, p):
        r = np.atleast_1d(np.asarray(fn(t)))
        y = np.empty(nout)
        for i in range(nout):
            y[i] = r[i]
        return y
    return source_output


def source_kernel(fn: Callable[[float], Any], nout: int) -> Kernel | None:
    """Kernel of ``adaptctl.blocks.source(fn, outputs)`` with ``nout`` outputs, or None if numba
    cannot compile ``fn``.

    Examples
    --------
    >>> k = source_kernel(lambda t: np.array([np.sin(t), 2.0 * t]), 2)
    >>> k.output(0.5, np.zeros(0), np.zeros(0), k.params).round(6).tolist()
    [0.479426, 1.0]
    >>> source_kernel(lambda t: {"t": t}, 1) is None
    True
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", numba.NumbaWarning)
            jitted = fn if isinstance(fn, CPUDispatcher) else numba.njit(fn)
            output = _output_of(jitted, int(nout))
            probe = np.asarray(jitted(0.0), dtype=float).reshape(-1)
            if probe.size != nout:
                return None
            output(0.0, _EMPTY, _EMPTY, _EMPTY)
    except (numba.core.errors.NumbaError, TypeError, ValueError):
        return None
    return Kernel(output, None, _EMPTY, feedthrough=False, key=function_key(fn))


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
