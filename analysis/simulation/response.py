"""The simulation entry point: :func:`simulate` integrates any python-control system.

A drop-in replacement for :func:`control.input_output_response`: the system is compiled once by
:func:`adaptctl.analysis.simulation.compile_system` and integrated with
:func:`scipy.integrate.solve_ivp`
(or stepped exactly in discrete time). The same call selects the fixed-step solver
(``step=``), starts from the parts' initial states (:func:`initial_state`), runs
python-control's own engine for comparison (``engine="python-control"``) and refuses a
diverged response (:func:`check_response`).
"""

from __future__ import annotations

import bisect
import time as _time
from collections.abc import Callable, Mapping

import control
import numpy as np
import scipy.integrate

from adaptctl.analysis.errors import (
    EngineError,
    InvalidValueError,
    ShapeError,
    SimulationDivergedError,
)
from adaptctl.analysis.signals import is_discrete
from adaptctl.analysis.simulation.budget import (
    DEFAULT_MAX_STEPS,
    Verdict,
    budgeted_solver,
    check_budget,
)
from adaptctl.analysis.simulation.compiled import CompiledSystem
from adaptctl.analysis.simulation.engine import compile_system, default_engine
from adaptctl.analysis.simulation.fixed_step import FixedStepRK4, rk4_options
from adaptctl.analysis.simulation.numba_response import compiled_run, expected_evaluations
from adaptctl.analysis.simulation.systems import start_state
from adaptctl.analysis.validation import checked_array, checked_signal

__all__ = ["check_response", "simulate"]

_ENGINES = ("compiled", "python", "numba", "auto", "python-control")


def _input_array(inputs, T: np.ndarray, ninputs: int) -> np.ndarray:
    """Inputs as an ``(ninputs, len(T))`` array, with python-control's broadcasting rules."""
    nt = T.size
    if isinstance(inputs, (tuple, list)) and len(inputs) != nt:
        parts = []
        for i, u in enumerate(inputs):
            u = checked_signal(u, f"input element {i}")
            if u.ndim == 0 or (u.ndim == 1 and u.shape[0] != nt):
                u = np.outer(u, np.ones(nt))
            elif not ((u.ndim == 1 and u.shape[0] == nt) or (u.ndim == 2 and u.shape[1] == nt)):
                raise ShapeError(f"input element {i} has inconsistent shape {u.shape}")
            parts.append(np.atleast_2d(u))
        U = np.vstack(parts) if parts else np.zeros((0, nt))
    else:
        U = checked_signal(inputs, "inputs")
        if U.ndim == 0:
            U = np.full((ninputs, nt), float(U))
    if ninputs == 1 and U.shape == (nt,):
        U = U.reshape(1, nt)
    if U.shape != (ninputs, nt):
        raise ShapeError(
            f"inputs must have shape ({ninputs}, {nt}) for {ninputs} inputs and {nt} time "
            f"points, got {U.shape}")
    if not np.all(np.isfinite(U)):
        raise InvalidValueError("inputs contain non-finite values")
    return U


def _initial_state(X0, nstates: int) -> np.ndarray:
    """Initial state, flattened and zero-padded as python-control does."""
    if isinstance(X0, (tuple, list)):
        x0 = np.concatenate([checked_signal(v, "X0").reshape(-1)
                             for v in X0] or [np.zeros(0)])
    elif np.ndim(X0) == 0 and not isinstance(X0, str | bytes):
        x0 = np.full(nstates, float(checked_signal(X0, "X0")))
    else:
        x0 = checked_signal(X0, "X0").reshape(-1)
    if x0.size > nstates:
        raise ShapeError(f"X0 has {x0.size} entries, the system has {nstates} states")
    if x0.size < nstates:
        x0 = np.concatenate([x0, np.zeros(nstates - x0.size)])
    if not np.all(np.isfinite(x0)):
        raise InvalidValueError(f"X0 contains non-finite values: {x0}")
    return x0


