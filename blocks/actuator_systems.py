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

The update and output functions are pure closures over validated parameter arrays; all
per-channel work is vectorised numpy.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike

from blocks._params import DEFAULT_M_MIN, channel_names, check_dt, check_m_min
from blocks.deadzone_model import (
    N_PARAMS as DZ_PARAMS,
)
from blocks.deadzone_model import (
    deadzone_characteristic,
    deadzone_inverse_regressor,
    validate_deadzone,
)

__all__ = [
    "deadzone",
    "deadzone_inverse",
    "adaptive_deadzone_inverse",
    "adaptive_signal_names",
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
        "ud": channel_names("ud", channels),
        "thetaN": channel_names("thetaN", k),
        "v": channel_names("v", channels),
        "omegaN": channel_names("omegaN", k),
        "aN": channel_names("aN", channels),
    }


def _static(outfcn, inputs, outputs, dt, name) -> control.NonlinearIOSystem:
    return control.NonlinearIOSystem(
        None, outfcn, inputs=inputs, outputs=outputs, dt=check_dt(dt), name=name
    )


def _adaptive_static(fun, channels, n_params, m_min, dt, name) -> control.NonlinearIOSystem:
    """Memoryless adaptive inverse from ``fun(ud, theta(M, p), m_min) -> (v, omega, a)``."""
    channels = _check_channels(channels)
    m_min = check_m_min(m_min)
    names = adaptive_signal_names(channels, n_params)
    shape = (channels, n_params)

    def outfcn(t, x, u, params):
        v, omega, a = fun(u[:channels], u[channels:].reshape(shape), m_min)
        return np.concatenate((v, omega.reshape(-1), a))

    return _static(
        outfcn,
        names["ud"] + names["thetaN"],
        names["v"] + names["omegaN"] + names["aN"],
        dt,
        name,
    )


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

    def outfcn(t, x, u, params):
        return deadzone_characteristic(u, mr, ml, br, bl)

    return _static(outfcn, channel_names("v", channels), channel_names("u", channels), dt, name)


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
    channels = mr.size
    theta = np.stack([mr, mr * br, ml, ml * bl], axis=-1)

    def outfcn(t, x, u, params):
        return deadzone_inverse_regressor(u, theta, _TINY)[0]

    return _static(outfcn, channel_names("ud", channels), channel_names("v", channels), dt, name)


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
    return _adaptive_static(deadzone_inverse_regressor, channels, DZ_PARAMS, m_min, dt, name)
