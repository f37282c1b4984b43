"""Numba-compiled functions from sympy expressions, cached on disk across processes.

:func:`sympy_function` turns a list of sympy expressions into a ``numba.njit(cache=True)``
function returning them as a float64 array: the expressions go through
:func:`sympy.cse` (common subexpressions computed once) and sympy's
:class:`~sympy.printing.pycode.PythonCodePrinter` (``math`` functions, which numba compiles
natively) into the source of a small module, written to a file named by the hash of its text
in the numba cache directory (:func:`adaptctl.analysis.simulation.numba_codegen.cache_directory`,
``$ADAPTCTL_NUMBA_CACHE``), imported from there and compiled, so that numba's on-disk cache
finds the machine code again in the next process. :func:`keyed_sympy_function` skips the
symbolic derivation as well when the module of a given key is on disk (deriving large models
costs seconds), and :func:`cached_module` does the same as :func:`sympy_function` for any
generated source (a template completed by the caller, with compiled helpers in its globals).

Why not ``numba.njit(sympy.lambdify(args, exprs, modules="math"))``: numba compiles such a
function (it returns a reflected list), but cannot cache it, since its code lives in the
pseudo-file ``<lambdifygenerated-N>`` that numba's cache cannot locate; every process would
pay the compilation again.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numba
import numpy as np
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.simulation.numba_codegen import _load, cache_directory

__all__ = ["cached_module", "keyed_sympy_function", "sympy_function", "sympy_source"]


def _identifier(name: str) -> str:
    if not name.isidentifier():
        raise InvalidValueError(f"name must be a Python identifier, got {name!r}")
    return name


def sympy_source(args: Sequence[Any], exprs: Sequence[sp.Expr], name: str = "f") -> str:
    """Python source of ``def name(*args)`` returning ``exprs`` as a float64 array.

    Each entry of ``args`` is a sympy symbol (a float argument) or a sequence of symbols (an
    array argument, read entry by entry). The body is the straight-line code of
    :func:`sympy.cse` printed by :class:`~sympy.printing.pycode.PythonCodePrinter`
    (``math.cos`` etc.); the symbols are renamed, so any symbol names are accepted.

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> print(sympy_source([x, [y]], [sp.cos(x) * y, sp.cos(x)], "g"))
    import math
    import numpy as np
    from numba import njit
    <BLANKLINE>
    @njit(cache=True)
    def g(a0, a1):
        s0 = a1[0]
        c0 = math.cos(a0)
        out = np.empty(2)
        out[0] = c0*s0
        out[1] = c0
        return out
    """
    _identifier(name)
    exprs = [sp.sympify(e) for e in exprs]
    params, rename, reads = [], {}, []
    for i, arg in enumerate(args):
        params.append(f"a{i}")
        if isinstance(arg, sp.Symbol):
            rename[arg] = sp.Symbol(f"a{i}")
            continue
        for j, sym in enumerate(arg):
            if not isinstance(sym, sp.Symbol):
                raise InvalidValueError(f"argument {i} must hold sympy symbols, got {sym!r}")
            local = sp.Symbol(f"s{len(reads)}")
            rename[sym] = local
            reads.append((local, f"a{i}[{j}]"))
    if len(rename) != sum(1 if isinstance(a, sp.Symbol) else len(a) for a in args):
        raise InvalidValueError("the arguments repeat a symbol")
    exprs = [e.xreplace(rename) for e in exprs]
    free = set().union(*(e.free_symbols for e in exprs)) - set(rename.values())
    if free:
        raise InvalidValueError(f"the expressions have symbols that are not arguments: "
                                f"{sorted(map(str, free))}")
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("c"))
    printer = PythonCodePrinter({"fully_qualified_modules": True, "standard": "python3"})
    used = set().union(*(e.free_symbols for e in reduced),
                       *(e.free_symbols for _, e in replacements))
    lines = ["import math", "import numpy as np", "from numba import njit", "",
             "@njit(cache=True)", f"def {name}({', '.join(params)}):"]
    lines += [f"    {local} = {src}" for local, src in reads if local in used]
    lines += [f"    {sym} = {printer.doprint(e)}" for sym, e in replacements]
    lines.append(f"    out = np.empty({len(reduced)})")
    lines += [f"    out[{k}] = {printer.doprint(e)}" for k, e in enumerate(reduced)]
    lines.append("    return out")
    return "\n".join(lines)


def _digest(*parts: str) -> str:
    text = "\n".join([*parts, numba.__version__, np.__version__, sp.__version__])
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _write(path, source: str) -> None:
    if not path.exists() or path.read_text() != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source)
        os.replace(tmp, path)


def cached_module(source: str, namespace: Mapping[str, Any] | None = None,
                  prefix: str = "adaptctl_gen", fingerprint: str = ""):
    """Import generated ``source`` from a stable file in the numba cache directory.

    The file is named ``<prefix>_<hash>.py``, the hash of ``source``, ``fingerprint`` (for
    example the versions of the compiled helpers the source calls) and the numba and NumPy
    (and sympy) versions: the same source maps to the same file in every process, so that its
    ``njit(cache=True)`` functions are compiled once and loaded from numba's cache afterwards.
    ``namespace`` (compiled helpers, constants) is put in the module's globals before it runs.

    Examples
    --------
    >>> m = cached_module("from numba import njit\\n@njit(cache=True)\\ndef twice(x):\\n"
    ...                   "    return 2.0 * x\\n")
    >>> m.twice(1.5), m.__file__.endswith(".py")
    (3.0, True)
    """
    _identifier(prefix)
    digest = _digest(source, fingerprint)
    path = cache_directory() / f"{prefix}_{digest}.py"
    _write(path, source)
    return _load(path, f"{prefix}_{digest}", dict(namespace or {}))


def sympy_function(args: Sequence[Any], exprs: Sequence[sp.Expr], name: str = "f"):
    """A numba-compiled (``cache=True``) function of ``args`` returning ``exprs``.

    Parameters
    ----------
    args : sequence
        The arguments, in order: a sympy symbol is a float argument, a sequence of symbols
        an array argument (its entries are the symbols, in order).
    exprs : sequence of sympy expressions
        The values, returned as a float64 array (``len(exprs)``,), in order.
    name : str
        Name of the function (in its generated module, :func:`sympy_source`).

    Returns
    -------
    numba.core.registry.CPUDispatcher
        Callable from Python and from other numba-compiled functions; the same values as
        ``sympy.lambdify(args, exprs, modules="math", cse=True)`` (same operations).

    Raises
    ------
    InvalidValueError
        If an expression has a free symbol that is not an argument, an argument repeats a
        symbol or ``name`` is not an identifier.

    Examples
    --------
    >>> q, l = sp.symbols("q l")
    >>> tip = sympy_function([q, [l]], [l * sp.cos(q), l * sp.sin(q)], "tip")
    >>> np.round(tip(0.5, np.array([2.0])), 6)
    array([1.755165, 0.958851])
    """
    module = cached_module(sympy_source(args, exprs, name), prefix=f"adaptctl_sympy_{name}")
    return getattr(module, name)


def keyed_sympy_function(build: Callable[[], tuple[Sequence[Any], Sequence[sp.Expr]]],
                         name: str, key: str):
    """:func:`sympy_function` of ``build()``, derived only when the cache lacks ``key``'s module.

    The module is named by the hash of ``key`` (which must determine the expressions, e.g. the
    source text of the code that derives them) and of the numba, NumPy and sympy versions;
    when it is on disk, ``build`` is not called, so a process that finds it pays neither the
    symbolic derivation nor the compilation.

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> f = keyed_sympy_function(lambda: ([x], [sp.sinh(x)]), "sinh", key="sinh v1")
    >>> np.round(f(1.0), 6)
    array([1.175201])
    """
    _identifier(name)
    prefix = f"adaptctl_sympy_{name}"
    digest = _digest(key)
    path = cache_directory() / f"{prefix}_{digest}.py"
    if not path.exists():
        args, exprs = build()
        _write(path, sympy_source(args, exprs, name))
    return getattr(_load(path, f"{prefix}_{digest}", {}), name)