def _interpolator(T: np.ndarray, U: np.ndarray) -> Callable[[float], np.ndarray]:
    """Linear interpolation of the inputs, the same formula as python-control's."""
    if U.shape[0] == 0:
        empty = np.zeros(0)
        return lambda t: empty
    if (U == U[:, :1]).all():
        constant = U[:, 0].copy()
        return lambda t: constant
    rows: list[np.ndarray] = []
    times: list[float] = []

    def ufun(t):
        if not rows:                  # built on first use: a compiled run never calls it
            rows.extend(np.ascontiguousarray(U[:, k]) for k in range(U.shape[1]))
            times.extend(T.tolist())
        idx = min(max(bisect.bisect_left(times, t), 1), len(times) - 1)
        a = (t - times[idx - 1]) / (times[idx] - times[idx - 1])
        return rows[idx - 1] * (1.0 - a) + rows[idx] * a
    return ufun


def _diverged(message: str, time: float | None, signal: str | None) -> SimulationDivergedError:
    """A :class:`SimulationDivergedError` with ``time`` and ``signal`` attributes."""
    err = SimulationDivergedError(message)
    err.time, err.signal = time, signal
    return err


def _labels(labels, n: int, prefix: str) -> list[str]:
    labels = list(labels) if labels is not None else []
    return [str(labels[k]) if k < len(labels) else f"{prefix}[{k}]" for k in range(n)]


def check_response(resp: control.TimeResponseData, name: str | None = None,
                   t_final: float | None = None, bound: float | None = None) -> None:
    """Refuse a diverged response: a solver failure, NaN/inf, a value beyond a bound, an early end.

    Parameters
    ----------
    resp : control.TimeResponseData
        A response of :func:`simulate` or :func:`control.input_output_response` (run with
        ``ignore_errors=True``).
    name : str, optional
        System name for the message (default ``resp.sysname``).
    t_final : float, optional
        Last time the response should reach; an earlier end is a divergence.
    bound : float, optional
        Largest admissible magnitude of a state or output (default: only NaN/inf diverge).

    Raises
    ------
    adaptctl.analysis.errors.SimulationDivergedError
        Naming the system, the first time at which the response failed, became NaN/inf or left
        the bound (in a state or an output) or stopped, and the offending signal; the error's
        ``time`` and ``signal`` attributes hold them (``signal`` is None for a solver failure
        or an early end).

    Examples
    --------
    >>> import control, numpy as np
    >>> resp = control.TimeResponseData([0.0, 1.0, 2.0], [0.0, 1.0, np.inf], issiso=True,
    ...                                 sysname="loop", output_labels=["y"])
    >>> check_response(resp)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.SimulationDivergedError: ... diverged: NaN/inf in output y from t = 2
    >>> check_response(resp.__class__([0.0, 1.0], [0.0, 5.0], issiso=True), "lag", bound=2.0)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.SimulationDivergedError: ... output y[0] = 5 exceeds the bound 2 at t =
    1
    """
    if not isinstance(resp, control.TimeResponseData):
        raise InvalidValueError(
            f"resp must be a control.TimeResponseData, got {type(resp).__name__}")
    name = resp.sysname if name is None else name
    time = np.asarray(resp.time, dtype=float).reshape(-1)
    if not resp.success:
        when = float(time[-1]) if time.size else None
        at = f" at t = {when:g}" if when is not None else ""
        raise _diverged(f"simulation of {name!r} failed{at}: {resp.message}", when, None)
    outputs = np.asarray(resp.y, dtype=float).reshape(-1, time.size)
    states = (np.zeros((0, time.size)) if resp.x is None
              else np.asarray(resp.x, dtype=float).reshape(-1, time.size))
    signals = np.vstack([states, outputs])
    names = ([f"state {s}" for s in _labels(resp.state_labels, states.shape[0], "x")]
             + [f"output {s}" for s in _labels(resp.output_labels, outputs.shape[0], "y")])
    bad = ~np.isfinite(signals)
    if bad.any():
        k = int(np.argmax(bad.any(axis=0)))
        row = int(np.argmax(bad[:, k]))
        raise _diverged(f"simulation of {name!r} diverged: NaN/inf in {names[row]} from "
                        f"t = {time[k]:g}", float(time[k]), names[row].split(" ", 1)[1])
    if bound is not None:
        over = np.abs(signals) > bound
        if over.any():
            k = int(np.argmax(over.any(axis=0)))
            row = int(np.argmax(over[:, k]))
            raise _diverged(
                f"simulation of {name!r} diverged: {names[row]} = {signals[row, k]:g} exceeds "
                f"the bound {bound:g} at t = {time[k]:g}", float(time[k]),
                names[row].split(" ", 1)[1])
    if t_final is not None and time.size and time[-1] < t_final - 1e-12 * max(1.0, abs(t_final)):
        raise _diverged(
            f"simulation of {name!r} stopped early at t = {time[-1]:g}, before t = {t_final:g}",
            float(time[-1]), None)


