"""How :func:`adaptctl.analysis.simulate` runs a
:class:`~adaptctl.analysis.simulation.numba_codegen.NumbaSystem`.

:func:`compiled_run` integrates entirely in compiled code when the solver settings are those of
a compiled integrator (``RK45``, ``Radau`` or :class:`adaptctl.analysis.FixedStepRK4` without
events, a Jacobian or dense output); for any other setting (``BDF``, ``LSODA``, events)
it returns None and :func:`scipy.integrate.solve_ivp` runs on the compiled right-hand side, as
it does after a compiled run that failed (NaN/inf, which a kernel may return where its block's
Python function raises a named error, or a step size underflow: the checked right-hand side
raises that error then, or solve_ivp reports the failure).
:func:`expected_evaluations` is the estimate of the run length that ``engine="auto"`` weighs
against the compile time.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from adaptctl.analysis.simulation.fixed_step import FixedStepRK4

__all__ = ["compiled_run", "expected_evaluations"]

#: solve_ivp keywords the compiled integrators implement.
_RK45_KEYS = {"method", "rtol", "atol", "max_step", "first_step"}
_RK4_KEYS = {"method", "step", "rtol", "atol"}             # tolerances are ignored by RK4


def expected_evaluations(T: np.ndarray, options: Mapping, discrete: bool) -> float:
    """Right-hand-side evaluations a run will roughly need (for ``engine="auto"``).

    Examples
    --------
    >>> expected_evaluations(np.linspace(0, 10, 11), {"method": FixedStepRK4, "step": 0.01},
    ...                      False)
    4000.0
    """
    if discrete:
        return float(T.size)
    span = float(T[-1] - T[0])
    if options.get("method") is FixedStepRK4:
        return 4.0 * span / float(options["step"])
    return 6.0 * max(T.size, 100)


def compiled_run(fast, T: np.ndarray, U: np.ndarray, x0: np.ndarray, options: Mapping,
                 t_eval, discrete: bool):
    """``(times, states, outputs, success, message)`` from a compiled integrator, or None.

    None when the settings need :func:`scipy.integrate.solve_ivp` (see the module docstring)
    and for a discrete-time system, which :func:`adaptctl.analysis.simulate` checks and steps
    through ``fast.integrate("discrete", ...)``.
    """
    times = T if t_eval is None else np.asarray(t_eval, dtype=float).reshape(-1)
    if discrete:
        return None                                      # stepped by simulate itself
    method = options.get("method", "RK45")
    if method is FixedStepRK4 and set(options) <= _RK4_KEYS:
        kind = "rk4"
    elif method in ("RK45", "Radau") and set(options) <= _RK45_KEYS:
        kind = method.lower()
    else:
        return None
    if t_eval is None or times.size == 0 or times[0] < T[0] or times[-1] > T[-1] \
            or np.any(np.diff(times) < 0):
        return None                                      # solve_ivp's own step points
    states, outputs, status, t_stop, k = fast.integrate(kind, T, U, x0, times, options)
    if status != 0:
        # NaN/inf, or the step shrunk away from one: a kernel may signal a named error of its
        # Python function (a singular pose) by NaN; solve_ivp on the checked right-hand side
        # raises that error, or reports the failure as the Python engine does
        return None
    return times[:k], states, outputs, True, None
