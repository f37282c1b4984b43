"""Batches of one compiled model: many parameter samples in one compiled, parallel call.

A Monte Carlo campaign over block parameters (a dead-zone width, a gain) simulates one block
diagram many times; only the blocks' parameter vectors change. :func:`simulate_batch` runs a
:class:`~adaptctl.analysis.simulation.numba_codegen.NumbaSystem` for N samples in one call of the
generated ``run_*_batch`` functions (a ``numba.prange`` loop over the samples, on all cores):
each sample's parameter vectors replace those of the named blocks, and each sample runs the
same compiled integrator as :func:`adaptctl.analysis.simulate` would one by one, so the results are
identical to running the samples one at a time. :func:`batch_campaign` is the
``monte_carlo(..., batch=...)`` path of :func:`adaptctl.analysis.monte_carlo`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import control
import numpy as np

from adaptctl.analysis.errors import BatchError
from adaptctl.analysis.simulation.fixed_step import FixedStepRK4
from adaptctl.analysis.simulation.systems import start_state

__all__ = ["BatchError", "batch_campaign", "simulate_batch"]


def _stacked_params(fast, overrides: Sequence[Mapping[str, Any]]) -> list[np.ndarray]:
    names = [leaf.sys.name for leaf in fast._plan["nonlin"]]
    base = list(fast.params)
    stacks = [np.repeat(p[None, :], len(overrides), axis=0) for p in base]
    for i, over in enumerate(overrides):
        for name, value in over.items():
            if name not in names:
                raise BatchError(f"sample {i}: no block named {name!r} with a kernel; blocks "
                                 f"are {names}")
            j = names.index(name)
            value = np.asarray(value, dtype=float).reshape(-1)
            if value.shape != base[j].shape:
                raise BatchError(f"sample {i}: parameters of {name!r} must have "
                                 f"{base[j].size} entries, got {value.size}")
            stacks[j][i] = value
    return [np.ascontiguousarray(s) for s in stacks]


def simulate_batch(fast, timepts, inputs, X0=None, overrides: Sequence[Mapping[str, Any]] = (),
                   *, solve_ivp_kwargs: Mapping | None = None) -> list[control.TimeResponseData]:
    """Simulate a numba-compiled system for many parameter samples in one parallel call.

    Parameters
    ----------
    fast : NumbaSystem
        ``compile_system(sys, engine="numba")``.
    timepts : array_like
        Time points (shared).
    inputs : array_like
        ``(ninputs, len(timepts))`` shared by all samples, or ``(N, ninputs, len(timepts))``.
    X0 : array_like or None, optional
        Initial state shared by all samples, or one row per sample ``(N, nstates)``; None
        (default) is the compiled system's designed initial state
        (:func:`~adaptctl.analysis.simulation.systems.start_state`, as for
        :func:`adaptctl.analysis.simulate`).
    overrides : sequence of dict
        Per sample, ``{block name: kernel parameter vector}`` (e.g.
        ``adaptctl.blocks.deadzone.deadzone_params(...)``) replacing the compiled blocks' own.
    solve_ivp_kwargs : dict, optional
        ``method="RK45"`` (default; ``rtol``, ``atol``, ``max_step``, ``first_step``) or
        :func:`adaptctl.analysis.rk4_options`; a discrete-time system is stepped.

    Returns
    -------
    list of control.TimeResponseData
        One response per sample; a failed sample has ``success`` False, its message, and NaN
        after the time it stopped.

    Raises
    ------
    BatchError
        On an unknown block name or a parameter vector of the wrong size.
    ValueError
        On solver settings other than RK45, fixed-step RK4 or discrete steps.

    Examples
    --------
    >>> import control, numpy as np
    >>> from adaptctl import blocks
    >>> from adaptctl.analysis import compile_system
    >>> plant = control.ss(-1.0, 1.0, 1.0, 0.0, inputs="u[0]", outputs="y", name="plant")
    >>> loop = control.interconnect(
    ...     [plant, blocks.deadzone(1.0, 1.0, 0.1, -0.1, name="dz"),
    ...      control.summing_junction(["r", "-y"], "v[0]")], inplist="r", outlist="y")
    >>> fast = compile_system(loop, engine="numba")
    >>> from adaptctl.blocks.deadzone import deadzone_params
    >>> widths = [0.1, 0.5]
    >>> over = [{"dz": deadzone_params(1.0, 1.0, w, -w)} for w in widths]
    >>> res = simulate_batch(fast, np.linspace(0, 20, 5), np.ones((1, 5)), [0.0], over)
    >>> [round(float(r.outputs[-1]), 4) for r in res]          # y = (1 - y - w) at rest
    [0.45, 0.25]
    """
    T = np.ascontiguousarray(timepts, dtype=float).reshape(-1)
    N = len(overrides)
    stacks = _stacked_params(fast, overrides)
    U = np.asarray(inputs, dtype=float)
    U = np.broadcast_to(U.reshape((-1, fast.ninputs, T.size)), (N, fast.ninputs, T.size))
    UT = np.ascontiguousarray(np.transpose(U, (0, 2, 1)))
    x0 = np.asarray(start_state(fast.sys, X0), dtype=float)
    x0 = np.ascontiguousarray(np.broadcast_to(x0.reshape(-1, fast.nstates), (N, fast.nstates)))
    options = dict(solve_ivp_kwargs or {})
    m = fast._module
    status = np.zeros(N, dtype=int)
    if not control.isctime(fast.sys):
        XS, YS = m.run_discrete_batch(T, UT, x0, T, *stacks)
        KS = np.full(N, T.size)
    elif options.get("method") is FixedStepRK4:
        XS, YS, status, KS = m.run_rk4_batch(T, UT, x0, float(options["step"]), T, *stacks)
    elif options.get("method", "RK45") == "RK45":
        atol = np.broadcast_to(np.asarray(options.get("atol", 1e-6), dtype=float),
                               (fast.nstates,)).copy()
        rtol = max(float(options.get("rtol", 1e-3)), 100 * np.finfo(float).eps)
        first = options.get("first_step")
        XS, YS, status, KS = m.run_rk45_batch(
            T, UT, x0, T, rtol, atol, float(options.get("max_step", np.inf)),
            0.0 if first is None else float(first), *stacks)
    else:
        raise ValueError("simulate_batch integrates with RK45, FixedStepRK4 or discrete steps, "
                         f"got method={options.get('method')!r}")
    model = fast.sys
    out = []
    for i in range(N):
        k = int(KS[i])
        message = None if status[i] == 0 else (
            "solve_ivp failed: state became NaN/inf" if status[i] == 1 else
            "solve_ivp failed: Required step size is less than spacing between numbers.")
        out.append(control.TimeResponseData(
            T[:k], YS[i][:, :k], XS[i][:, :k], U[i][:, :k], issiso=model.issiso(),
            output_labels=model.output_labels, input_labels=model.input_labels,
            state_labels=model.state_labels, sysname=model.name, return_x=True,
            success=bool(status[i] == 0), message=message))
    return out


def batch_campaign(problem: Mapping, draws: list[dict], batch: Callable,
                   metric: Callable | None, keep_response: bool,
                   bound: float | None) -> list[tuple]:
    """The samples of :func:`adaptctl.analysis.monte_carlo` with ``batch=``: one model, one call.

    ``problem`` (built from the first sample) gives the model, compiled by numba;
    ``batch(params)`` gives each sample's ``{block name: kernel parameter vector}``. Returns
    per sample ``(success, response, metrics, error, elapsed)``, checked as
    :func:`adaptctl.analysis.monte_carlo` checks a sample (solver failure, non-finite values,
    ``bound``); ``elapsed`` is the campaign's time per sample.
    """
    from adaptctl.analysis.simulation.engine import compile_system
    from adaptctl.analysis.simulation.numba_codegen import NumbaSystem

    start = time.perf_counter()
    fast = compile_system(problem["sys"], problem.get("params"), engine="numba")
    if not isinstance(fast, NumbaSystem):
        raise BatchError(f"batch runs need every block of {problem['sys'].name!r} to have a "
                         "numba kernel")
    x0 = np.zeros(fast.nstates) + np.asarray(start_state(problem["sys"], problem.get("X0")),
                                             dtype=float).reshape(-1)
    T = np.asarray(problem["timepts"], dtype=float)
    U = np.broadcast_to(np.asarray(problem.get("inputs", 0.0), dtype=float).reshape(
        fast.ninputs, -1), (fast.ninputs, T.size))
    responses = simulate_batch(fast, T, U, x0, [batch(p) for p in draws],
                               solve_ivp_kwargs=problem.get("solve_ivp_kwargs"))
    each = (time.perf_counter() - start) / max(len(draws), 1)
    rows = []
    for resp in responses:
        finite = np.all(np.isfinite(resp.y)) and np.all(np.isfinite(resp.x))
        error = None
        if not resp.success:
            error = str(resp.message)
        elif not finite:
            error = "diverged: non-finite trajectory"
        elif bound is not None and resp.x.size and np.max(np.abs(resp.x)) > bound:
            error = f"diverged: |x| exceeded {bound:g}"
        metrics = None
        if error is None and metric is not None:
            try:
                metrics = metric(resp)
            except Exception as exc:
                error = f"metric failed: {type(exc).__name__}: {exc}"
        rows.append((error is None, resp if keep_response else None, metrics, error, each))
    return rows
