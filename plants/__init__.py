"""Plant models: LTI aircraft lateral dynamics and the five-bar parallel robot."""

from plants.aircraft import AIRCRAFT_INPUTS, AIRCRAFT_STATES, aircraft_lateral

__all__ = ["aircraft_lateral", "AIRCRAFT_STATES", "AIRCRAFT_INPUTS"]
