"""Plant models: LTI aircraft lateral dynamics and the five-bar parallel robot."""

from adaptctl.plants.aircraft import AIRCRAFT_INPUTS, AIRCRAFT_STATES, aircraft_lateral
from adaptctl.plants.five_bar import FiveBarModel, FiveBarParameters, five_bar_dae, five_bar_robot
from adaptctl.plants.uncertainty import perturbed_plant

__all__ = [
    "aircraft_lateral",
    "AIRCRAFT_STATES",
    "AIRCRAFT_INPUTS",
    "five_bar_robot",
    "five_bar_dae",
    "FiveBarParameters",
    "FiveBarModel",
    "perturbed_plant",
]
