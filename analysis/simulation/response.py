"""The simulation entry point: :func:`simulate` integrates any python-control system.

A drop-in replacement for :func:`control.input_output_response`: the system is compiled once by
:func:`analysis.simulation.compile_system` and integrated with :func:`scipy.integrate.solve_ivp`
(or stepped exactly in discrete time).
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Mapping

import control
import numpy as np
import scipy.integrate

from analysis.errors import SimulationDivergedError
from analysis.simulation.compiled import CompiledSystem, compile_system

__all__ = ["simulate"]


def _input_array(inputs, T: np.ndarray, ninputs: int) -> np.ndarray:
    """Inputs as an ``(ninputs, len(T))`` array, with python-control's broadcasting rules."""
    nt = T.size
    if isinstance(inputs, (tuple, list)) and len(inputs) != nt:
        parts = []
        for i, u in enumerate(inputs):
            u = np.asarray(u, dtype=float)
            if u.ndim == 0 or (u.ndim == 1 and u.shape[0] != nt):
                u = np.outer(u, np.ones(nt))
            elif not ((u.ndim == 1 and u.shape[0] == nt) or (u.ndim == 2 and u.shape[1] == nt)):
                raise ValueError(f"input element {i} has inconsistent shape {u.shape}")
            parts.append(np.atleast_2d(u))
        U = np.vstack(parts) if parts else np.zeros((0, nt))
    else:
        U = np.asarray(inputs, dtype=float)
        if U.ndim == 0:
            U = np.full((ninputs, nt), float(U))
    if ninputs == 1 and U.shape == (nt,):
        U = U.reshape(1, nt)
    if U.shape != (ninputs, nt):
        raise ValueError(
            f"inputs must have shape ({ninputs}, {nt}) for {ninputs} inputs and {nt} time "
            f"points, got {U.shape}")
    if not np.all(np.isfinite(U)):
        raise ValueError("inputs contain non-finite values")
    return U


def _initial_state(X0, nstates: int) -> np.ndarray:
    """Initial state, flattened and zero-padded as python-control does."""
    if isinstance(X0, (tuple, list)):
        x0 = np.concatenate([np.asarray(v, dtype=float).reshape(-1) for v in X0] or [[]])
    elif np.isscalar(X0):
        x0 = np.full(nstates, float(X0))
    else:
        x0 = np.asarray(X0, dtype=float).reshape(-1)
    if x0.size > nstates:
        raise ValueError(f"X0 has {x0.size} entries, the system has {nstates} states")
    if x0.size < nstates:
        x0 = np.concatenate([x0, np.zeros(nstates - x0.size)])
    if not np.all(np.isfinite(x0)):
        raise ValueError(f"X0 contains non-finite values: {x0}")
    return x0


def _interpolator(T: np.ndarray, U: np.ndarray) -> Callable[[float], np.ndarray]:
    """Linear interpolation of the inputs, the same formula as python-control's."""
    if U.shape[0] == 0:
        empty = np.zeros(0)
        return lambda t: empty
    if (U == U[:, :1]).all():
        constant = U[:, 0].copy()
        return lambda t: constant
    rows = [np.ascontiguousarray(U[:, k]) for k in range(U.shape[1])]
    times = T.tolist()
    last = len(times) - 1

    def ufun(t):
        idx = min(max(bisect.bisect_left(times, t), 1), last)
        a = (t - times[idx - 1]) / (times[idx] - times[idx - 1])
        return rows[idx - 1] * (1.0 - a) + rows[idx] * a
    return ufun


