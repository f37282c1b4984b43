"""python-control systems for backlash actuators (play operator), their fixed and adaptive inverses.

Systems with memory states and the signal names of :mod:`adaptctl.blocks.adaptive_signals` (see
:mod:`adaptctl.blocks.backlash_model`).
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike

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
from adaptctl.blocks.backlash_model import N_PARAMS as BL_PARAMS
from adaptctl.blocks.backlash_model import backlash_inverse_regressor, play, validate_backlash

__all__ = ["backlash", "backlash_inverse", "adaptive_backlash_inverse"]


def backlash(
    m: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, u0: ArrayLike = 0.0, dt: float = 0,
    tau: float = DEFAULT_TAU, name: str = "backlash",
) -> control.NonlinearIOSystem:
    """Backlash actuator (play operator) ``u[i] = B_i(v[i])`` with a real memory state.

    Discrete time: state ``u_mem[i] = u[k-1]``, ``u[k] = clip(u[k-1], m (v - cr), m (v - cl))``
    (exact).  Continuous time: ``d u_mem/dt = (clip(u_mem, ...) - u_mem)/tau``, output
    ``clip(u_mem, m (v - cr), m (v - cl))`` -- the play operator as ``tau -> 0``
    (see :mod:`adaptctl.blocks.backlash_model`).  The initial state is the output held before ``t =
    0``, ``u0``; it is stored as the attribute ``sys.x0``.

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

    sys = _nonlinear(
        _memory_dynamics(memory, dt, tau), outfcn, vector_names("v", channels),
        vector_names("u", channels), vector_names("u_mem", channels), dt, name,
        channel_array("u0", u0, channels),
    )
    return attach_kernel(sys, lazy_kernel("adaptctl.blocks.backlash_kernels",
                                          "backlash_kernel", m, cr,
                                          cl, dt, tau))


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
    return attach_kernel(
        _nonlinear(updfcn, outfcn, inputs, outputs, states, dt, name, x0),
        lazy_kernel("adaptctl.blocks.backlash_kernels",
                    "backlash_inverse_kernel", channels, theta, m_min,
                    dt, tau))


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
