"""Reusable block-diagram elements, all python-control systems.

Actuator nonlinearities and their (adaptive) inverses, estimators and signal sources.
"""

__all__: list[str] = []

from blocks.actuator_systems import (  # noqa: E402
    adaptive_deadzone_inverse,
    adaptive_signal_names,
    deadzone,
    deadzone_inverse,
)
from blocks.deadzone_model import DeadZone  # noqa: E402

__all__ += ["DeadZone", "deadzone", "deadzone_inverse", "adaptive_deadzone_inverse",
            "adaptive_signal_names"]

from blocks.actuator_systems import (  # noqa: E402
    adaptive_backlash_inverse,
    adaptive_hysteresis_inverse,
    backlash,
    backlash_inverse,
    hysteresis,
    hysteresis_inverse,
)
from blocks.backlash_model import Backlash  # noqa: E402
from blocks.hysteresis_model import Hysteresis  # noqa: E402

__all__ += ["Backlash", "backlash", "backlash_inverse", "adaptive_backlash_inverse",
            "Hysteresis", "hysteresis", "hysteresis_inverse", "adaptive_hysteresis_inverse"]

from blocks.kalman import kalman_filter  # noqa: E402

__all__ += ["kalman_filter"]

from blocks.sources import pulse, sine, source, step  # noqa: E402

__all__ += ["step", "sine", "pulse", "source"]

from blocks.actuator_systems import channel_parameters, stacked_theta  # noqa: E402

__all__ += ["channel_parameters", "stacked_theta"]
