"""Signal names and stacked parameters of the actuator systems and their adaptive inverses.

The systems of :mod:`adaptctl.blocks.deadzone`, :mod:`adaptctl.blocks.backlash` and
:mod:`adaptctl.blocks.hysteresis` follow these conventions.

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
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from adaptctl.analysis.signals import vector_names

__all__ = ["adaptive_signal_names", "channel_parameters", "stacked_theta"]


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
    >>> from adaptctl.blocks.deadzone import DeadZone
    >>> from adaptctl.blocks.deadzone import deadzone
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
    >>> from adaptctl.blocks.backlash import Backlash
    >>> stacked_theta([Backlash(1.0, 0.5, -0.5), Backlash(2.0, 0.25, -0.25)])
    array([ 1. ,  0.5, -0.5,  2. ,  0.5, -0.5])
    """
    channel_parameters(models)  # validates
    return np.concatenate([mdl.theta for mdl in models])
