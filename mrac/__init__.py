"""Adaptive control designs: decompositions of K_p, nominal matching, MRAC, backstepping.

The MRAC designs of Tao & Burkholder (2011) live in this package's modules; the adaptive almost
disturbance decoupling designs of Abareghi (2015) (backstepping, the five-bar robot controllers)
in :mod:`adaptctl.mrac.disturbance_decoupling`, whose main names are re-exported here.
"""

from adaptctl.mrac.basic import (
    adaptive_state_feedback,
    known_plant_inverse_controller,
    nominal_controller,
)
from adaptctl.mrac.closed_loop import closed_loop, simulate_loop
from adaptctl.mrac.decompositions import KpConditioning, kp_conditioning, ldu, leading_minors, sdu
from adaptctl.mrac.design import DesignAssumptionError, MRACDesign, choose_output_order, design_mrac
from adaptctl.mrac.design_options import MRACGains, ProjectionBounds
from adaptctl.mrac.disturbance_decoupling import (
    ADDDesign,
    BacksteppingDesign,
    LowerTriangularSystem,
    design_add,
    design_add_backstepping,
    robot_add_controller,
    robot_closed_loop,
    robot_plain_controller,
)
from adaptctl.mrac.ldu_design import ldu_adaptive_controller, ldu_parameters
from adaptctl.mrac.least_squares import LeastSquares
from adaptctl.mrac.matching import matching_closed_loop, output_tracking_gains, unstable_zeros
from adaptctl.mrac.normalisation import Normalisation
from adaptctl.mrac.parameters import LDUParameters, SDUParameters, StateTrackingParameters
from adaptctl.mrac.projection import ParameterBox, box_project, box_projection
from adaptctl.mrac.sdu_design import sdu_adaptive_controller, sdu_parameters
from adaptctl.mrac.simple_case import simple_case_controller, simple_case_plant
from adaptctl.mrac.state_tracking import (
    state_reference_model,
    state_tracking_adaptive_controller,
    state_tracking_known_controller,
    state_tracking_matching,
    state_tracking_parameters,
)
from adaptctl.mrac.state_tracking_design import (
    StateTrackingAssumptionError,
    StateTrackingDesign,
    design_state_tracking,
)

__all__: list[str] = [
    "LowerTriangularSystem",
    "BacksteppingDesign",
    "design_add_backstepping",
    "ADDDesign",
    "design_add",
    "robot_add_controller",
    "robot_plain_controller",
    "robot_closed_loop",
    "KpConditioning",
    "kp_conditioning",
    "ldu",
    "leading_minors",
    "sdu",
    "matching_closed_loop",
    "output_tracking_gains",
    "unstable_zeros",
    "nominal_controller",
    "adaptive_state_feedback",
    "known_plant_inverse_controller",
    "closed_loop",
    "simulate_loop",
    "DesignAssumptionError",
    "MRACDesign",
    "choose_output_order",
    "design_mrac",
    "MRACGains",
    "ProjectionBounds",
    "LDUParameters",
    "SDUParameters",
    "StateTrackingParameters",
    "ldu_adaptive_controller",
    "ldu_parameters",
    "Normalisation",
    "LeastSquares",
    "sdu_adaptive_controller",
    "sdu_parameters",
    "ParameterBox",
    "box_project",
    "box_projection",
    "state_reference_model",
    "state_tracking_adaptive_controller",
    "state_tracking_known_controller",
    "state_tracking_matching",
    "state_tracking_parameters",
    "StateTrackingDesign",
    "StateTrackingAssumptionError",
    "design_state_tracking",
    "simple_case_controller",
    "simple_case_plant",
]
