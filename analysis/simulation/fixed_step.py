"""Fixed-step Runge-Kutta solver for closed loops with discontinuous adaptive inverses.

An adaptive dead-zone inverse switches its output when ``u_d`` changes sign, and with estimates
away from the true values the loop can slide along ``u_d = 0`` (a Filippov sliding mode: the
inverse acts like a relay).  Adaptive step-size solvers then shrink the step towards zero and a
simulation of a minute can take hours.  A fixed-step method integrates through the switching
with a chattering of the order of the step, like a sampled-data implementation would.

:class:`FixedStepRK4` is a :class:`scipy.integrate.OdeSolver`: :func:`adaptctl.analysis.simulate`
selects it with ``step=h``, and ``control.input_output_response`` takes it as
``solve_ivp_kwargs={"method": FixedStepRK4, "step": h}`` (:func:`rk4_options`).
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from scipy.integrate import DenseOutput, OdeSolver

from adaptctl.analysis.errors import InvalidValueError

__all__ = ["FixedStepRK4", "rk4_options"]


class _LinearDense(DenseOutput):
    def __init__(self, t_old, t, y_old, y):
        super().__init__(t_old, t)
        self.y_old = y_old
        self.dy = y - y_old
        self.h = t - t_old

    def _call_impl(self, t):
        s = (np.asarray(t) - self.t_old) / self.h
        if np.ndim(s) == 0:
            return self.y_old + s * self.dy
        return self.y_old[:, None] + s[None, :] * self.dy[:, None]


class FixedStepRK4(OdeSolver):
    """Classical 4th-order Runge-Kutta with a constant step (last step shortened to ``t_bound``).

    Parameters
    ----------
    fun, t0, y0, t_bound, vectorized
        As for every :class:`scipy.integrate.OdeSolver`.
    step : float
        Step size (> 0).
    **extraneous
        Tolerance keywords (``rtol``, ``atol``, ...) are accepted and ignored.

    Examples
    --------
    >>> from scipy.integrate import solve_ivp
    >>> sol = solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=FixedStepRK4, step=0.01)
    >>> bool(abs(sol.y[0, -1] - np.exp(-1)) < 1e-9)
    True
    """

    def __init__(self, fun, t0, y0, t_bound, vectorized=False, step: float = 0.01,
                 **extraneous):
        super().__init__(fun, t0, y0, t_bound, vectorized, support_complex=False)
        if not np.isfinite(step) or step <= 0:
            raise ValueError(f"step must be a positive finite number, got {step}")
        self.h_abs = float(step)
        self.f = self.fun(self.t, self.y)
        self._t_old = None
        self._y_old = None

    def _step_impl(self):
        t, y, f = self.t, self.y, self.f
        h = min(self.h_abs, abs(self.t_bound - t)) * self.direction
        k2 = self.fun(t + h / 2, y + h / 2 * f)
        k3 = self.fun(t + h / 2, y + h / 2 * k2)
        k4 = self.fun(t + h, y + h * k3)
        y_new = y + h / 6 * (f + 2 * k2 + 2 * k3 + k4)
        if not np.all(np.isfinite(y_new)):
            return False, f"state became NaN/inf at t = {t + h}"
        self._t_old, self._y_old = t, y
        self.t = t + h
        self.y = y_new
        self.f = self.fun(self.t, y_new)
        return True, None

    def _dense_output_impl(self):
        return _LinearDense(self._t_old, self.t, self._y_old, self.y)


def rk4_options(step: float) -> dict:
    """``solve_ivp_kwargs`` selecting :class:`FixedStepRK4` with step ``step``.

    Examples
    --------
    >>> rk4_options(0.02)["step"]
    0.02
    """
    if isinstance(step, bool) or not isinstance(step, numbers.Real) or not (
            math.isfinite(step) and step > 0):
        raise InvalidValueError(f"step must be a positive finite number, got {step!r}")
    return {"method": FixedStepRK4, "step": float(step)}
