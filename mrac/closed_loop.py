"""Closed-loop assembly of the MRAC designs with actuator nonlinearities and their inverses.

:func:`closed_loop` interconnects (by signal names, with ``control.interconnect``)

``r -> reference model -> y_m``;  ``controller(e, x, r, omegaN, aN) -> ud, thetaN``;
``inverse(ud, thetaN) -> v, omegaN, aN``;  ``nonlinearity(v) -> u``;  ``plant(u + w) -> y, x``;
``e = y - y_m`` (or ``ex = x - x_m`` for state tracking),

into one ``InterconnectedSystem`` whose external inputs are ``r[i]`` and the input disturbance
``w[i]``, and whose outputs are ``y``, ``y_m``, ``e`` (or ``ex``), ``v``, ``u``, ``ud``, the
estimates ``thetaN`` and the estimation errors ``eps``.  Missing blocks are replaced by
identities (``v = ud`` without an inverse, ``u = v`` without a nonlinearity), so the same helper
builds every design of Tao & Burkholder (2011), Section III.  :func:`simulate_loop` runs it with
:func:`adaptctl.analysis.simulate`, which refuses diverged results.
"""

from __future__ import annotations

import control
import numpy as np

from adaptctl.analysis.errors import InvalidValueError, NonMinimumPhaseError, ShapeError
from adaptctl.analysis.signals import common_timebase, vector_names
from adaptctl.analysis.simulation import simulate
from adaptctl.analysis.simulation.budget import DEFAULT_MAX_STEPS
from adaptctl.analysis.validation import checked_array, checked_statespace

__all__ = ["closed_loop", "simulate_loop", "labelled_plant"]


def labelled_plant(plant: control.StateSpace, name: str = "plant",
                   disturbance: bool = True) -> control.StateSpace:
    """The plant with inputs ``u[i]`` (+ ``w[i]``), outputs ``y[i]`` then ``x[j]``.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> P = labelled_plant(aircraft_lateral())
    >>> P.input_labels, P.output_labels[:3]
    (['u[0]', 'u[1]', 'w[0]', 'w[1]'], ['y[0]', 'y[1]', 'x[0]'])
    """
    A, B, C = (np.asarray(m, dtype=float) for m in (plant.A, plant.B, plant.C))
    n, M = B.shape
    if np.any(np.asarray(plant.D) != 0):
        raise ValueError("the plant must be strictly proper (D = 0)")
    Bx = np.hstack([B, B]) if disturbance else B
    Cx = np.vstack([C, np.eye(n)])
    inputs = vector_names("u", M) + (vector_names("w", M) if disturbance else [])
    return control.ss(A, Bx, Cx, np.zeros((Cx.shape[0], Bx.shape[1])), dt=plant.dt, name=name,
                      inputs=inputs,
                      outputs=vector_names("y", C.shape[0]) + vector_names("x", n),
                      states=list(plant.state_labels))


def _identity(M: int, inp: str, out: str, dt, name: str) -> control.StateSpace:
    return control.ss([], [], [], np.eye(M), dt=dt, name=name,
                      inputs=vector_names(inp, M), outputs=vector_names(out, M))


