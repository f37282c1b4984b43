"""Nonlinear blocks whose state derivative and outputs come from one evaluation.

Many adaptive laws compute their control signal and their parameter update from the same
intermediate quantities (errors, regressors, model terms). Written as two python-control
functions, ``updfcn`` and ``outfcn``, that work is done twice per right-hand side.
:func:`joint_nlsys` builds the block from one function ``law(t, x, u, params) -> (dxdt, y)``:
python-control still sees an ordinary :class:`control.NonlinearIOSystem` (its update and output
functions each take their part of ``law``), while :func:`analysis.compile_system` recognises the
block and evaluates ``law`` once wherever the block's input is final when its output is needed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from control.nlsys import NonlinearIOSystem

__all__ = ["JointIOSystem", "joint_nlsys"]

Law = Callable[[float, np.ndarray, np.ndarray, dict], "tuple[np.ndarray, np.ndarray]"]


class JointIOSystem(NonlinearIOSystem):
    """A :class:`control.NonlinearIOSystem` defined by one joint update/output function.

    Built by :func:`joint_nlsys`. ``law(t, x, u, params)`` returns ``(dxdt, y)`` (the next state
    instead of ``dxdt`` in discrete time); ``updfcn`` and ``outfcn`` are its two parts.

    Attributes
    ----------
    law : callable
        The joint function.
    """

    def __init__(self, law: Law, params: Mapping | None = None, **kwargs: Any) -> None:
        if not callable(law):
            raise ValueError(f"law must be callable, got {type(law).__name__}")
        self.law = law

        def updfcn(t, x, u, params):
            return law(t, x, u, params)[0]

        def outfcn(t, x, u, params):
            return law(t, x, u, params)[1]

        super().__init__(updfcn, outfcn, params=params, **kwargs)


def joint_nlsys(
    law: Law,
    *,
    inputs: int | str | Sequence[str],
    outputs: int | str | Sequence[str],
    states: int | str | Sequence[str],
    name: str | None = None,
    params: Mapping | None = None,
    dt: float | bool | None = 0,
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

    Returns
    -------
    JointIOSystem
        An ordinary ``NonlinearIOSystem`` for python-control; :func:`analysis.compile_system`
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
    return JointIOSystem(law, params=params, inputs=inputs, outputs=outputs, states=states,
                         name=name, dt=dt)
