"""Simulating the five-bar robot up to a singular pose: a terminal event instead of a stall.

Where links 3 and 4 align (``sin(q1 + q3 - q2 - q4) = 0``, Abareghi (2015), Section 4.2) the
velocity map ``W = [I; -Phi_p^-1 Phi_a]`` and the reduced inertia ``M_r = W^T M W`` blow up; a
solver that approaches such a pose shrinks its steps without end.  :func:`singularity_measure`
is a continuous measure of the distance to it (the sine of the angle between links 3 and 4 while
the loop closes, negative where it cannot), :func:`singularity_event` a terminal
:func:`scipy.integrate.solve_ivp` event on that measure, and :func:`simulate_five_bar` runs
:func:`adaptctl.analysis.simulation.simulate` with the event and raises
:class:`~adaptctl.analysis.errors.SingularConfigurationError` with the time and the pose when it
fires.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.analysis.simulation import check_response, simulate
from adaptctl.plants.five_bar.kinematics import SINGULAR_TOL
from adaptctl.plants.five_bar.parameters import FiveBarParameters, _branch, _params

__all__ = ["SINGULARITY_EVENT_TOL", "singularity_measure", "singularity_event",
           "simulate_five_bar"]

#: A simulation stops when the singularity measure falls below this value: links 3 and 4 within
#: about 0.6 degrees of alignment, where the passive velocities are ~100 times the active ones
#: (at the thesis's poses the measure is 0.82).
SINGULARITY_EVENT_TOL = 1e-2
#: On the numba engine a run is first made without the event, by the compiled integrators; it
#: stands if the measure stays above ``EVENT_MARGIN * tol`` at every time point (the event
#: could not have fired between them), else the run is repeated with the event.
EVENT_MARGIN = 5.0


def singularity_measure(qa: ArrayLike, params: FiveBarParameters | None = None) -> float:
    """Signed distance to a singular pose: ``|sin(q1 + q3 - q2 - q4)|`` where the loop closes.

    With the elbows ``A``, ``B`` a distance ``r`` apart, the half chord ``h`` of the two circles of
    radii ``l3``, ``l4`` gives ``|sin(q1 + q3 - q2 - q4)| = h r / (l3 l4)`` (both working modes);
    where the loop cannot close (``h^2 < 0``) the value is ``-sqrt(-h^2) r / (l3 l4)``, so the
    measure is continuous and crosses zero at the boundary of the workspace.

    Examples
    --------
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
    >>> round(singularity_measure(Q0_THESIS[:2]), 4)
    0.818
    """
    q1, q2 = (float(v) for v in np.asarray(qa, dtype=float).reshape(-1)[:2])
    return _measure(q1, q2, _params(params))


def _measure(q1: float, q2: float, p: FiveBarParameters) -> float:
    l1, l2, l3, l4 = p.l
    ex = p.d + l2 * math.cos(q2) - l1 * math.cos(q1)
    ey = l2 * math.sin(q2) - l1 * math.sin(q1)
    dist = math.hypot(ex, ey)
    if dist == 0.0:
        return 0.0
    a = (l3**2 - l4**2 + dist**2) / (2.0 * dist)
    h2 = l3**2 - a**2
    return math.copysign(math.sqrt(abs(h2)), h2) * dist / (l3 * l4)


def singularity_event(
    states: Sequence[int] = (0, 1),
    params: FiveBarParameters | None = None,
    tol: float = SINGULARITY_EVENT_TOL,
) -> Any:
    """Terminal ``solve_ivp`` event: ``singularity_measure(x[states]) - tol`` crossing zero.

    The returned callable remembers the last point it was evaluated at (``.last``, the event's
    root once it has fired).

    Parameters
    ----------
    states : pair of int
        Positions of ``q1``, ``q2`` in the simulated state vector.
    params : FiveBarParameters, optional
    tol : float
        Threshold in ``(SINGULAR_TOL, 1)``.

    Examples
    --------
    >>> event = singularity_event()
    >>> event.terminal, event.direction, event(0.0, [0.0, 0.0, 0.0, 0.0]) > 0
    (True, -1, True)
    """
    p = _params(params)
    i, j = (int(k) for k in states)
    tol = float(tol)
    if not SINGULAR_TOL < tol < 1.0:
        raise ValueError(f"tol must lie in ({SINGULAR_TOL:g}, 1), got {tol}")

    def event(t, x):
        event.last = (float(t), float(x[i]), float(x[j]))
        return _measure(float(x[i]), float(x[j]), p) - tol

    event.terminal = True
    event.direction = -1
    event.last = None
    event.tol = tol
    event.states = (i, j)
    return event


def _state_positions(sys: control.InputOutputSystem, states: Sequence[int | str] | None):
    labels = list(getattr(sys, "sys", sys).state_labels)     # a CompiledSystem: its system
    if states is None:
        found = []
        for name in ("q1", "q2"):
            hits = [k for k, lab in enumerate(labels)
                    if lab == name or lab.endswith(f"_{name}") or lab.endswith(f".{name}")]
            if len(hits) != 1:
                raise ValueError(f"cannot locate the state {name!r} of the robot among "
                                 f"{labels}; pass states=(index of q1, index of q2)")
            found.append(hits[0])
        return tuple(found)
    out = []
    for s in states:
        out.append(labels.index(s) if isinstance(s, str) else int(s))
    if len(out) != 2:
        raise ValueError(f"states must name q1 and q2, got {states!r}")
    return tuple(out)


def simulate_five_bar(
    sys: control.InputOutputSystem,
    timepts: ArrayLike,
    inputs: Any = 0.0,
    X0: ArrayLike | None = None,
    *,
    states: Sequence[int | str] | None = None,
    params: FiveBarParameters | None = None,
    branch: int = 1,
    tol: float = SINGULARITY_EVENT_TOL,
    **kwargs: Any,
) -> control.TimeResponseData:
    """:func:`adaptctl.analysis.simulation.simulate` of a system containing the five-bar robot,
    stopped at a singular pose.

    Parameters
    ----------
    sys : control.InputOutputSystem or CompiledSystem
        The robot (:func:`~adaptctl.plants.five_bar.five_bar_robot`), a loop containing it or a
        fused closed loop, or its :func:`~adaptctl.analysis.compile_system`; its states must include
        ``q1`` and ``q2``.  On the numba engine the run is made by the compiled integrators without
        the event first, and repeated with it only if the measure came within
        ``EVENT_MARGIN * tol`` (or the run failed).
    timepts, inputs, X0, **kwargs
        As for :func:`adaptctl.analysis.simulation.simulate` (``events`` must not be given).
    states : pair of int or str, optional
        Positions or labels of ``q1``, ``q2`` (default: the states labelled ``q1``, ``q2``, or
        ``<name>_q1``, ``<name>_q2`` in an interconnection).
    params : FiveBarParameters, optional
        Link parameters of the simulated robot.
    branch : {1, -1}
        Working mode (the measure is the same for both).
    tol : float
        Event threshold on :func:`singularity_measure`.

    Returns
    -------
    control.TimeResponseData

    Raises
    ------
    SingularConfigurationError
        When the motion reaches ``singularity_measure < tol`` (or a pose the model refuses),
        naming the time and the active angles.

    Examples
    --------
    >>> from adaptctl.plants.five_bar.system import five_bar_robot
    >>> robot = five_bar_robot()     # no torque: the arms fall into a singular pose
    >>> simulate_five_bar(robot, [0.0, 2.0], 0.0, [0.0, 0.0, 0.0, 0.0])
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.SingularConfigurationError: the five-bar robot ... t = 0.25... s: q1,
    q2 = ...
    """
    _branch(branch)
    if "events" in kwargs or "events" in (kwargs.get("solve_ivp_kwargs") or {}):
        raise ValueError("simulate_five_bar sets its own terminal event; do not pass events")
    event = singularity_event(_state_positions(sys, states), params, tol)
    T = np.asarray(timepts, dtype=float).reshape(-1)
    options = dict(kwargs.pop("solve_ivp_kwargs", None) or {})
    options["events"] = [event]

    if hasattr(sys, "integrate"):       # the numba engine: its compiled integrators, no event
        resp = _compiled_run(sys, T, inputs, X0, options, kwargs, event, params)
        if resp is not None:
            return resp

    def singular(what: str, detail: str) -> SingularConfigurationError:
        t, q1, q2 = event.last if event.last is not None else (float(T[0]), math.nan, math.nan)
        return SingularConfigurationError(
            f"the five-bar robot {what} t = {t:.6g} s: q1, q2 = {math.degrees(q1):.4f}, "
            f"{math.degrees(q2):.4f} deg ({detail})")

    try:
        resp = simulate(sys, T, inputs, X0, solve_ivp_kwargs=options, **kwargs)
    except SingularConfigurationError as exc:   # a trial step beyond the workspace
        raise singular("left the regular workspace after",
                       f"the last accepted pose; a solver stage then reached a pose the model "
                       f"refuses: {exc}") from exc
    if resp.time.size and resp.time[-1] < T[-1] - 1e-12 * max(1.0, abs(T[-1])):
        raise singular("reached a singular pose at",
                       f"|sin(q1+q3-q2-q4)| = {event.tol:g}: links 3 and 4 aligned")
    return resp



def _compiled_run(fast, T, inputs, X0, options, kwargs, event, params):
    """The response of the compiled integrators without the event, or None (see
    ``EVENT_MARGIN``: the measure came close to ``tol``, or the run failed)."""
    plain = {k: v for k, v in options.items() if k != "events"}
    try:
        resp = simulate(fast, T, inputs, X0, solve_ivp_kwargs=plain,
                        **dict(kwargs, ignore_errors=True))
    except SingularConfigurationError:
        return None
    if not resp.success or resp.time.size != T.size:
        return None
    i, j = event.states
    x = np.asarray(resp.states)
    p = _params(params)
    if min(_measure(float(a), float(b), p) for a, b in zip(x[i], x[j], strict=True)) \
            < EVENT_MARGIN * event.tol:
        return None
    if not kwargs.get("ignore_errors"):
        check_response(resp, getattr(fast.sys, "name", "?"), float(T[-1]),
                       kwargs.get("divergence_bound"))
    return resp
