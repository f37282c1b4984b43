"""Adaptive control designs: decompositions of K_p, nominal matching, MRAC, backstepping."""

from mrac.decompositions import KpConditioning, kp_conditioning, ldu, leading_minors, sdu
from mrac.matching import matching_closed_loop, output_tracking_gains, unstable_zeros

__all__: list[str] = [
    "KpConditioning",
    "kp_conditioning",
    "ldu",
    "leading_minors",
    "sdu",
    "matching_closed_loop",
    "output_tracking_gains",
    "unstable_zeros",
]

from mrac.disturbance_decoupling import (  # noqa: E402
    BacksteppingDesign,
    LowerTriangularSystem,
    design_add_backstepping,
    robot_add_controller,
    robot_closed_loop,
    robot_plain_controller,
)

__all__ += ["LowerTriangularSystem", "BacksteppingDesign", "design_add_backstepping",
            "robot_add_controller", "robot_plain_controller", "robot_closed_loop"]

from mrac.basic import (  # noqa: E402
    adaptive_state_feedback,
    known_plant_inverse_controller,
    nominal_controller,
)
from mrac.closed_loop import closed_loop, simulate_loop  # noqa: E402
from mrac.ldu_design import ldu_adaptive_controller, ldu_parameters  # noqa: E402
from mrac.projection import ParameterBox, box_project, box_projection  # noqa: E402
from mrac.sdu_design import sdu_adaptive_controller, sdu_parameters  # noqa: E402
from mrac.simple_case import simple_case_controller, simple_case_plant  # noqa: E402
from mrac.state_tracking import (  # noqa: E402
    state_reference_model,
    state_tracking_adaptive_controller,
    state_tracking_known_controller,
    state_tracking_matching,
    state_tracking_parameters,
)

__all__ += ["nominal_controller", "adaptive_state_feedback", "known_plant_inverse_controller",
            "closed_loop", "simulate_loop",
            "ldu_adaptive_controller", "ldu_parameters", "ParameterBox", "box_project",
            "box_projection", "state_reference_model", "state_tracking_adaptive_controller",
            "state_tracking_known_controller", "state_tracking_matching",
            "state_tracking_parameters", "sdu_adaptive_controller", "sdu_parameters",
            "simple_case_controller", "simple_case_plant"]