def simulate(sys, timepts, inputs=0.0, X0=None, params: Mapping | None = None, *,
             step: float | None = None, engine: str | None = None,
             solve_ivp_kwargs: Mapping | None = None, ignore_errors: bool = False,
             return_states: bool = False, squeeze: bool | None = None,
             max_steps: int | None = DEFAULT_MAX_STEPS, timeout: float | None = None,
             divergence_bound: float | None = None,
             **kwargs) -> control.TimeResponseData:
    """Simulate a python-control system through its compiled right-hand side.

    A drop-in replacement for :func:`control.input_output_response` that evaluates the
    interconnection through :func:`compile_system`: same arguments, same solver defaults
    (:func:`scipy.integrate.solve_ivp`, ``method='RK45'``, ``t_eval=timepts``), same input
    interpolation, and the same :class:`control.TimeResponseData` result. Discrete-time
    systems are stepped exactly, one sample per time point. Blocks with memory (such as a
    backlash written with a real state) are integrated through their own update functions, so
    they stay exact.

    Parameters
    ----------
    sys : InterconnectedSystem, NonlinearIOSystem, StateSpace or CompiledSystem
        System to simulate (a :class:`CompiledSystem` is reused as compiled).
    timepts : array_like
        Increasing time points at which the inputs are given and the response is returned.
    inputs : array_like, list or float, optional
        Inputs, broadcast like :func:`control.input_output_response` (default 0).
    X0 : array_like, list or float, optional
        Initial state; a list is flattened and zero-padded. Default :func:`initial_state`
        of ``sys``: the ``x0`` of its :class:`AdaptiveIOSystem` parts, zero elsewhere.
    params : dict, optional
        Parameter values for the blocks.
    step : float, optional
        Continuous time only: integrate with :class:`FixedStepRK4` of this step (for loops
        with discontinuous adaptive inverses) instead of ``method``; tolerances are ignored.
    engine : {"compiled", "python", "numba", "auto", "python-control"}, optional
        Default ``$ADAPTCTL_ENGINE`` if set, else ``"compiled"``.
        ``"compiled"`` (alias ``"python"``): the Python fast path of :func:`compile_system`;
        ``"numba"``: the fused compiled right-hand side, integrated by compiled RK4, RK45 or
        discrete steps (other solvers run :func:`scipy.integrate.solve_ivp` on it), falling
        back to Python with a warning if a block has no kernel; ``"auto"``: numba when every
        block has a kernel and the run repays the compilation; ``"python-control"`` runs
        :func:`control.input_output_response` with the same arguments (for comparison). A
        :class:`CompiledSystem` is used as it is, whatever its engine.
    solve_ivp_kwargs : dict, optional
        Keywords for :func:`scipy.integrate.solve_ivp` (as in python-control).
    ignore_errors : bool, optional
        If True, return the response whatever happened: a solver failure, an exhausted
        budget or a divergence caught during the run is reported through
        ``response.success`` and ``response.message`` (the response ends there), and
        NaN/inf or an early end are left for the caller to inspect.
    return_states, squeeze : optional
        As in :func:`control.input_output_response` (``return_x`` is accepted too).
    max_steps : int or None, default :data:`~adaptctl.analysis.simulation.budget.DEFAULT_MAX_STEPS`
        Step budget: the most solver steps (accepted or rejected; in discrete time, samples)
        of the run; None for no limit.  A run that stalls ends with a
        :class:`~adaptctl.analysis.errors.SimulationDivergedError` instead of hanging.
    timeout : float or None, optional
        Wall-clock budget in seconds (default None: no limit), checked at every solver step.
    divergence_bound : float or None, optional
        A run whose state leaves ``max|x_i| <= divergence_bound`` diverges there (default
        None: only NaN/inf diverge); the outputs are checked against it after the run.
    **kwargs
        Further :func:`scipy.integrate.solve_ivp` keywords (``method``, ``rtol``, ``atol``,
        ``max_step``, ``t_eval`` or ``evaluation_times``, ``events``, ...).

    Returns
    -------
    control.TimeResponseData
        Time, outputs, states and inputs, with the system's signal names.

    Raises
    ------
    ValueError
        On malformed time points, inputs, initial state, ``step`` or ``engine``, or a
        discrete-time system whose sampling time differs from the spacing of ``timepts``.
    adaptctl.analysis.errors.SimulationDivergedError
        Unless ``ignore_errors``: if the solver fails, a budget is exhausted, a state or
        output becomes NaN/inf or leaves ``divergence_bound``, or the response ends before the
        last time point without a terminal event (:func:`check_response`).  The message and
        the error's ``time`` and ``signal`` attributes name the time and the offending state
        or output (for an exhausted budget: the largest state).

    Examples
    --------
    >>> import control, numpy as np
    >>> from adaptctl.analysis import simulate
    >>> plant = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u", outputs="y")
    >>> sat = control.nlsys(None, lambda t, x, u, p: np.clip(u, -1, 1), inputs="e",
    ...                     outputs="u", name="sat")
    >>> err = control.summing_junction(["r", "-y"], "e")
    >>> loop = control.interconnect([plant, sat, err], inplist="r", outlist="y")
    >>> T = np.linspace(0, 5, 51)
    >>> fast = simulate(loop, T, 2.0, rtol=1e-9, atol=1e-12)
    >>> ref = simulate(loop, T, 2.0, rtol=1e-9, atol=1e-12, engine="python-control")
    >>> bool(np.allclose(fast.outputs, ref.outputs, rtol=1e-6, atol=1e-9))
    True
    >>> rk4 = simulate(loop, T, 2.0, step=0.01)
    >>> bool(np.allclose(rk4.outputs, ref.outputs, atol=1e-6))
    True
    >>> unstable = control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]], states="q", name="unstable")
    >>> simulate(unstable, T, 0.0, 1.0, divergence_bound=100.0)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.SimulationDivergedError: ... state q left the divergence bound 100 at t
    = 4.6...
    """
    if not isinstance(sys, control.InputOutputSystem | CompiledSystem):
        raise InvalidValueError(f"sys must be a python-control system or a CompiledSystem, "
                                f"got {type(sys).__name__}")
    T = checked_array(timepts, "timepts").reshape(-1)
    if T.size < 2 or np.any(np.diff(T) <= 0):
        raise InvalidValueError(
            f"timepts must be at least two increasing finite values, got {T}")
    engine = default_engine(engine)
    if not isinstance(engine, str) or engine not in _ENGINES:
        raise EngineError(f"engine must be one of {_ENGINES}, got {engine!r}")
    check_budget(max_steps, timeout, divergence_bound)
    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    model = sys.sys if isinstance(sys, CompiledSystem) else sys
    options = dict(solve_ivp_kwargs or {})
    if "solve_ivp_method" in kwargs:
        options["method"] = kwargs.pop("solve_ivp_method")
    if "evaluation_times" in kwargs:                      # python-control's name for t_eval
        options["t_eval"] = kwargs.pop("evaluation_times")
    return_states = bool(kwargs.pop("return_x", return_states))
    options.update(kwargs)
    if step is not None:
        if is_discrete(model):
            raise InvalidValueError(
                f"step={step!r} selects a fixed-step solver for continuous time, but "
                f"{model.name!r} is discrete (dt={model.dt!r})")
        if "method" in options:
            raise InvalidValueError(
                f"step={step!r} selects FixedStepRK4, got method={options['method']!r} as well")
        options.update(rk4_options(step))
    options.setdefault("method", "RK45")
    t_eval = options.pop("t_eval", T)
    options.pop("vectorized", None)
    terminal = options.get("events") is not None
    X0 = start_state(model, X0)
    budget = {"max_steps": max_steps, "timeout": timeout, "bound": divergence_bound}
    plain_options = dict(options)             # before the budget wraps the solver
    if is_discrete(model):
        verdict = Verdict()
    else:
        options["method"], verdict = budgeted_solver(options["method"], **budget,
                                                     labels=model.state_labels)

    with np.errstate(all="ignore"):
        if engine == "python-control":
            if isinstance(sys, CompiledSystem):
                raise InvalidValueError(
                    "engine='python-control' simulates the system itself, got the "
                    f"CompiledSystem of {model.name!r}; pass its .sys")
            resp = control.input_output_response(
                model, T, _input_array(inputs, T, model.ninputs),
                _initial_state(X0, model.nstates), params=params, ignore_errors=True,
                return_states=return_states, squeeze=squeeze, solve_ivp_kwargs=options,
                evaluation_times=t_eval)
        else:
            resp = _compiled_response(sys, T, inputs, X0, params, options, t_eval,
                                      return_states, squeeze, budget, verdict, engine,
                                      plain_options)
    if not ignore_errors:
        if verdict.reason is not None:
            what = {"bound": "diverged", "non-finite": "diverged",
                    "solver": f"failed at t = {verdict.time:g}: solve_ivp failed"}.get(
                verdict.reason, "stopped")
            raise _diverged(f"simulation of {model.name!r} {what}: {verdict.message}",
                            verdict.time, verdict.signal)
        t_final = None if terminal or t_eval is None else float(np.max(t_eval))
        check_response(resp, model.name, t_final, divergence_bound)
    return resp


