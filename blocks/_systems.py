"""Construction helpers shared by the actuator systems and their inverses.

The update and output functions are pure closures over validated parameters. Each family's law
is written once, channel by channel, as numba-compatible Python (see
:mod:`adaptctl.blocks.deadzone`): the systems call it on plain floats (no per-call array
overhead) and their kernels are the same functions compiled.
"""

from __future__ import annotations

import control
import numpy as np

from adaptctl.analysis.errors import ShapeError
from adaptctl.analysis.signals import sampling_time, vector_names
from adaptctl.analysis.simulation import AdaptiveIOSystem
from adaptctl.analysis.validation import checked_signal
from adaptctl.blocks.adaptive_signals import adaptive_signal_names

_TINY = float(np.finfo(float).tiny)


def _input_values(u, ninputs: int, name: str) -> list[float]:
    """The input vector of a memoryless block as floats; ``ValueError`` for a wrong length."""
    u = checked_signal(u, 'u')
    if u.shape != (ninputs,):
        raise ShapeError(f"{name}: input u must have shape ({ninputs},), got {u.shape}")
    return u.tolist()


def _state_values(x) -> list[float]:
    """The state vector of a memory block as floats (NaN and inf kept)."""
    return checked_signal(x, "x").reshape(-1).tolist()


def _static(outfcn, inputs, outputs, dt, name) -> control.NonlinearIOSystem:
    """A memoryless block; ``dt=None`` (the default of the static factories) is python-control's
    unspecified time base, so the block joins a continuous or a discrete loop as it is."""
    return control.NonlinearIOSystem(
        None, outfcn, inputs=inputs, outputs=outputs,
        dt=None if dt is None else sampling_time(dt), name=name)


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


def _nonlinear(updfcn, outfcn, inputs, outputs, states, dt, name, x0) -> AdaptiveIOSystem:
    return AdaptiveIOSystem(updfcn, outfcn, x0=x0, inputs=inputs, outputs=outputs,
                            states=states, dt=dt, name=name)
