"""Block types of the library: systems with memory and laws, and joint update/output blocks.

:class:`AdaptiveIOSystem` is a :class:`control.NonlinearIOSystem` that also carries its initial
state ``x0`` and the ``law`` object that defines it (an adaptive law with its estimates, filters
and Lyapunov function, an actuator model, an estimator). Every block with memory that the library
builds is one, and :func:`initial_state` gathers the initial state of any interconnection from its
parts, so :func:`adaptctl.analysis.simulate` starts a closed loop where its designer meant it to
start.

Many adaptive laws compute their control signal and their parameter update from the same
intermediate quantities (errors, regressors, model terms). Written as two python-control
functions, ``updfcn`` and ``outfcn``, that work is done twice per right-hand side.
:func:`joint_nlsys` builds the block from one function ``law(t, x, u, params) -> (dxdt, y)``:
python-control still sees an ordinary :class:`control.NonlinearIOSystem` (its update and output
functions each take their part of ``law``), while :func:`adaptctl.analysis.compile_system`
recognises the block and evaluates ``law`` once wherever the block's input is final when its output
is needed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import control
import numpy as np
from control.nlsys import InterconnectedSystem, NonlinearIOSystem

from adaptctl.analysis.errors import InvalidValueError

__all__ = ["AdaptiveIOSystem", "JointIOSystem", "initial_state", "joint_nlsys", "start_state"]

Law = Callable[[float, np.ndarray, np.ndarray, dict], "tuple[np.ndarray, np.ndarray]"]


class AdaptiveIOSystem(NonlinearIOSystem):
    """A :class:`control.NonlinearIOSystem` with memory: initial state and defining law.

    Parameters
    ----------
    updfcn, outfcn : callable
        Update and output functions ``f(t, x, u, params)``, as for :func:`control.nlsys`.
    x0 : array_like, optional
        Initial state, one entry per state (default zeros).
    law : object, optional
        What defines the block (an adaptive law, an actuator model, an estimator); the library's
        laws expose their formulas, layouts and Lyapunov functions through it.
    **kwargs
        ``inputs``, ``outputs``, ``states``, ``name``, ``params``, ``dt``, as for
        :class:`control.NonlinearIOSystem`.

    Attributes
    ----------
    x0 : ndarray
        Initial state (read by :func:`initial_state` and :func:`adaptctl.analysis.simulate`).
    law : object or None
        The law object.

    Raises
    ------
    ValueError
        If ``x0`` does not have one finite entry per state.

    Examples
    --------
    An integrator that starts at 1:

    >>> block = AdaptiveIOSystem(lambda t, x, u, p: u, None, x0=[1.0], inputs="u",
    ...                          states="k", outputs="k")
    >>> block.x0, block.law is None
    (array([1.]), True)
    """

    def __init__(self, updfcn: Callable | None, outfcn: Callable | None, *,
                 x0: Any = None, law: Any = None, **kwargs: Any) -> None:
        super().__init__(updfcn, outfcn, **kwargs)
        x0 = np.zeros(self.nstates) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
        if x0.shape != (self.nstates,) or not np.all(np.isfinite(x0)):
            raise ValueError(
                f"x0 of {self.name!r} must hold {self.nstates} finite values, got {x0.tolist()}")
        self.x0 = x0
        self.law = law


def initial_state(sys: Any) -> np.ndarray:
    """Initial state of a system from its parts: ``x0`` of every :class:`AdaptiveIOSystem`.

    Parameters
    ----------
    sys : InputOutputSystem
        A block or an interconnection (nested to any depth).

    Returns
    -------
    ndarray
        The initial state in the system's state order; zeros for parts without memory of their
        own (linear blocks, plain python-control systems).

    Examples
    --------
    >>> import control
    >>> k = AdaptiveIOSystem(lambda t, x, u, p: -u, lambda t, x, u, p: x * u, x0=[2.0],
    ...                      inputs="e", outputs="u", states="k", name="gain")
    >>> plant = control.ss(-1, 1, 1, 0, inputs="u", outputs="y", name="plant")
    >>> loop = control.interconnect([plant, k], inplist="e", outlist="y")
    >>> initial_state(loop)
    array([0., 2.])
    """
    if not isinstance(sys, control.InputOutputSystem):
        raise InvalidValueError(
            f"sys must be a python-control input/output system, got {type(sys).__name__}")
    if isinstance(sys, InterconnectedSystem) and hasattr(sys, "syslist"):
        parts = [initial_state(sub) for sub in sys.syslist]
        return np.concatenate(parts) if parts else np.zeros(0)
    if isinstance(sys, AdaptiveIOSystem):
        return sys.x0.copy()
    return np.zeros(sys.nstates)


def start_state(sys: Any, X0: Any = None) -> Any:
    """The initial state a simulation of ``sys`` starts from: ``X0``, or by default (``None``)
    the designed one, :func:`initial_state`.

    The one default of :func:`adaptctl.analysis.simulate`, :func:`adaptctl.analysis.monte_carlo`
    and :func:`adaptctl.analysis.simulation.batch.simulate_batch`, so that the three start an
    adaptive loop from the same state (python-control's own default, zeros, would start the
    estimates at 0 instead of their designed initial values).

    Examples
    --------
    >>> k = AdaptiveIOSystem(lambda t, x, u, p: -u, None, x0=[2.0], inputs="e", states="k",
    ...                      outputs="k")
    >>> start_state(k), start_state(k, [0.5])
    (array([2.]), [0.5])
    """
    return initial_state(sys) if X0 is None else X0


class JointIOSystem(AdaptiveIOSystem):
    """An :class:`AdaptiveIOSystem` defined by one joint update/output function.

    Built by :func:`joint_nlsys`. ``law(t, x, u, params)`` returns ``(dxdt, y)`` (the next state
    instead of ``dxdt`` in discrete time); ``updfcn`` and ``outfcn`` are its two parts.

    Attributes
    ----------
    law : callable
        The joint function.
    x0 : ndarray
        Initial state.
    """

    def __init__(self, law: Law, params: Mapping | None = None, x0: Any = None,
                 **kwargs: Any) -> None:
        if not callable(law):
            raise ValueError(f"law must be callable, got {type(law).__name__}")

        def updfcn(t, x, u, params):
            return law(t, x, u, params)[0]

        def outfcn(t, x, u, params):
            return law(t, x, u, params)[1]

        super().__init__(updfcn, outfcn, x0=x0, law=law, params=params, **kwargs)


def joint_nlsys(
    law: Law,
    *,
    inputs: int | str | Sequence[str],
    outputs: int | str | Sequence[str],
    states: int | str | Sequence[str],
    name: str | None = None,
    params: Mapping | None = None,
    dt: float | bool | None = 0,
    x0: Any = None,
) -> JointIOSystem:
    """Nonlinear I/O system from one function returning the state derivative and the outputs.

    Parameters
    ----------
    law : callable
        ``law(t, x, u, params) -> (dxdt, y)``, pure in its arguments; in discrete time the
        first element is the next state.
    inputs, outputs, states : int, str or list of str
        Signal names (or counts), as for :func:`control.nlsys`.
    name : str, optional
        System name.
    params : dict, optional
        Default parameter values passed to ``law``.
    dt : float, True or None, optional
        Time base (0, continuous, by default).
    x0 : array_like, optional
        Initial state (default zeros).

    Returns
    -------
    JointIOSystem
        An ordinary ``NonlinearIOSystem`` for python-control;
        :func:`adaptctl.analysis.compile_system`
        evaluates ``law`` once per right-hand side where it can.

    Raises
    ------
    ValueError
        If ``law`` is not callable.

    Examples
    --------
    A first-order adaptive gain: output ``y = k u``, update ``k' = -g u y``.

    >>> import numpy as np
    >>> def law(t, x, u, params):
    ...     y = x[0] * u
    ...     return -params["g"] * u * y, y
    >>> block = joint_nlsys(law, inputs="u", outputs="y", states="k", params={"g": 2.0})
    >>> block.output(0.0, [3.0], [0.5]), block.dynamics(0.0, [3.0], [0.5])
    (array([1.5]), array([-1.5]))
    """
    return JointIOSystem(law, params=params, x0=x0, inputs=inputs, outputs=outputs,
                         states=states, name=name, dt=dt)
