"""Choice of the simulation engine: the Python fast path or the numba engine.

``engine="python"`` (also spelled ``"compiled"``, its historical name) is
:class:`adaptctl.analysis.simulation.CompiledSystem`, a right-hand side of Python calls of the
blocks' own functions; ``engine="numba"`` is
:class:`adaptctl.analysis.simulation.numba_codegen.NumbaSystem`,
one fused compiled right-hand side built from the blocks' kernels (Python, with a
:class:`~adaptctl.analysis.simulation.numba_codegen.NumbaFallbackWarning` naming the blocks, when
some have none); ``engine="auto"`` takes numba when every block has a kernel and the run is long
enough to repay the compilation (:func:`pays_to_compile`), Python otherwise.
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Mapping

import control
import numpy as np

from adaptctl.analysis.errors import EngineError
from adaptctl.analysis.simulation.compiled import CompiledSystem
from adaptctl.analysis.simulation.numba_response import expected_evaluations

#: The environment variable naming the engine of ``engine=None``.
ENGINE_ENV = "ADAPTCTL_ENGINE"

__all__ = ["ENGINES", "EngineError", "compile_system", "compile_with", "pays_to_compile"]

#: Engines of :func:`adaptctl.analysis.compile_system` ("compiled" is an alias of "python").
ENGINES = ("python", "compiled", "numba", "auto")

#: Estimated seconds to compile a fused model with its integrator that numba's cache does not
#: hold, and to load one that it holds (measured on the reference loops on 2 busy cores:
#: 20-100 s and 0.5-1.5 s).
COMPILE_SECONDS, LOAD_SECONDS = 30.0, 1.5


def _python_rhs_seconds(python: CompiledSystem, repeats: int = 20) -> float:
    """Measured wall time of one Python right-hand side at the origin."""
    x, u = np.zeros(python.nstates), np.zeros(python.ninputs)
    fn = python.rhs(lambda t: u) if python.nstates else None
    if fn is None:
        return 0.0
    with np.errstate(all="ignore"):
        try:
            fn(0.0, x)
        except Exception:      # the origin is outside the model's domain: not measurable
            return np.inf      # (counts as expensive)
        start = time.perf_counter()
        for _ in range(repeats):
            fn(0.0, x)
    return (time.perf_counter() - start) / repeats


def pays_to_compile(python: CompiledSystem, evaluations: float | None, cached: bool,
                    loaded: bool = False) -> bool:
    """Whether ``evaluations`` right-hand sides in Python cost more than compiling the model.

    ``evaluations=None`` (unknown, e.g. a system compiled for reuse) counts as long. The
    Python cost is measured on ``python``; the numba engine's cost is taken as its compile
    (or cache load) time, its own evaluations being 1-2 orders of magnitude cheaper, and as
    nothing when its code is ``loaded`` in this process already (another system of the same
    structure was compiled before).
    """
    if evaluations is None or loaded:
        return True
    cost = LOAD_SECONDS if cached else COMPILE_SECONDS
    return evaluations * _python_rhs_seconds(python) > 2.0 * cost


def compile_with(sys, params: Mapping | None, engine: str,
                 evaluations: float | None = None) -> CompiledSystem:
    """The compiled system of ``sys`` for ``engine`` (see the module docstring)."""
    if engine not in ENGINES:
        raise EngineError(f"engine must be one of {ENGINES}, got {engine!r}")
    if engine in ("python", "compiled"):
        return CompiledSystem(sys, params)
    from adaptctl.analysis.simulation.numba_codegen import (
        NumbaFallbackWarning,
        NumbaSystem,
        missing_kernels,
    )
    python = CompiledSystem(sys, params)
    missing = missing_kernels(python)
    if missing:
        if engine == "numba":
            warnings.warn(f"numba engine: blocks {missing} of {python.sys.name!r} have no "
                          "numba kernel; simulating with the Python engine",
                          NumbaFallbackWarning, stacklevel=3)
        return python
    fast = NumbaSystem(sys, params)
    if engine == "auto" and not pays_to_compile(python, evaluations, fast.cached,
                                                fast.loaded):
        return python
    return fast


def default_engine(engine: str | None = None) -> str | None:
    """``engine``, or for None the default engine: ``$ADAPTCTL_ENGINE`` if set, else
    ``"compiled"``; the one place the default is chosen (:func:`compile_system`,
    :func:`adaptctl.analysis.simulate`).

    Examples
    --------
    >>> default_engine("numba")
    'numba'
    """
    return os.environ.get(ENGINE_ENV, "compiled") if engine is None else engine


def compile_system(sys, params: Mapping | None = None, engine: str | None = "python",
                   evaluations: float | None = None, *, timepts=None,
                   solve_ivp_kwargs: Mapping | None = None) -> CompiledSystem:
    """Compile a python-control system into a flat right-hand side.

    Parameters
    ----------
    sys : control.InterconnectedSystem, control.NonlinearIOSystem or control.StateSpace
        The system; nested interconnections are flattened into their leaf blocks.
    params : dict, optional
        Parameter values, resolved for every block exactly as
        :func:`control.input_output_response` does (block defaults, then the
        interconnection's parameters, then ``params``).
    engine : {"python", "compiled", "numba", "auto"} or None, default "python"
        ``"python"`` (alias ``"compiled"``): the right-hand side calls the blocks' Python
        functions. ``"numba"``: one fused right-hand side compiled by numba from the blocks'
        kernels (:mod:`adaptctl.analysis.simulation.kernels`), with compiled integrators; if a block
        has no kernel, a :class:`~adaptctl.analysis.simulation.numba_codegen.NumbaFallbackWarning`
        names it and the Python engine is used. ``"auto"``: numba when every block has a
        kernel and ``evaluations`` right-hand sides in Python would cost more than compiling
        (see :func:`pays_to_compile`), Python otherwise, silently. None: the default engine of
        :func:`adaptctl.analysis.simulate`, ``$ADAPTCTL_ENGINE`` if set, else ``"compiled"``.
    evaluations : float, optional
        Expected number of right-hand-side evaluations, for ``engine="auto"`` (unknown counts
        as many).
    timepts : array_like, optional
        Time points of the one run the system is compiled for: without ``evaluations``,
        ``"auto"`` estimates them from ``timepts`` and ``solve_ivp_kwargs`` as
        :func:`adaptctl.analysis.simulate` does.  Leave both out for a system compiled for
        reuse (many runs: counts as long).
    solve_ivp_kwargs : dict, optional
        The solver settings of that run (``method``, ``step`` of
        :class:`~adaptctl.analysis.FixedStepRK4`, ...), with ``timepts``.

    Returns
    -------
    CompiledSystem
        With ``dynamics(t, x, u)``, ``output(t, x, u)`` and ``rhs(ufun)``; for the numba
        engine a :class:`~adaptctl.analysis.simulation.numba_codegen.NumbaSystem`.

    Raises
    ------
    ValueError
        If ``sys`` is not an input/output system.
    AlgebraicLoopError
        If a loop of linear feedthrough is ill-posed (``I - D K`` singular).

    Notes
    -----
    A caller (an application, a scenario) leaves the choice of engine here: it passes
    ``engine=None`` and describes its run (``timepts``, ``solve_ivp_kwargs``) instead of reading
    ``$ADAPTCTL_ENGINE`` or estimating the run length itself.

    Linear blocks (``StateSpace``, including linear interconnections) are eliminated exactly:
    a well-posed loop of linear feedthrough is solved rather than iterated. A nonlinear block
    has feedthrough unless its output function provably never reads its input argument (for
    example ``outfcn=None`` or ``lambda t, x, u, params: x``). A loop through nonlinear blocks
    with feedthrough (for example a controller output that depends on a regressor computed
    from another of its outputs) is evaluated by Gauss-Seidel fixed-point passes, re-evaluating
    only blocks whose input changed, until every signal is exactly settled as in
    python-control's sweeps; it raises :class:`AlgebraicLoopError` if they do not settle. A
    block built by :func:`adaptctl.analysis.joint_nlsys` (one law for its state derivative and its
    outputs) is evaluated once per solver right-hand side when it is outside such a loop; in
    a loop, and in ``dynamics``/``output``/discrete-time steps, its two parts are evaluated
    apart, like any other block.

    Examples
    --------
    >>> import control, numpy as np
    >>> from adaptctl.analysis import compile_system
    >>> plant = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u", outputs="y")
    >>> sat = control.nlsys(None, lambda t, x, u, p: np.clip(u, -1, 1), inputs="e",
    ...                     outputs="u", name="sat")
    >>> err = control.summing_junction(["r", "-y"], "e")
    >>> loop = control.interconnect([plant, sat, err], inplist="r", outlist="y")
    >>> fast = compile_system(loop)
    >>> fast.dynamics(0.0, [0.5], [3.0]), loop.dynamics(0.0, [0.5], [3.0])
    (array([0.5]), array([0.5]))
    >>> run = compile_system(loop, engine="auto", timepts=np.linspace(0, 5, 51),
    ...                      solve_ivp_kwargs={"method": "RK45"})
    >>> type(run).__name__       # ``sat`` has no numba kernel (and the run is short): Python
    'CompiledSystem'
    """
    engine = default_engine(engine)
    if engine == "auto" and evaluations is None and timepts is not None:
        T = np.asarray(timepts, dtype=float).reshape(-1)
        evaluations = expected_evaluations(T, dict(solve_ivp_kwargs or {}),
                                           not control.isctime(sys))
    return compile_with(sys, params, engine, evaluations)
