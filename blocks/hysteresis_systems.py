"""python-control systems for hysteresis actuators, their fixed and adaptive inverses.

Systems with memory states and the signal names of :mod:`adaptctl.blocks.adaptive_signals` (see
:mod:`adaptctl.blocks.hysteresis_model`).
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.signals import sampling_time, vector_names
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.blocks._params import (
    DEFAULT_M_MIN,
    DEFAULT_TAU,
    channel_array,
    check_m_min,
    check_tau,
)
from adaptctl.blocks._systems import _TINY, _inverse_signals, _memory_dynamics, _nonlinear
from adaptctl.blocks.adaptive_signals import _check_channels
from adaptctl.blocks.hysteresis_model import N_PARAMS as HY_PARAMS
from adaptctl.blocks.hysteresis_model import (
    hysteresis_anchored_inverse_regressor,
    hysteresis_inverse_regressor,
    hysteresis_memory,
    validate_hysteresis,
)

__all__ = ["hysteresis", "hysteresis_inverse", "adaptive_hysteresis_inverse"]


def hysteresis(
    m: ArrayLike, mt: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, q0: ArrayLike = 0.0,
    dt: float = 0, tau: float = DEFAULT_TAU, name: str = "hysteresis",
) -> control.NonlinearIOSystem:
    """Piecewise-linear hysteresis actuator with memory state (see
    :mod:`adaptctl.blocks.hysteresis_model`).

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

    sys = _nonlinear(
        _memory_dynamics(memory, dt, tau), outfcn, vector_names("v", channels),
        vector_names("u", channels), vector_names("q", channels), dt, name,
        channel_array("q0", q0, channels),
    )
    return attach_kernel(sys, lazy_kernel("adaptctl.blocks.hysteresis_kernels",
                                          "hysteresis_kernel", m,
                                          mt, cr, cl, dt, tau))


def _hysteresis_inverse_system(channels, theta, m_min, dt, tau, name, q0):
    """Body of the fixed hysteresis inverse (see :func:`_inverse_signals`)."""
    inputs, outputs, theta_of_u, out_of = _inverse_signals(channels, HY_PARAMS, theta)
    dt = sampling_time(dt)
    tau = check_tau(tau)

    def memory(x, u):
        return hysteresis_inverse_regressor(u[:channels], x, theta_of_u(u), m_min)[3]

    def outfcn(t, x, u, params):
        return out_of(*hysteresis_inverse_regressor(u[:channels], x, theta_of_u(u), m_min)[:3])

    sys = _nonlinear(
        _memory_dynamics(memory, dt, tau), outfcn, inputs, outputs,
        vector_names("q_hat", channels), dt, name, channel_array("q0", q0, channels),
    )
    return attach_kernel(sys, lazy_kernel("adaptctl.blocks.hysteresis_kernels",
                                          "hysteresis_inverse_kernel", channels, theta, m_min,
                                          dt, tau))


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


def _side_array(side0, channels: int) -> np.ndarray:
    side = channel_array("side0", side0, channels)
    if np.any((side < 0) | (side > 1)):
        raise InvalidValueError(f"parameter side0 (1 lower line, 0 upper line) must lie in "
                                f"[0, 1], got side0={side.tolist()}")
    return side


def adaptive_hysteresis_inverse(
    channels: int = 1, *, m_min: float = DEFAULT_M_MIN, anchor0: ArrayLike = 0.0,
    side0: ArrayLike = 0.5, dt: float = 0, tau: float = DEFAULT_TAU,
    name: str = "adaptive_hysteresis_inverse",
) -> control.NonlinearIOSystem:
    """Adaptive hysteresis inverse driven by estimates ``thetaN`` (eqs. (7)-(9)).

    Per channel ``thetaN[4i:4i+4]`` estimates ``[m, m cr, m cl, mt]``.  The memory is the
    anchored inner segment of :mod:`adaptctl.blocks.hysteresis_model`: the point ``v_r`` where the
    last line was left and its side ``lambda`` (1 lower, 0 upper), which no estimate enters, so
    ``d_N`` stays bounded by the parameter set.  Regressor ``omegaN`` is ``[v, -1, 0, 0]``
    (lower line), ``[v, 0, -1, 0]`` (upper line) or ``[v_r, -lambda, -(1 - lambda), v - v_r]``
    (inner segment) and ``aN`` the projection-floor correction, so ``ud = thetaN^T omegaN + aN``.
    Both slope estimates are floored at ``m_min``.  Continuous time: ``v_r`` and ``lambda``
    relax with time constant ``tau`` to their update values.

    Parameters
    ----------
    channels : int, optional
        Number of channels ``M``.
    m_min : float, optional
        Projection floor of the slope estimates ``m`` and ``mt`` (``> 0``).
    anchor0, side0 : float or sequence of float, optional
        Initial anchor ``v_r`` (default 0) and side ``lambda`` in ``[0, 1]`` (default 1/2, the
        segment midway between the two anchored at ``v_r``; the first line reached sets both).
    dt : float, optional
        0 (continuous, default) or the sampling time.
    tau : float, optional
        Relaxation time constant of the memory in continuous time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ud[i]``, ``thetaN[k]``; outputs ``v[i]``, ``omegaN[k]``, ``aN[i]``; states
        ``v_r[i]`` then ``lambda[i]``; ``sys.x0`` holds ``anchor0`` then ``side0``.

    Raises
    ------
    ValueError
        Bad ``channels``, ``m_min``, ``tau`` or ``side0`` outside ``[0, 1]``.

    Examples
    --------
    >>> inv = adaptive_hysteresis_inverse(1, dt=1)
    >>> # anchored at v_r = 1 on the lower line: v = v_r + (ud - (m v_r - m cr))/mt
    >>> inv.output(0, [1.0, 1.0], [0.25, 1.0, 0.5, -0.5, 0.5])
    array([ 0.5,  1. , -1. , -0. , -0.5,  0. ])
    """
    channels = _check_channels(channels)
    m_min = check_m_min(m_min)
    inputs, outputs, theta_of_u, out_of = _inverse_signals(channels, HY_PARAMS)
    dt = sampling_time(dt)
    tau = check_tau(tau)

    def inverse(x, u):
        return hysteresis_anchored_inverse_regressor(u[:channels], x[:channels], x[channels:],
                                                     theta_of_u(u), m_min)

    def memory(x, u):
        return np.concatenate(inverse(x, u)[3:])

    def outfcn(t, x, u, params):
        return out_of(*inverse(x, u)[:3])

    x0 = np.concatenate((channel_array("anchor0", anchor0, channels), _side_array(side0, channels)))
    sys = _nonlinear(
        _memory_dynamics(memory, dt, tau), outfcn, inputs, outputs,
        vector_names("v_r", channels) + vector_names("lambda", channels), dt, name, x0,
    )
    return attach_kernel(sys, lazy_kernel("adaptctl.blocks.hysteresis_kernels",
                                          "adaptive_hysteresis_inverse_kernel", channels, m_min,
                                          dt, tau))
