"""Budgets of a simulation: a step count, a wall-clock limit and a divergence bound.

:func:`budgeted_solver` wraps any :class:`scipy.integrate.OdeSolver` (by name or class) so
that each step first checks the budget and each accepted step checks the state: a run that
exceeds ``max_steps`` solver steps or ``timeout`` seconds, or whose state becomes NaN/inf or
leaves ``max|x_i| <= bound``, ends as a solver failure (``solve_ivp`` returns
``success=False``), with a :class:`Verdict` that names the time and the offending state.  A
single right-hand-side evaluation that never returns cannot be interrupted this way (the
per-sample timeout of :func:`adaptctl.analysis.simulation.monte_carlo` runs samples in processes
that can be ended).
"""

from __future__ import annotations

import numbers
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.integrate
import scipy.optimize

from adaptctl.analysis.errors import InvalidValueError

__all__ = ["DEFAULT_MAX_STEPS", "Verdict", "budgeted_solver", "check_budget"]

#: Default step budget of :func:`adaptctl.analysis.simulate` (solver steps, or samples in discrete
#: time): far above the reference scenarios (an 80 s loop at ``h = 0.02`` takes 4000 steps),
#: yet a run that stalls (an adaptive step shrinking towards zero) ends within minutes.
DEFAULT_MAX_STEPS = 1_000_000

_SOLVERS = {name: getattr(scipy.integrate, name)
            for name in ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")}


@dataclass
class Verdict:
    """Why a budgeted run stopped early (``reason`` is None while it has not).

    Attributes
    ----------
    reason : str or None
        ``"steps"``, ``"timeout"``, ``"non-finite"``, ``"bound"`` or ``"solver"`` (the
        wrapped solver failed, e.g. its step size underflowed).
    time : float or None
        Time of the last accepted step (for ``"non-finite"``/``"bound"``: of the offending
        state).
    signal : str or None
        Name of the offending state, or of the largest one when a budget ran out or the
        solver failed.
    message : str
        The sentence reported by the solver.
    steps : int
        Steps taken.
    """

    reason: str | None = None
    time: float | None = None
    signal: str | None = None
    message: str = ""
    steps: int = 0


def _label(labels: Sequence[str] | None, index: int) -> str:
    return str(labels[index]) if labels is not None and index < len(labels) else f"x[{index}]"


def check_budget(max_steps: int | None, timeout: float | None,
                 bound: float | None) -> None:
    """Refuse a malformed budget: positive integer steps, positive finite seconds and bound.

    Examples
    --------
    >>> check_budget(10, 1.0, None)
    >>> check_budget(0, None, None)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: max_steps must be a positive integer or None, got 0
    """
    if max_steps is not None and (isinstance(max_steps, bool)
                                  or not isinstance(max_steps, numbers.Real)
                                  or not np.isfinite(max_steps) or int(max_steps) != max_steps
                                  or max_steps < 1):
        raise InvalidValueError(f"max_steps must be a positive integer or None, got {max_steps!r}")
    for name, value in (("timeout", timeout), ("divergence_bound", bound)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, numbers.Real)
                                  or not (np.isfinite(value) and value > 0)):
            raise InvalidValueError(
                f"{name} must be a positive finite number or None, got {value!r}")


def _largest(y: np.ndarray, labels) -> tuple[str | None, float]:
    if not y.size:
        return None, 0.0
    k = int(np.argmax(np.where(np.isfinite(y), np.abs(y), np.inf)))
    return _label(labels, k), float(y[k])