def _compiled_response(sys, T: np.ndarray, inputs, X0, params: Mapping | None, options: dict,
                       t_eval, return_states: bool, squeeze: bool | None,
                       budget: dict, verdict: Verdict, engine: str = "compiled",
                       plain_options: Mapping | None = None) -> control.TimeResponseData:
    """The response of the compiled engine, solver failures reported through ``success``."""
    if isinstance(sys, CompiledSystem):
        if params is not None:
            raise InvalidValueError(
                "params of a CompiledSystem are bound by compile_system(sys, params); got "
                f"params={params!r} as well")
        fast = sys
    else:
        fast = compile_system(sys, params, engine, expected_evaluations(
            T, plain_options or options, not control.isctime(sys)))
    model = fast.sys
    U = _input_array(inputs, T, fast.ninputs)
    x0 = _initial_state(X0, fast.nstates)
    ufun = _interpolator(T, U)

    success, message = True, None
    # The numba engine's compiled integrators stop on NaN/inf and on step-size underflow;
    # a wall-clock budget or a divergence bound needs the budgeted solve_ivp path instead.
    in_compiled = (hasattr(fast, "integrate") and budget["timeout"] is None
                   and budget["bound"] is None)
    run = None if fast.nstates == 0 or not in_compiled else compiled_run(
        fast, T, U, x0, _within_steps(plain_options or options, T, budget["max_steps"]),
        t_eval, not control.isctime(model))
    if run is not None:                       # the numba engine's compiled integrators
        times, states, outputs, success, message = run
    elif fast.nstates == 0:
        times = T if t_eval is None else np.asarray(t_eval, dtype=float)
        states = np.zeros((0, times.size))
    elif control.isctime(model):
        soln = scipy.integrate.solve_ivp(fast.rhs(ufun), (T[0], T[-1]), x0, t_eval=t_eval,
                                         **options)
        if not soln.success:
            message = "solve_ivp failed: " + soln.message
            success = False
        # a failure on the first step leaves no sample: keep the arrays' shapes all the same
        times = np.asarray(soln.t, dtype=float).reshape(-1)
        states = np.asarray(soln.y, dtype=float).reshape(fast.nstates, times.size)
    else:
        times = T if t_eval is None else np.asarray(t_eval, dtype=float)
        spacing = times[1] - times[0]
        if not np.allclose(np.diff(times), spacing):
            raise InvalidValueError("time points must be equally spaced for a discrete-time system")
        if model.dt is not True and not np.isclose(spacing, model.dt):
            raise InvalidValueError(
                f"time step {spacing:g} of timepts differs from the sampling time {model.dt:g}")
        max_steps, timeout, bound = budget["max_steps"], budget["timeout"], budget["bound"]
        if max_steps is not None and times.size > max_steps:
            raise InvalidValueError(
                f"timepts has {times.size} samples, more than max_steps={max_steps} of "
                f"{model.name!r}; pass a larger max_steps (or None)")
        deadline = None if timeout is None else _time.monotonic() + timeout
        labels = _labels(model.state_labels, fast.nstates, "x")
        states = np.empty((fast.nstates, times.size))
        outputs = np.empty((fast.noutputs, times.size))
        x = x0
        if in_compiled:                        # the numba engine steps in compiled code
            states, outputs = fast.integrate("discrete", T, U, x0, times, {})
            bad = ~np.all(np.isfinite(states), axis=0)
            if bad.any():
                k = int(np.argmax(bad))
                stop = _discrete_verdict(states[:, k], float(times[k]), k, None, None, None,
                                         labels)
                verdict.reason, verdict.time, verdict.signal, verdict.message = stop
                verdict.steps = k
                success, message = False, stop[3]
                times, states, outputs = times[:k], states[:, :k], outputs[:, :k]
        for k, t in enumerate(() if in_compiled else times):
            states[:, k] = x
            stop = _discrete_verdict(x, float(t), k, deadline, timeout, bound, labels)
            if stop is not None:
                verdict.reason, verdict.time, verdict.signal, verdict.message = stop
                verdict.steps = k
                success, message = False, stop[3]
                times, states, outputs = times[:k], states[:, :k], outputs[:, :k]
                break
            outputs[:, k], x = fast.step(t, x, ufun(t))
    if verdict.reason is not None and success:
        success, message = False, verdict.message
    if times.shape == T.shape and np.array_equal(times, T):
        u_out = U.copy()                       # the interpolation is exact on the grid
    else:
        u_out = np.array([ufun(t) for t in times]).T.reshape(fast.ninputs, times.size)
    if run is None and (fast.nstates == 0 or control.isctime(model)):
        outputs = fast.outputs(times, states, u_out)
    return control.TimeResponseData(
        times, outputs, states, u_out, params=params, issiso=model.issiso(),
        output_labels=model.output_labels, input_labels=model.input_labels,
        state_labels=model.state_labels, sysname=model.name,
        title="Input/output response for " + str(model.name), return_x=return_states,
        squeeze=squeeze, success=success, message=message)


