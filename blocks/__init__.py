"""Reusable block-diagram elements, all python-control systems.

Actuator nonlinearities and their (adaptive) inverses, estimators and signal sources; the
registry of the nonlinearity families (:data:`FAMILIES`, :func:`family`), each a typed
:class:`NonlinearityFamily`.
"""

from adaptctl.blocks.adaptive_signals import (
    adaptive_signal_names,
    channel_parameters,
    stacked_theta,
)
from adaptctl.blocks.backlash import (
    Backlash,
    adaptive_backlash_inverse,
    backlash,
    backlash_inverse,
)
from adaptctl.blocks.deadzone import (
    DeadZone,
    adaptive_deadzone_inverse,
    deadzone,
    deadzone_inverse,
)
from adaptctl.blocks.family import NonlinearityFamily, Parameter, ThetaEntry
from adaptctl.blocks.hysteresis import (
    Hysteresis,
    adaptive_hysteresis_inverse,
    hysteresis,
    hysteresis_inverse,
)
from adaptctl.blocks.kalman import kalman_filter
from adaptctl.blocks.registry import FAMILIES, family
from adaptctl.blocks.sources import pulse, sine, source, step

__all__ = [
    "Backlash",
    "DeadZone",
    "FAMILIES",
    "Hysteresis",
    "NonlinearityFamily",
    "Parameter",
    "ThetaEntry",
    "adaptive_backlash_inverse",
    "adaptive_deadzone_inverse",
    "adaptive_hysteresis_inverse",
    "adaptive_signal_names",
    "backlash",
    "backlash_inverse",
    "channel_parameters",
    "deadzone",
    "deadzone_inverse",
    "family",
    "hysteresis",
    "hysteresis_inverse",
    "kalman_filter",
    "pulse",
    "sine",
    "source",
    "stacked_theta",
    "step",
]