def budgeted_solver(method, *, max_steps: int | None = DEFAULT_MAX_STEPS,
                    timeout: float | None = None, bound: float | None = None,
                    labels: Sequence[str] | None = None) -> tuple[type, Verdict]:
    """An :class:`~scipy.integrate.OdeSolver` class that stops at its budget, and its verdict.

    Parameters
    ----------
    method : str or OdeSolver subclass
        The solver to wrap (``"RK45"``, ..., or a class such as
        :class:`adaptctl.analysis.simulation.FixedStepRK4`).
    max_steps : int, optional
        Most solver steps (accepted or rejected); None for no limit.
    timeout : float, optional
        Most wall-clock seconds, measured from the solver's creation; None for no limit.
    bound : float, optional
        Largest admissible ``max|x_i|`` of an accepted step; None checks only for NaN/inf.
    labels : sequence of str, optional
        State names for the verdict (default ``x[i]``).

    Returns
    -------
    solver : type
        Pass as ``method=`` to :func:`scipy.integrate.solve_ivp`.
    verdict : Verdict
        Filled in when the run stops early.

    Examples
    --------
    >>> from scipy.integrate import solve_ivp
    >>> solver, verdict = budgeted_solver("RK45", max_steps=5)
    >>> sol = solve_ivp(lambda t, y: -y, (0.0, 100.0), [1.0], method=solver)
    >>> sol.success, verdict.reason, verdict.steps
    (False, 'steps', 6)
    >>> solver, verdict = budgeted_solver("RK45", bound=10.0, labels=["q"])
    >>> sol = solve_ivp(lambda t, y: y, (0.0, 100.0), [1.0], method=solver)
    >>> verdict.reason, verdict.signal, round(verdict.time, 3)   # e^t = 10 at t = ln 10
    ('bound', 'q', 2.303)
    """
    base = _SOLVERS.get(method, method) if isinstance(method, str) else method
    if not (isinstance(base, type) and issubclass(base, scipy.integrate.OdeSolver)):
        raise InvalidValueError(
            f"method must be one of {sorted(_SOLVERS)} or an OdeSolver subclass, got {method!r}")
    check_budget(max_steps, timeout, bound)
    verdict = Verdict()

    class Budgeted(base):
        def __init__(self, *args, **kwargs):
            self._deadline = None if timeout is None else time.monotonic() + timeout
            super().__init__(*args, **kwargs)

        def _stop(self, reason: str, message: str, signal: str | None):
            verdict.reason, verdict.time, verdict.signal = reason, float(self.t), signal
            verdict.message = message
            return False, message

        def _crossing(self, t_old: float) -> float:
            """First time in the step from ``t_old`` at which ``max|x_i|`` reaches the bound."""
            try:
                self.t_old = t_old         # OdeSolver.step sets it only after _step_impl
                dense = self.dense_output()

                def excess(t):
                    return float(np.max(np.abs(dense(t)))) - bound
                if excess(t_old) < 0:
                    return float(scipy.optimize.brentq(excess, t_old, float(self.t),
                                                       xtol=1e-12, rtol=1e-10))
            except (ValueError, RuntimeError, AttributeError, NotImplementedError):
                pass                    # no dense output: the end of the step is reported
            return float(self.t)

        def _step_impl(self):
            verdict.steps += 1
            if max_steps is not None and verdict.steps > max_steps:
                signal, value = _largest(np.asarray(self.y), labels)
                return self._stop("steps", f"step budget of {max_steps} solver steps exhausted "
                                  f"at t = {self.t:g} (largest state {signal} = {value:g})",
                                  signal)
            if self._deadline is not None and time.monotonic() > self._deadline:
                signal, value = _largest(np.asarray(self.y), labels)
                return self._stop("timeout", f"wall-clock budget of {timeout:g} s exhausted "
                                  f"at t = {self.t:g} (largest state {signal} = {value:g})",
                                  signal)
            t_old = float(self.t)
            ok, message = super()._step_impl()
            if not ok:                  # the solver's own failure: name the largest state
                signal, value = _largest(np.asarray(self.y), labels)
                return self._stop("solver", f"{message} (largest state {signal} = "
                                  f"{value:g})", signal)
            y = np.asarray(self.y)
            finite = np.isfinite(y)
            if not finite.all():
                signal = _label(labels, int(np.argmin(finite)))
                return self._stop("non-finite", f"state {signal} became NaN/inf at "
                                  f"t = {self.t:g}", signal)
            if bound is not None and y.size and np.max(np.abs(y)) > bound:
                signal, value = _largest(y, labels)
                crossing = self._crossing(t_old)
                ok, message = self._stop("bound", f"state {signal} left the divergence bound "
                                         f"{bound:g} at t = {crossing:g} (reached {value:g} at "
                                         f"t = {self.t:g})", signal)
                verdict.time = crossing
                return ok, message
            return True, None

    Budgeted.__name__ = Budgeted.__qualname__ = f"Budgeted{base.__name__}"
    return Budgeted, verdict
