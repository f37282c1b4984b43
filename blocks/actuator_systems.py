"""python-control systems for actuator nonlinearities, their fixed and adaptive inverses.

Every factory returns a :class:`control.NonlinearIOSystem` for ``M`` channels (one
nonlinearity per input channel, per-channel parameters given as scalars or length-``M``
sequences), continuous (``dt=0``) or discrete (``dt>0``), with the signal names

* model: inputs ``v[i]``, outputs ``u[i]``;
* fixed inverse: inputs ``ud[i]``, outputs ``v[i]``;
* adaptive inverse: inputs ``ud[i]`` then the estimates ``thetaN[k]``, outputs ``v[i]``, then the
  regressor ``omegaN[k]``, then ``aN[i]``, flattened channel-major (channel ``i``, parameter
  ``j`` at ``k = i*p + j``),

so that ``control.interconnect`` joins them by name with plants and adaptive laws.  The
adaptive inverse realises Tao & Burkholder (2011), eqs. (7)-(9): its outputs satisfy
``ud[i] = thetaN[i]^T omegaN[i] + aN[i]`` exactly, and the control error is eq. (10),
``u - ud = -(thetaN - theta*)^T omegaN + d_N``.  Slope estimates at or below the projection floor
``m_min`` are replaced by ``m_min`` (see the model modules); nothing raises during simulation.

The update and output functions are pure closures over validated parameter arrays.  The
memoryless dead-zone blocks evaluate their few channels on plain floats (the arithmetic of the
vectorised model functions, term by term, without per-call array overhead); the memory
nonlinearities use vectorised numpy.
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np
from numpy.typing import ArrayLike

from analysis.signals import sampling_time, vector_names
from analysis.simulation import AdaptiveIOSystem
from blocks._params import (
    DEFAULT_M_MIN,
    DEFAULT_TAU,
    channel_array,
    check_m_min,
    check_tau,
)
from blocks.backlash_model import N_PARAMS as BL_PARAMS
from blocks.backlash_model import backlash_inverse_regressor, play, validate_backlash
from blocks.deadzone_model import N_PARAMS as DZ_PARAMS
from blocks.deadzone_model import _characteristic_values, _inverse_values, validate_deadzone
from blocks.hysteresis_model import N_PARAMS as HY_PARAMS
from blocks.hysteresis_model import (
    hysteresis_inverse_regressor,
    hysteresis_memory,
    validate_hysteresis,
)

__all__ = [
    "deadzone",
    "deadzone_inverse",
    "adaptive_deadzone_inverse",
    "backlash",
    "backlash_inverse",
    "adaptive_backlash_inverse",
    "hysteresis",
    "hysteresis_inverse",
    "adaptive_hysteresis_inverse",
    "adaptive_signal_names",
    "channel_parameters",
    "stacked_theta",
]

_TINY = float(np.finfo(float).tiny)


def _check_channels(channels: int) -> int:
    if isinstance(channels, bool) or int(channels) != channels or channels < 1:
        raise ValueError(f"channels must be a positive integer, got {channels!r}")
    return int(channels)


def adaptive_signal_names(channels: int, n_params: int) -> dict[str, list[str]]:
    """Signal names of an adaptive inverse with ``channels`` channels and ``n_params`` each.

    Returns a dict with keys ``ud``, ``thetaN``, ``v``, ``omegaN``, ``aN``.

    Examples
    --------
    >>> adaptive_signal_names(2, 3)["thetaN"][3:]
    ['thetaN[3]', 'thetaN[4]', 'thetaN[5]']
    """
    channels = _check_channels(channels)
    k = channels * n_params
    return {
        "ud": vector_names("ud", channels),
        "thetaN": vector_names("thetaN", k),
        "v": vector_names("v", channels),
        "omegaN": vector_names("omegaN", k),
        "aN": vector_names("aN", channels),
    }


def channel_parameters(models: Sequence) -> dict[str, list[float]]:
    """Per-channel keyword parameters of a list of models of one kind (channel ``i`` = models[i]).

    Examples
    --------
    >>> from blocks.deadzone_model import DeadZone
    >>> dzs = [DeadZone(1.0, 1.0, 0.1, -0.1), DeadZone(2.0, 1.5, 0.2, 0.0)]
    >>> sys = deadzone(**channel_parameters(dzs))
    >>> sys.ninputs
    2
    """
    models = list(models)
    if not models:
        raise ValueError("models must contain at least one nonlinearity")
    kinds = {type(mdl) for mdl in models}
    if len(kinds) > 1 or not hasattr(models[0], "params"):
        raise ValueError(f"models must all be DeadZone, Backlash or Hysteresis of one kind, got "
                         f"{sorted(k.__name__ for k in kinds)}")
    return {key: [mdl.params[key] for mdl in models] for key in models[0].params}


def stacked_theta(models: Sequence) -> np.ndarray:
    """True parameters ``theta*`` of all channels, flattened channel-major like ``thetaN``.

    Examples
    --------
    >>> from blocks.backlash_model import Backlash
    >>> stacked_theta([Backlash(1.0, 0.5, -0.5), Backlash(2.0, 0.25, -0.25)])
    array([ 1. ,  0.5, -0.5,  2. ,  0.5, -0.5])
    """
    channel_parameters(models)  # validates
    return np.concatenate([mdl.theta for mdl in models])


def _input_values(u, ninputs: int, name: str) -> list[float]:
    """The input vector of a memoryless block as floats; ``ValueError`` for a wrong length."""
    u = np.asarray(u, dtype=float)
    if u.shape != (ninputs,):
        raise ValueError(f"{name}: input u must have shape ({ninputs},), got {u.shape}")
    return u.tolist()


def _static(outfcn, inputs, outputs, dt, name) -> control.NonlinearIOSystem:
    return control.NonlinearIOSystem(
        None, outfcn, inputs=inputs, outputs=outputs, dt=sampling_time(dt), name=name
    )


def _inverse_signals(channels, n_params, theta=None):
    """Signals of a fixed (``theta`` of shape ``(M, p)``) or adaptive (``theta=None``) inverse.

    Returns ``(inputs, outputs, theta_of_u, out_of)``: the signal names, the parameters in use at
    input vector ``u`` (``theta`` or the estimates ``thetaN``) and ``out_of(v, omega, a)``, the
    output vector (``v``, or ``v``, ``omegaN``, ``aN`` stacked channel-major).
    """
    if theta is not None:
        def theta_of_u(u):
            return theta

        def out_of(v, omega, a):
            return v

        return vector_names("ud", channels), vector_names("v", channels), theta_of_u, out_of

    names = adaptive_signal_names(channels, n_params)
    shape = (channels, n_params)

    def theta_of_u(u):
        return u[channels:].reshape(shape)

    def out_of(v, omega, a):
        return np.concatenate((v, omega.reshape(-1), a))

    return (names["ud"] + names["thetaN"], names["v"] + names["omegaN"] + names["aN"],
            theta_of_u, out_of)


# --------------------------------------------------------------------------------- dead-zone


def deadzone(
    mr: ArrayLike, ml: ArrayLike, br: ArrayLike, bl: ArrayLike, *, dt: float = 0,
    name: str = "deadzone",
) -> control.NonlinearIOSystem:
    """Dead-zone actuator ``u[i] = N_i(v[i])`` (Tao & Burkholder (2011), eq. (5)).

    Parameters
    ----------
    mr, ml, br, bl : float or sequence of float
        Per-channel slopes (``> 0``) and break points (``br >= 0 >= bl``); scalars are shared by
        all channels, the channel count is the common sequence length.
    dt : float, optional
        0 for continuous time (default), a positive sampling time for discrete time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Memoryless system, inputs ``v[i]``, outputs ``u[i]``.

    Raises
    ------
    ValueError
        Invalid parameter (named in the message) or inconsistent lengths.

    Examples
    --------
    >>> sys = deadzone([1.0, 2.0], 1.0, 0.5, -0.5)
    >>> sys.input_labels, sys.output_labels
    (['v[0]', 'v[1]'], ['u[0]', 'u[1]'])
    >>> sys.output(0, [], [1.5, 1.5])
    array([1., 2.])
    """
    mr, ml, br, bl = validate_deadzone(mr, ml, br, bl)
    channels = mr.size
    pars = list(zip(mr.tolist(), ml.tolist(), br.tolist(), bl.tolist(), strict=True))

    def outfcn(t, x, u, params):
        return np.array(_characteristic_values(_input_values(u, channels, name), pars))

    return _static(outfcn, vector_names("v", channels), vector_names("u", channels), dt, name)


def _deadzone_inverse_system(channels, theta, m_min, dt, name) -> control.NonlinearIOSystem:
    """Shared body of the fixed and adaptive dead-zone inverses (see :func:`_inverse_signals`)."""
    inputs, outputs, _, _ = _inverse_signals(channels, DZ_PARAMS, theta)
    ninputs = len(inputs)
    if theta is None:
        def outfcn(t, x, u, params):
            vals = _input_values(u, ninputs, name)
            return np.array(_inverse_values(vals[:channels], vals[channels:], m_min, True))
    else:
        fixed = np.asarray(theta, dtype=float).reshape(-1).tolist()

        def outfcn(t, x, u, params):
            return np.array(_inverse_values(_input_values(u, ninputs, name), fixed, m_min,
                                            False))

    return _static(outfcn, inputs, outputs, dt, name)


def deadzone_inverse(
    mr: ArrayLike, ml: ArrayLike, br: ArrayLike, bl: ArrayLike, *, dt: float = 0,
    name: str = "deadzone_inverse",
) -> control.NonlinearIOSystem:
    """Dead-zone inverse with fixed parameters (Tao & Burkholder (2011), eqs. (7)-(8)).

    ``v = ud/mr + br`` for ``ud > 0``, ``0`` for ``ud = 0``, ``ud/ml + bl`` for ``ud < 0``;
    ``deadzone(p) (deadzone_inverse(p))`` is the identity.

    Parameters
    ----------
    mr, ml, br, bl : float or sequence of float
        The (believed) dead-zone parameters, validated as in :func:`deadzone`.
    dt : float, optional
        0 (continuous, default) or the sampling time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Memoryless system, inputs ``ud[i]``, outputs ``v[i]``.

    Examples
    --------
    >>> inv = deadzone_inverse(2.0, 1.0, 0.5, -0.5)
    >>> float(inv.output(0, [], [1.0])[0])
    1.0
    """
    mr, ml, br, bl = validate_deadzone(mr, ml, br, bl)
    theta = np.stack([mr, mr * br, ml, ml * bl], axis=-1)
    return _deadzone_inverse_system(mr.size, theta, _TINY, dt, name)


def adaptive_deadzone_inverse(
    channels: int = 1, *, m_min: float = DEFAULT_M_MIN, dt: float = 0,
    name: str = "adaptive_deadzone_inverse",
) -> control.NonlinearIOSystem:
    """Adaptive dead-zone inverse driven by estimates ``thetaN`` (eqs. (7)-(9)).

    Per channel ``i`` the estimate is ``thetaN[4i:4i+4] = [m_r, m_r b_r, m_l, m_l b_l]`` (hat);
    the regressor is ``omegaN = [chi_r v, -chi_r, chi_l v, -chi_l]`` with ``chi_r = 1`` iff
    ``ud > 0`` and ``chi_l = 1`` iff ``ud < 0`` (see :mod:`blocks.deadzone_model`).

    Parameters
    ----------
    channels : int, optional
        Number of channels ``M``.
    m_min : float, optional
        Projection floor for the slope estimates (``> 0``): an estimate ``<= m_min`` is used as
        ``m_min`` and the difference appears in ``aN`` so that ``ud = thetaN^T omegaN + aN``.
    dt : float, optional
        0 (continuous, default) or the sampling time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Memoryless system; inputs ``ud[i]``, ``thetaN[k]``; outputs ``v[i]``, ``omegaN[k]``,
        ``aN[i]``.

    Examples
    --------
    >>> inv = adaptive_deadzone_inverse(1)
    >>> inv.output(0, [], [1.0, 2.0, 1.0, 1.0, -0.5])  # v, omegaN[0..3], aN
    array([ 1.,  1., -1.,  0., -0.,  0.])
    """
    return _deadzone_inverse_system(_check_channels(channels), None, check_m_min(m_min), dt, name)


def _nonlinear(updfcn, outfcn, inputs, outputs, states, dt, name, x0) -> AdaptiveIOSystem:
    return AdaptiveIOSystem(updfcn, outfcn, x0=x0, inputs=inputs, outputs=outputs,
                            states=states, dt=dt, name=name)


def _memory_dynamics(memory_fun, dt, tau):
    """Update function from ``memory_fun(x, u) -> new memory`` (exact or relaxation)."""
    if dt == 0:
        def updfcn(t, x, u, params):
            return (memory_fun(x, u) - x) / tau
    else:
        def updfcn(t, x, u, params):
            return memory_fun(x, u)
    return updfcn


# ----------------------------------------------------------------------------------- backlash


def backlash(
    m: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, u0: ArrayLike = 0.0, dt: float = 0,
    tau: float = DEFAULT_TAU, name: str = "backlash",
) -> control.NonlinearIOSystem:
    """Backlash actuator (play operator) ``u[i] = B_i(v[i])`` with a real memory state.

    Discrete time: state ``u_mem[i] = u[k-1]``, ``u[k] = clip(u[k-1], m (v - cr), m (v - cl))``
    (exact).  Continuous time: ``d u_mem/dt = (clip(u_mem, ...) - u_mem)/tau``, output
    ``clip(u_mem, m (v - cr), m (v - cl))`` -- the play operator as ``tau -> 0``
    (see :mod:`blocks.backlash_model`).  The initial state is the output held before ``t = 0``,
    ``u0``; it is stored as the attribute ``sys.x0``.

    Parameters
    ----------
    m, cr, cl : float or sequence of float
        Per-channel slope (``> 0``) and crossings (``cr > cl``).
    u0 : float or sequence of float, optional
        Initial output (memory) per channel, default 0.
    dt : float, optional
        0 for continuous time (default) or the sampling time.
    tau : float, optional
        Relaxation time constant of the continuous-time memory (ignored for ``dt > 0``).
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v[i]``, outputs ``u[i]``, states ``u_mem[i]``.

    Examples
    --------
    >>> sys = backlash(1.0, 0.5, -0.5, dt=1)
    >>> resp = control.input_output_response(sys, np.arange(4), [0.0, 1.0, 0.8, 0.0], X0=0.0)
    >>> np.asarray(resp.outputs)
    array([0. , 0.5, 0.5, 0.5])
    """
    m, cr, cl = validate_backlash(m, cr, cl)
    channels = m.size
    dt = sampling_time(dt)
    tau = check_tau(tau)

    def memory(x, u):
        return play(u, x, m, cr, cl)

    def outfcn(t, x, u, params):
        return play(u, x, m, cr, cl)

    return _nonlinear(
        _memory_dynamics(memory, dt, tau), outfcn, vector_names("v", channels),
        vector_names("u", channels), vector_names("u_mem", channels), dt, name,
        channel_array("u0", u0, channels),
    )


def _backlash_inverse_system(channels, theta, m_min, dt, tau, name, u0):
    """Shared body of the fixed and adaptive backlash inverses (see :func:`_inverse_signals`)."""
    inputs, outputs, theta_of_u, out_of = _inverse_signals(channels, BL_PARAMS, theta)
    dt = sampling_time(dt)
    tau = check_tau(tau)
    u0 = channel_array("u0", u0, channels)
    if dt == 0:
        def outfcn(t, x, u, params):
            return out_of(*backlash_inverse_regressor(u[:channels], x, theta_of_u(u), m_min)[:3])

        def updfcn(t, x, u, params):
            return (u[:channels] - x) / tau

        states = vector_names("ud_mem", channels)
        x0 = u0
    else:
        def outfcn(t, x, u, params):
            res = backlash_inverse_regressor(
                u[:channels], x[:channels], theta_of_u(u), m_min, x[channels:]
            )
            return out_of(*res[:3])

        def updfcn(t, x, u, params):
            ud = u[:channels]
            sigma = np.sign(ud - x[:channels])
            return np.concatenate((ud, np.where(sigma == 0.0, x[channels:], sigma)))

        states = vector_names("ud_mem", channels) + vector_names("side", channels)
        x0 = np.concatenate((u0, np.zeros(channels)))
    return _nonlinear(updfcn, outfcn, inputs, outputs, states, dt, name, x0)


def backlash_inverse(
    m: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, u0: ArrayLike = 0.0, dt: float = 0,
    tau: float = DEFAULT_TAU, name: str = "backlash_inverse",
) -> control.NonlinearIOSystem:
    """Backlash inverse with fixed parameters (Tao & Burkholder (2011), eqs. (7)-(8)).

    ``v = ud/m + cr`` while ``ud`` increases, ``ud/m + cl`` while it decreases, held otherwise
    (the middle of the band before ``ud`` has moved).  States: ``ud_mem[i]`` (the inverse's
    estimate of the actuator output: the previous ``ud`` in discrete time, ``d/dt ud_mem =
    (ud - ud_mem)/tau`` in continuous time) and, in discrete time only, ``side[i]`` in
    ``{-1, 0, 1}`` (the line in use).  Correct initialisation for ``series(inverse, backlash)``:
    ``ud_mem(0)`` equal to the actuator's initial output (and the same ``tau``); ``side(0)`` is
    arbitrary.  ``sys.x0`` holds ``ud_mem(0) = u0``, ``side(0) = 0``.

    Parameters
    ----------
    m, cr, cl : float or sequence of float
        The (believed) backlash parameters, validated as in :func:`backlash`.
    u0 : float or sequence of float, optional
        Initial estimate of the actuator output, default 0 (matching :func:`backlash`).
    dt : float, optional
        0 (continuous, default) or the sampling time.
    tau : float, optional
        Time constant of ``ud_mem`` in continuous time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ud[i]``, outputs ``v[i]``.

    Examples
    --------
    >>> inv = backlash_inverse(1.0, 0.5, -0.5, dt=1)
    >>> ser = control.series(inv, backlash(1.0, 0.5, -0.5, dt=1))
    >>> ud = [0.0, 1.0, 0.8, 0.8, -0.3]
    >>> np.asarray(control.input_output_response(ser, np.arange(5), ud, X0=0.0).outputs)
    array([ 0. ,  1. ,  0.8,  0.8, -0.3])
    """
    m, cr, cl = validate_backlash(m, cr, cl)
    theta = np.stack([m, m * cr, m * cl], axis=-1)
    return _backlash_inverse_system(m.size, theta, _TINY, dt, tau, name, u0)


def adaptive_backlash_inverse(
    channels: int = 1, *, m_min: float = DEFAULT_M_MIN, u0: ArrayLike = 0.0, dt: float = 0,
    tau: float = DEFAULT_TAU, name: str = "adaptive_backlash_inverse",
) -> control.NonlinearIOSystem:
    """Adaptive backlash inverse driven by estimates ``thetaN`` (eqs. (7)-(9)).

    Per channel ``thetaN[3i:3i+3]`` estimates ``[m, m cr, m cl]``; regressor ``omegaN =
    [v, -chi_r, -chi_l]`` and ``aN = (max(m_hat, m_min) - m_hat) v`` (zero above the projection
    floor), so ``ud = thetaN^T omegaN + aN``.  States as in :func:`backlash_inverse`.

    Parameters
    ----------
    channels : int, optional
        Number of channels ``M``.
    m_min : float, optional
        Projection floor of the slope estimate (``> 0``).
    u0 : float or sequence of float, optional
        Initial estimate of the actuator output (``sys.x0``), default 0.
    dt : float, optional
        0 (continuous, default) or the sampling time.
    tau : float, optional
        Time constant of ``ud_mem`` in continuous time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ud[i]``, ``thetaN[k]``; outputs ``v[i]``, ``omegaN[k]``, ``aN[i]``.

    Examples
    --------
    >>> inv = adaptive_backlash_inverse(1, dt=1)
    >>> inv.output(0, [0.0, 0.0], [1.0, 2.0, 1.0, -1.0])  # v, omegaN[0..2], aN
    array([ 1.,  1., -1., -0.,  0.])
    """
    return _backlash_inverse_system(
        _check_channels(channels), None, check_m_min(m_min), dt, tau, name, u0
    )


# --------------------------------------------------------------------------------- hysteresis


def hysteresis(
    m: ArrayLike, mt: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, q0: ArrayLike = 0.0,
    dt: float = 0, tau: float = DEFAULT_TAU, name: str = "hysteresis",
) -> control.NonlinearIOSystem:
    """Piecewise-linear hysteresis actuator with memory state (see :mod:`blocks.hysteresis_model`).

    State ``q[i]`` (memory, ``u = mt v + q`` on an inner segment).  Discrete time: exact,
    ``q[k] = clip(q[k-1], (m - mt) v - m cr, (m - mt) v - m cl)``, ``u = mt v + q[k]``.
    Continuous time: ``dq/dt = (clip(q, ...) - q)/tau``, output ``mt v + clip(q, ...)``.
    The initial memory ``q0`` (``q0 = u0 - mt v0`` for output ``u0`` at input ``v0``) is stored
    as ``sys.x0``.

    Parameters
    ----------
    m, mt, cr, cl : float or sequence of float
        Per-channel outer slope, inner slope (``0 < mt < m``) and crossings (``cr > cl``).
    q0 : float or sequence of float, optional
        Initial memory per channel, default 0.
    dt : float, optional
        0 for continuous time (default) or the sampling time.
    tau : float, optional
        Relaxation time constant of the continuous-time memory.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v[i]``, outputs ``u[i]``, states ``q[i]``.

    Examples
    --------
    >>> sys = hysteresis(1.0, 0.5, 0.5, -0.5, dt=1)
    >>> resp = control.input_output_response(sys, np.arange(4), [0.0, 2.0, 1.0, 0.0], X0=0.0)
    >>> np.asarray(resp.outputs)
    array([0. , 1.5, 1. , 0.5])
    """
    m, mt, cr, cl = validate_hysteresis(m, mt, cr, cl)
    channels = m.size
    dt = sampling_time(dt)
    tau = check_tau(tau)

    def memory(x, u):
        return hysteresis_memory(u, x, m, mt, cr, cl)

    def outfcn(t, x, u, params):
        return mt * u + hysteresis_memory(u, x, m, mt, cr, cl)

    return _nonlinear(
        _memory_dynamics(memory, dt, tau), outfcn, vector_names("v", channels),
        vector_names("u", channels), vector_names("q", channels), dt, name,
        channel_array("q0", q0, channels),
    )


def _hysteresis_inverse_system(channels, theta, m_min, dt, tau, name, q0):
    """Shared body of the fixed and adaptive hysteresis inverses (see :func:`_inverse_signals`)."""
    inputs, outputs, theta_of_u, out_of = _inverse_signals(channels, HY_PARAMS, theta)
    dt = sampling_time(dt)
    tau = check_tau(tau)

    def memory(x, u):
        return hysteresis_inverse_regressor(u[:channels], x, theta_of_u(u), m_min)[3]

    def outfcn(t, x, u, params):
        return out_of(*hysteresis_inverse_regressor(u[:channels], x, theta_of_u(u), m_min)[:3])

    return _nonlinear(
        _memory_dynamics(memory, dt, tau), outfcn, inputs, outputs,
        vector_names("q_hat", channels), dt, name, channel_array("q0", q0, channels),
    )


def hysteresis_inverse(
    m: ArrayLike, mt: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, q0: ArrayLike = 0.0,
    dt: float = 0, tau: float = DEFAULT_TAU, name: str = "hysteresis_inverse",
) -> control.NonlinearIOSystem:
    """Hysteresis inverse with fixed parameters (eqs. (7)-(8)).

    State ``q_hat[i]``, the inverse's copy of the actuator memory; the output ``v`` is the
    unique input at which the model with memory ``q_hat`` produces ``ud``.  Correct
    initialisation for ``series(inverse, hysteresis)``: ``q_hat(0) = q(0)`` (and equal ``tau``);
    ``sys.x0`` holds ``q_hat(0) = q0``.

    Parameters
    ----------
    m, mt, cr, cl : float or sequence of float
        The (believed) hysteresis parameters, validated as in :func:`hysteresis`.
    q0 : float or sequence of float, optional
        Initial memory estimate, default 0 (matching :func:`hysteresis`).
    dt : float, optional
        0 (continuous, default) or the sampling time.
    tau : float, optional
        Relaxation time constant of ``q_hat`` in continuous time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ud[i]``, outputs ``v[i]``, states ``q_hat[i]``.

    Examples
    --------
    >>> p = (1.0, 0.5, 0.5, -0.5)
    >>> ser = control.series(hysteresis_inverse(*p, dt=1), hysteresis(*p, dt=1))
    >>> resp = control.input_output_response(ser, np.arange(4), [0.0, 1.5, 1.0, 0.5], X0=0.0)
    >>> np.asarray(resp.outputs)
    array([0. , 1.5, 1. , 0.5])
    """
    m, mt, cr, cl = validate_hysteresis(m, mt, cr, cl)
    theta = np.stack([m, m * cr, m * cl, mt], axis=-1)
    return _hysteresis_inverse_system(m.size, theta, _TINY, dt, tau, name, q0)


def adaptive_hysteresis_inverse(
    channels: int = 1, *, m_min: float = DEFAULT_M_MIN, q0: ArrayLike = 0.0, dt: float = 0,
    tau: float = DEFAULT_TAU, name: str = "adaptive_hysteresis_inverse",
) -> control.NonlinearIOSystem:
    """Adaptive hysteresis inverse driven by estimates ``thetaN`` (eqs. (7)-(9)).

    Per channel ``thetaN[4i:4i+4]`` estimates ``[m, m cr, m cl, mt]``; regressor ``omegaN`` is
    ``[v, -1, 0, 0]`` (lower line), ``[v, 0, -1, 0]`` (upper line) or ``[0, 0, 0, v]`` (inner
    segment) and ``aN = q_hat`` on an inner segment plus the projection-floor correction, so
    ``ud = thetaN^T omegaN + aN``.  Both slope estimates are floored at ``m_min``.

    Parameters
    ----------
    channels : int, optional
        Number of channels ``M``.
    m_min : float, optional
        Projection floor of the slope estimates ``m`` and ``mt`` (``> 0``).
    q0 : float or sequence of float, optional
        Initial memory estimate (``sys.x0``), default 0.
    dt : float, optional
        0 (continuous, default) or the sampling time.
    tau : float, optional
        Relaxation time constant of ``q_hat`` in continuous time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ud[i]``, ``thetaN[k]``; outputs ``v[i]``, ``omegaN[k]``, ``aN[i]``; states
        ``q_hat[i]``.

    Examples
    --------
    >>> inv = adaptive_hysteresis_inverse(1, dt=1)
    >>> inv.output(0, [0.0], [0.25, 1.0, 0.5, -0.5, 0.5])  # inner segment: v = ud/mt
    array([ 0.5,  0. , -0. , -0. ,  0.5,  0. ])
    """
    return _hysteresis_inverse_system(
        _check_channels(channels), None, check_m_min(m_min), dt, tau, name, q0
    )