def simulate(sys, timepts, inputs=0.0, X0=0.0, params: Mapping | None = None, *,
             solve_ivp_kwargs: Mapping | None = None, ignore_errors: bool = False,
             return_states: bool = False, squeeze: bool | None = None,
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
        Initial state; a list is flattened and zero-padded (default 0).
    params : dict, optional
        Parameter values for the blocks.
    solve_ivp_kwargs : dict, optional
        Keywords for :func:`scipy.integrate.solve_ivp` (as in python-control).
    ignore_errors : bool, optional
        If True, a solver failure is reported through ``response.success`` and
        ``response.message`` instead of raising.
    return_states, squeeze : optional
        As in :func:`control.input_output_response` (``return_x`` is accepted too).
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
        On malformed time points, inputs or initial state, or a discrete-time system whose
        sampling time differs from the spacing of ``timepts``.
    RuntimeError
        If the solver fails and ``ignore_errors`` is False.

    Examples
    --------
    >>> import control, numpy as np
    >>> from analysis import simulate
    >>> plant = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u", outputs="y")
    >>> sat = control.nlsys(None, lambda t, x, u, p: np.clip(u, -1, 1), inputs="e",
    ...                     outputs="u", name="sat")
    >>> err = control.summing_junction(["r", "-y"], "e")
    >>> loop = control.interconnect([plant, sat, err], inplist="r", outlist="y")
    >>> T = np.linspace(0, 5, 51)
    >>> fast = simulate(loop, T, 2.0, rtol=1e-9, atol=1e-12)
    >>> ref = control.input_output_response(loop, T, 2.0,
    ...                                     solve_ivp_kwargs=dict(rtol=1e-9, atol=1e-12))
    >>> bool(np.allclose(fast.outputs, ref.outputs, rtol=1e-6, atol=1e-9))
    True
    """
    T = np.asarray(timepts, dtype=float).reshape(-1)
    if T.size < 2 or not np.all(np.isfinite(T)) or np.any(np.diff(T) <= 0):
        raise ValueError(f"timepts must be at least two increasing finite values, got {T}")
    options = dict(solve_ivp_kwargs or {})
    if "solve_ivp_method" in kwargs:
        options["method"] = kwargs.pop("solve_ivp_method")
    if "evaluation_times" in kwargs:                      # python-control's name for t_eval
        options["t_eval"] = kwargs.pop("evaluation_times")
    return_states = bool(kwargs.pop("return_x", return_states))
    options.update(kwargs)
    options.setdefault("method", "RK45")
    t_eval = options.pop("t_eval", T)
    options.pop("vectorized", None)

    if isinstance(sys, CompiledSystem):
        if params is not None:
            raise ValueError(
                "params of a CompiledSystem are bound by compile_system(sys, params); got "
                f"params={params!r} as well")
        fast = sys
    else:
        fast = compile_system(sys, params)
    model = fast.sys
    U = _input_array(inputs, T, fast.ninputs)
    x0 = _initial_state(X0, fast.nstates)
    ufun = _interpolator(T, U)

    success, message = True, None
    if fast.nstates == 0:
        times = T if t_eval is None else np.asarray(t_eval, dtype=float)
        states = np.zeros((0, times.size))
    elif control.isctime(model):
        soln = scipy.integrate.solve_ivp(fast.rhs(ufun), (T[0], T[-1]), x0, t_eval=t_eval,
                                         **options)
        if not soln.success:
            message = "solve_ivp failed: " + soln.message
            success = False
            if not ignore_errors:
                raise SimulationDivergedError(message)
        times, states = soln.t, soln.y
    else:
        times = T if t_eval is None else np.asarray(t_eval, dtype=float)
        step = times[1] - times[0]
        if not np.allclose(np.diff(times), step):
            raise ValueError("time points must be equally spaced for a discrete-time system")
        if model.dt is not True and not np.isclose(step, model.dt):
            raise ValueError(
                f"time step {step:g} of timepts differs from the sampling time {model.dt:g}")
        states = np.empty((fast.nstates, times.size))
        outputs = np.empty((fast.noutputs, times.size))
        x = x0
        for k, t in enumerate(times):
            states[:, k] = x
            outputs[:, k], x = fast.step(t, x, ufun(t))
    if times.shape == T.shape and np.array_equal(times, T):
        u_out = U.copy()                       # the interpolation is exact on the grid
    else:
        u_out = np.array([ufun(t) for t in times]).T.reshape(fast.ninputs, times.size)
    if fast.nstates == 0 or control.isctime(model):
        outputs = fast.outputs(times, states, u_out)
    return control.TimeResponseData(
        times, outputs, states, u_out, params=params, issiso=model.issiso(),
        output_labels=model.output_labels, input_labels=model.input_labels,
        state_labels=model.state_labels, sysname=model.name,
        title="Input/output response for " + str(model.name), return_x=return_states,
        squeeze=squeeze, success=success, message=message)
