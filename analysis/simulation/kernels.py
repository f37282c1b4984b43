"""The kernel protocol: how a block hands the numba engine compilable update and output functions.

A block (any :class:`control.NonlinearIOSystem`) opts into the numba engine of
:func:`adaptctl.analysis.compile_system` by carrying an attribute ``numba_kernel``: a callable
without arguments that returns a :class:`Kernel`. The call is made only when a system is compiled
with the numba engine, so building a block never imports numba. A :class:`Kernel` holds

* ``output(t, x, u, p) -> y`` and (for a block with states) ``update(t, x, u, p) -> dx``
  (the next state in discrete time): numba-compiled functions (``numba.njit`` dispatchers,
  preferably ``cache=True``) over float64 arrays, with the same values as the block's Python
  ``outfcn`` and ``updfcn``, which stay the reference;
* ``params``: the flat float64 parameter vector ``p`` that both functions receive;
* ``feedthrough``: whether ``output`` reads ``u`` (False lets the engine evaluate the block
  before the blocks that feed it, as for ``outfcn=None``);
* ``key``: text identifying code the compiled functions call that their own bytecode does not
  show (the user function of a :func:`adaptctl.blocks.source`), part of the hash naming the
  generated module, so that blocks calling different code never share compiled code.

A factory may return None: this instance of the block has no kernel (e.g. a source whose
function numba cannot compile), and the engine falls back to Python as for a block without one.

Optionally, a kernel also gives in-place forms ``output_into(t, x, u, p, out, work)`` and
``update_into(t, x, u, p, out, work)`` that write their result into ``out`` (a view of the
engine's signal vector or state derivative) and use ``work``, scratch of at least
``work_size`` float64 entries that the engine allocates once per evaluation and shares between
the kernels (its contents on entry are arbitrary). They must give the same values as
``output`` and ``update``, which stay required; the engine calls the in-place forms when they
are there, so that a kernel allocates nothing per call. A kernel without them works unchanged.

Linear blocks (:class:`control.StateSpace`, including summing junctions and linear
interconnections) need no kernel: the engine eliminates them into the matrices of the fused
right-hand side. :func:`attach_kernel` is the small hunk a factory adds.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from adaptctl.analysis.errors import KernelError

__all__ = ["KERNEL_ATTRIBUTE", "Kernel", "KernelError", "ParamLayout", "attach_kernel",
           "compile_laws", "kernel_of", "lazy_kernel"]

#: Name of the attribute holding the kernel factory of a block.
KERNEL_ATTRIBUTE = "numba_kernel"


@dataclass(frozen=True)
class Kernel:
    """Numba-compilable update and output of one block (see the module docstring).

    Parameters
    ----------
    output : numba dispatcher or None
        ``output(t, x, u, p) -> y``; None when the output is the state (``outfcn=None``).
    update : numba dispatcher or None
        ``update(t, x, u, p) -> dx`` (next state in discrete time); None without states.
    params : ndarray
        Flat float64 parameter vector ``p``.
    feedthrough : bool
        Whether ``output`` reads its input ``u``.
    key : str
        Identity of code called by ``output``/``update`` beyond their own bytecode (default
        empty).
    output_into, update_into : numba dispatcher or None
        Optional in-place forms ``f(t, x, u, p, out, work)`` of ``output`` and ``update``.
    work_size : int
        Scratch entries ``work`` the in-place forms need.

    Examples
    --------
    >>> k = Kernel(None, None, np.array([1.0, 2.0]), feedthrough=False)
    >>> k.params
    array([1., 2.])
    """

    output: Any
    update: Any
    params: np.ndarray = field(default_factory=lambda: np.zeros(0))
    feedthrough: bool = True
    key: str = ""
    output_into: Any = None
    update_into: Any = None
    work_size: int = 0

    def __post_init__(self) -> None:
        p = np.ascontiguousarray(np.asarray(self.params, dtype=float).reshape(-1))
        object.__setattr__(self, "params", p)
        if not isinstance(self.work_size, int | np.integer) or self.work_size < 0:
            raise KernelError(f"work_size must be an integer >= 0, got {self.work_size!r}")
        object.__setattr__(self, "work_size", int(self.work_size))


def attach_kernel(sys: Any, factory: Callable[[], Kernel]) -> Any:
    """Give ``sys`` the kernel factory ``factory`` (a callable returning a :class:`Kernel`).

    Returns ``sys``, so a factory function can end with ``return attach_kernel(sys, ...)``.

    Examples
    --------
    >>> import control
    >>> blk = control.nlsys(None, lambda t, x, u, p: 2 * u, inputs=1, outputs=1)
    >>> attach_kernel(blk, lambda: Kernel(None, None)) is blk
    True
    """
    if not callable(factory):
        raise KernelError(f"the kernel factory must be callable, got {type(factory).__name__}")
    setattr(sys, KERNEL_ATTRIBUTE, factory)
    return sys


def lazy_kernel(module: str, factory: str, *args: Any) -> Callable[[], Kernel]:
    """A kernel factory that imports ``module`` (and numba) only when it is called.

    ``lazy_kernel("adaptctl.blocks.deadzone", "deadzone_kernel", mr, ml, br, bl)`` returns a
    callable giving ``adaptctl.blocks.deadzone.deadzone_kernel(mr, ml, br, bl)``: the hunk a block
    factory adds with :func:`attach_kernel`. The callable names its source in its attributes
    ``module`` and ``factory``.

    Examples
    --------
    >>> make = lazy_kernel("adaptctl.blocks.deadzone", "adaptive_deadzone_inverse_kernel", 1e-3)
    >>> make().params
    array([0.001])
    >>> make.module, make.factory
    ('adaptctl.blocks.deadzone', 'adaptive_deadzone_inverse_kernel')
    """
    def make() -> Kernel:
        return getattr(importlib.import_module(module), factory)(*args)
    make.module, make.factory = module, factory        # where the kernel comes from
    return make


def compile_laws(*laws: Callable, helpers: tuple[Callable, ...] = (),
                 cache: bool = True) -> tuple[Any, ...]:
    """The numba-compiled forms of ``laws``, numba-compatible Python functions.

    A block family writes its scalar law once, as plain Python that numba can compile; its
    Python update and output functions call it directly and its kernel is the same function
    compiled here. ``helpers`` are the functions the laws call (each written once too): they are
    registered with :func:`numba.extending.register_jitable` before the laws are compiled, so
    that compiled code calls their compiled form. Call this once per process per family (its
    callers hold the result in a :func:`functools.cache`): it imports numba. With ``cache``
    (default) the machine code is kept in numba's on-disk cache; functions defined outside a
    module file (the example below) cannot be cached.

    Examples
    --------
    >>> def twice(x):
    ...     return 2.0 * x
    >>> def law(t, x, u, p):
    ...     return twice(u) + p
    >>> (compiled,) = compile_laws(law, helpers=(twice,), cache=False)
    >>> float(compiled(0.0, 0.0, 1.5, 1.0)) == law(0.0, 0.0, 1.5, 1.0)
    True
    """
    from numba import njit
    from numba.extending import register_jitable

    for helper in helpers:
        register_jitable(helper)
    return tuple(njit(cache=cache)(law) for law in laws)


def kernel_of(sys: Any) -> Kernel | None:
    """The :class:`Kernel` of a block, or None if it declares none (or its factory gives None).

    Raises
    ------
    KernelError
        If the factory returns something other than a :class:`Kernel`, or a kernel without
        the output (or, for a block with states, the update) function it needs.

    Examples
    --------
    >>> import control
    >>> kernel_of(control.nlsys(None, lambda t, x, u, p: u, inputs=1, outputs=1)) is None
    True
    """
    factory = getattr(sys, KERNEL_ATTRIBUTE, None)
    if factory is None:
        return None
    kernel = factory()
    if kernel is None:
        return None
    name = getattr(sys, "name", "?")
    if not isinstance(kernel, Kernel):
        raise KernelError(
            f"numba_kernel of {name!r} must return a Kernel, got {type(kernel).__name__}")
    if sys.nstates and kernel.update is None:
        raise KernelError(f"kernel of {name!r} has no update function for its "
                          f"{sys.nstates} states")
    if kernel.output is None and sys.noutputs > sys.nstates:
        raise KernelError(f"kernel of {name!r} has no output function and {sys.noutputs} "
                          f"outputs for {sys.nstates} states")
    return kernel


def pack_params(*arrays: Any, sparse: tuple[int, ...] = ()) -> np.ndarray:
    """One flat parameter vector holding ``arrays`` (scalars, vectors, matrices, index arrays).

    Layout: ``p[0]`` = number of slots ``S``; slot ``s`` is described by ``p[1 + 3 s]``
    (offset), ``p[2 + 3 s]`` (rows) and ``p[3 + 3 s]`` (columns), its entries row-major at the
    offset. The arrays at the positions ``sparse`` are stored as three slots each, the CSR
    ``indptr``, ``indices`` and ``data`` (a matrix with mostly zero entries). The compiled
    accessors are in :mod:`adaptctl.analysis.simulation.numba_params`. Integers are stored as floats
    (exact up to ``2**53``).

    Examples
    --------
    >>> p = pack_params(2.0, [1.0, 3.0])
    >>> p[:7].tolist(), p[7:].tolist()
    ([2.0, 7.0, 1.0, 1.0, 8.0, 1.0, 2.0], [2.0, 1.0, 3.0])
    """
    slots = []
    for i, a in enumerate(arrays):
        a = np.asarray(a, dtype=float)
        if i in sparse:
            a = np.atleast_2d(a)
            rows, cols = np.nonzero(a)
            indptr = np.searchsorted(rows, np.arange(a.shape[0] + 1))
            slots += [indptr.astype(float).reshape(1, -1), cols.astype(float).reshape(1, -1),
                      a[rows, cols].reshape(1, -1)]
        else:
            slots.append(a.reshape(1, -1) if a.ndim < 2 else a)
    header = 1 + 3 * len(slots)
    meta, data, offset = [float(len(slots))], [], header
    for a in slots:
        meta += [float(offset), float(a.shape[0]), float(a.shape[1])]
        data.append(a.reshape(-1))
        offset += a.size
    return np.concatenate([np.array(meta)] + data)


@dataclass(frozen=True)
class ParamLayout:
    """The one declaration of a packed parameter vector: its named arrays, in order.

    :meth:`pack` lays the arrays out with :func:`pack_params` (the ``sparse`` ones as three CSR
    slots) and :attr:`slots` gives the first slot of each name, the index the compiled code
    passes to :func:`adaptctl.analysis.simulation.numba_params.offset` and friends; both follow
    from ``names``, so no slot number is written by hand.

    Parameters
    ----------
    names : tuple of str
        The arrays, in slot order.
    sparse : frozenset of str
        The names stored sparse (CSR: ``indptr``, ``indices``, ``data``).

    Examples
    --------
    >>> layout = ParamLayout(("header", "A", "gain"), sparse=frozenset({"A"}))
    >>> layout.slots
    (0, 1, 4)
    >>> p = layout.pack(header=[2.0], A=[[0.0, 3.0]], gain=0.5)
    >>> int(p[0]), layout.slot("gain")
    (5, 4)
    """

    names: tuple[str, ...]
    sparse: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        if len(set(self.names)) != len(self.names) or not self.sparse <= set(self.names):
            raise KernelError(f"a layout needs distinct names and sparse names among them, got "
                              f"{self.names} and {sorted(self.sparse)}")

    @property
    def slots(self) -> tuple[int, ...]:
        """First slot of each name, in the order of :attr:`names`."""
        out, k = [], 0
        for name in self.names:
            out.append(k)
            k += 3 if name in self.sparse else 1
        return tuple(out)

    def slot(self, name: str) -> int:
        """First slot of ``name``."""
        return self.slots[self.names.index(name)]

    def pack(self, **arrays: Any) -> np.ndarray:
        """The flat parameter vector of ``arrays``, given by name (all of them, no other)."""
        if set(arrays) != set(self.names):
            raise KernelError(f"pack needs exactly the arrays {list(self.names)}; missing "
                              f"{sorted(set(self.names) - set(arrays))}, unknown "
                              f"{sorted(set(arrays) - set(self.names))}")
        return pack_params(*(arrays[n] for n in self.names),
                           sparse=tuple(i for i, n in enumerate(self.names) if n in self.sparse))
