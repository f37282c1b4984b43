"""python-control systems for dead-zone actuators, their fixed and adaptive inverses.

Memoryless blocks with the signal names of :mod:`adaptctl.blocks.adaptive_signals`, evaluated
channel by channel on plain floats (see :mod:`adaptctl.blocks.deadzone_model`).
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.blocks._params import DEFAULT_M_MIN, check_m_min
from adaptctl.blocks._systems import _TINY, _input_values, _inverse_signals, _static
from adaptctl.blocks.adaptive_signals import _check_channels
from adaptctl.blocks.deadzone_model import N_PARAMS as DZ_PARAMS
from adaptctl.blocks.deadzone_model import (
    _characteristic_values,
    _inverse_values,
    validate_deadzone,
)

__all__ = ["deadzone", "deadzone_inverse", "adaptive_deadzone_inverse"]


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

    return attach_kernel(
        _static(outfcn, vector_names("v", channels), vector_names("u", channels), dt, name),
        lazy_kernel("adaptctl.blocks.kernels", "deadzone_kernel", mr, ml, br, bl))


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

    kernel = (lazy_kernel("adaptctl.blocks.kernels", "adaptive_deadzone_inverse_kernel", m_min)
              if theta is None else
              lazy_kernel("adaptctl.blocks.kernels", "deadzone_inverse_kernel", theta, m_min))
    return attach_kernel(_static(outfcn, inputs, outputs, dt, name), kernel)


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
    ``ud > 0`` and ``chi_l = 1`` iff ``ud < 0`` (see :mod:`adaptctl.blocks.deadzone_model`).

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