def _within_steps(options: Mapping, T: np.ndarray, max_steps: int | None) -> Mapping:
    """``options`` for a compiled fixed-step run, or ``{"method": None}`` (not compiled) when
    its step count would exceed ``max_steps`` (the budgeted solve_ivp then reports it)."""
    if max_steps is None or options.get("method") is not FixedStepRK4:
        return options
    steps = float(T[-1] - T[0]) / float(options["step"])
    return options if steps <= max_steps else {"method": None}


def _discrete_verdict(x: np.ndarray, t: float, k: int, deadline: float | None,
                      timeout: float | None, bound: float | None, labels: list[str]):
    """``(reason, time, signal, message)`` if a discrete run must stop at sample ``k``."""
    finite = np.isfinite(x)
    if not finite.all():
        signal = labels[int(np.argmin(finite))]
        return "non-finite", t, signal, f"state {signal} became NaN/inf at t = {t:g}"
    if bound is not None and x.size and np.max(np.abs(x)) > bound:
        j = int(np.argmax(np.abs(x)))
        return ("bound", t, labels[j], f"state {labels[j]} = {x[j]:g} left the divergence "
                f"bound {bound:g} at t = {t:g}")
    if deadline is not None and k % 64 == 0 and _time.monotonic() > deadline:
        j = int(np.argmax(np.abs(x))) if x.size else None
        signal = labels[j] if j is not None else None
        return ("timeout", t, signal, f"wall-clock budget of {timeout:g} s exhausted at "
                f"t = {t:g}")
    return None
