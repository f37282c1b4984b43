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

from mrac.backstepping import (  # noqa: E402
    BacksteppingDesign,
    LowerTriangularSystem,
    design_add_backstepping,
)
from mrac.robot_control import (  # noqa: E402
    robot_add_controller,
    robot_closed_loop,
    robot_plain_controller,
)

__all__ += ["LowerTriangularSystem", "BacksteppingDesign", "design_add_backstepping",
            "robot_add_controller", "robot_plain_controller", "robot_closed_loop"]