def closed_loop(
    plant: control.StateSpace,
    controller: control.InputOutputSystem,
    reference_model: control.StateSpace,
    *,
    nonlinearity: control.InputOutputSystem | None = None,
    inverse: control.InputOutputSystem | None = None,
    allow_nonminimum_phase: bool = False,
    name: str = "mrac_loop",
) -> control.InterconnectedSystem:
    """Interconnect plant, actuator nonlinearity, (adaptive) inverse, controller and reference.

    Parameters
    ----------
    plant : control.StateSpace
        Square plant ``D[x] = A x + B u``, ``y = C x`` (continuous or discrete).
    controller : control.InputOutputSystem
        A design of :mod:`adaptctl.mrac` (inputs among ``e``/``ex``, ``x``, ``r``, ``omegaN``,
        ``aN``; outputs ``ud`` (+ ``thetaN``, ``eps``)), or any system with those names.
    reference_model : control.StateSpace
        Inputs ``r[i]``; outputs ``y_m[i]`` (output tracking) or ``x_m[j]`` and ``y_m[i]``
        (state tracking).
    nonlinearity : control.InputOutputSystem, optional
        Actuator ``v -> u`` (e.g. ``adaptctl.blocks.deadzone``); default ``u = v``.
    inverse : control.InputOutputSystem, optional
        ``ud -> v`` (fixed inverse) or ``ud, thetaN -> v, omegaN, aN`` (adaptive inverse,
        e.g. ``adaptctl.blocks.adaptive_deadzone_inverse``); default ``v = ud``.
    allow_nonminimum_phase : bool, default False
        Output-tracking controllers (inputs ``e[i]``) cancel the plant zeros; a plant with
        unstable transmission zeros is refused unless this is True.
    name : str

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``r[i]``, ``w[i]``; outputs ``y``, ``y_m``, the error signals, ``v``, ``u``,
        ``ud`` and (when present) ``thetaN``, ``eps``.  Its initial state is
        :func:`adaptctl.analysis.initial_state` of the loop: the parts' ``x0`` (zero where they have
        none).

    Raises
    ------
    ValueError
        Inconsistent dimensions or sampling times, a controller input no block provides, or
        a non-minimum-phase plant under an output-tracking controller.

    Examples
    --------
    >>> import control
    >>> from adaptctl.plants import aircraft_lateral
    >>> from adaptctl.analysis import interactor
    >>> from adaptctl.mrac import output_tracking_gains, nominal_controller
    >>> P = aircraft_lateral()
    >>> K1, K2 = output_tracking_gains(P)
    >>> loop = closed_loop(P, nominal_controller(K1, K2), interactor(P).reference_model())
    >>> loop.input_labels
    ['r[0]', 'r[1]', 'w[0]', 'w[1]']
    """
    plant = checked_statespace(plant, "plant")
    if not isinstance(reference_model, control.StateSpace):
        raise InvalidValueError(f"reference_model must be a control.StateSpace (W_m), got "
                                f"{type(reference_model).__name__}")
    for label, block in (("controller", controller), ("nonlinearity", nonlinearity),
                         ("inverse", inverse)):
        if block is not None and not isinstance(block, control.InputOutputSystem):
            raise InvalidValueError(f"{label} must be a python-control system, got "
                                    f"{type(block).__name__}")
    M = plant.ninputs
    if plant.noutputs != M:
        raise ShapeError(f"plant must be square, got {plant.noutputs} outputs, {M} inputs")
    dt = plant.dt
    for blk in (controller, reference_model, nonlinearity, inverse):
        common_timebase(plant, blk)
    if any(lab.startswith("e[") for lab in controller.input_labels) and not allow_nonminimum_phase:
        from adaptctl.mrac.matching import unstable_zeros

        bad = unstable_zeros(plant)
        if bad.size:
            raise NonMinimumPhaseError(
                f"plant is not minimum phase (transmission zeros {bad.tolist()}): an "
                "output-tracking MRAC loop would cancel them and be internally unstable "
                "(pass allow_nonminimum_phase=True to build it anyway)"
            )
    P = labelled_plant(plant)
    blocks = [P, controller, reference_model]
    nl = nonlinearity if nonlinearity is not None else _identity(M, "v", "u", dt, "actuator")
    inv = inverse if inverse is not None else _identity(M, "ud", "v", dt, "no_inverse")
    blocks += [nl, inv]
    outputs = vector_names("y", M) + vector_names("y_m", M)
    cin = set(controller.input_labels)
    blocks.append(control.summing_junction(inputs=["y", "-y_m"], output="e", dimension=M,
                                          name="tracking_error", dt=dt))
    outputs += vector_names("e", M)
    if any(s.startswith("ex[") for s in cin) or "x_m[0]" in reference_model.output_labels:
        n = plant.nstates
        blocks.append(control.summing_junction(inputs=["x", "-x_m"], output="ex", dimension=n,
                                               name="state_error", dt=dt))
        outputs += vector_names("ex", n)
    provided = set()
    for blk in blocks:
        provided |= set(blk.output_labels)
    missing = sorted(s for s in cin if s not in provided and not s.startswith("r["))
    if missing:
        raise ValueError(f"no block provides the controller inputs {missing}")
    outputs += vector_names("v", M) + vector_names("u", M)
    outputs += vector_names("ud", M)
    outputs += [s for s in controller.output_labels if s.startswith(("thetaN[", "eps[", "ebar["))]
    loop = control.interconnect(
        blocks, inplist=vector_names("r", M) + vector_names("w", M),
        outlist=outputs, outputs=outputs,
        inputs=vector_names("r", M) + vector_names("w", M),
        name=name, dt=dt, check_unused=False,
    )
    return loop


