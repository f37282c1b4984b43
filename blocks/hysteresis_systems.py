"""python-control systems for hysteresis actuators, their fixed and adaptive inverses.

Systems with memory states and the signal names of :mod:`blocks.adaptive_signals` (see
:mod:`blocks.hysteresis_model`).
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike

from analysis.signals import sampling_time, vector_names
from analysis.simulation.kernels import attach_kernel, lazy_kernel
from blocks._params import DEFAULT_M_MIN, DEFAULT_TAU, channel_array, check_m_min, check_tau
from blocks._systems import _TINY, _inverse_signals, _memory_dynamics, _nonlinear
from blocks.adaptive_signals import _check_channels
from blocks.hysteresis_model import N_PARAMS as HY_PARAMS
from blocks.hysteresis_model import (
    hysteresis_inverse_regressor,
    hysteresis_memory,
    validate_hysteresis,
)

__all__ = ["hysteresis", "hysteresis_inverse", "adaptive_hysteresis_inverse"]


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

    sys = _nonlinear(
        _memory_dynamics(memory, dt, tau), outfcn, vector_names("v", channels),
        vector_names("u", channels), vector_names("q", channels), dt, name,
        channel_array("q0", q0, channels),
    )
    return attach_kernel(sys, lazy_kernel("blocks.hysteresis_kernels", "hysteresis_kernel", m,
                                          mt, cr, cl, dt, tau))


def _hysteresis_inverse_system(channels, theta, m_min, dt, tau, name, q0):
    """Shared body of the fixed and adaptive hysteresis inverses (see :func:`_inverse_signals`)."""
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
    return attach_kernel(sys, lazy_kernel("blocks.hysteresis_kernels",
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