def simulate_loop(
    loop: control.InterconnectedSystem,
    timepts: np.ndarray,
    r: np.ndarray,
    w: np.ndarray | None = None,
    X0: np.ndarray | None = None,
    *,
    step: float | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-8,
    max_steps: int | None = DEFAULT_MAX_STEPS,
    timeout: float | None = None,
    divergence_bound: float | None = None,
    engine: str | None = None,
) -> control.TimeResponseData:
    """Simulate a closed loop of :func:`closed_loop` with :func:`adaptctl.analysis.simulate`.

    The reference ``r`` and the disturbance ``w`` are stacked into the loop's inputs; everything
    else is :func:`adaptctl.analysis.simulate`'s.

    Parameters
    ----------
    loop : control.InterconnectedSystem
    timepts : ndarray
        Output times (for discrete loops: multiples of ``dt``).
    r : ndarray (M, N)
        Reference input on ``timepts``.
    w : ndarray (M, N), optional
        Input disturbance (default zero).
    X0 : ndarray, optional
        Initial state (default :func:`adaptctl.analysis.initial_state` of the loop).
    step : float, optional
        Continuous time: integrate with :class:`adaptctl.analysis.FixedStepRK4` of this step
        (recommended with adaptive dead-zone inverses); default ``RK45`` with ``rtol``,
        ``atol``.
    rtol, atol : float
        Tolerances of the variable-step solver.
    max_steps, timeout, divergence_bound : optional
        The run's step budget, wall-clock budget (s) and divergence bound, passed to
        :func:`adaptctl.analysis.simulate` (same defaults).
    engine : {"compiled", "python", "numba", "auto"}, optional
        :func:`adaptctl.analysis.simulate`'s engine (default ``$ADAPTCTL_ENGINE``, else
        ``"compiled"``).

    Returns
    -------
    control.TimeResponseData

    Raises
    ------
    adaptctl.analysis.errors.SimulationDivergedError
        If the solver fails, the response stops early, any state or output becomes NaN/inf or
        leaves ``divergence_bound``, or a budget is exhausted.

    Examples
    --------
    >>> import numpy as np, control
    >>> sys = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> T = np.linspace(0, 1, 11)
    >>> resp = simulate_loop(sys, T, np.ones((1, 11)), X0=[0.0], w=np.zeros((0, 11)))
    >>> round(float(resp.outputs[-1]), 4)
    0.6321
    """
    t = checked_array(timepts, "timepts", ndim=1)
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise InvalidValueError(f"timepts must be at least two increasing values, got "
                                f"{t.tolist()[:6]}")
    r = np.atleast_2d(checked_array(r, "r", allow_empty=True))
    w = np.zeros_like(r) if w is None else np.atleast_2d(checked_array(w, "w", allow_empty=True))
    return simulate(loop, timepts, np.vstack([r, w]), X0, step=step, rtol=rtol, atol=atol,
                    max_steps=max_steps, timeout=timeout, divergence_bound=divergence_bound,
                    engine=engine)
