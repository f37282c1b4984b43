"""Adaptive almost disturbance decoupling (ADD) by backstepping, Abareghi (2015), Chs. 3-4.

* :mod:`~adaptctl.mrac.disturbance_decoupling.backstepping` — the symbolic designer for MIMO
  lower-triangular systems with unknown parameters (eq. (3-15) and its recursion):
  :class:`LowerTriangularSystem`, :func:`design_add_backstepping`, :class:`BacksteppingDesign`.
* :mod:`~adaptctl.mrac.disturbance_decoupling.dae_design` — :func:`design_add`, a semi-explicit DAE
  taken through the index, Algorithms 2 and 3 and the backstepping design to a controller
  (:class:`ADDDesign`).
* :mod:`~adaptctl.mrac.disturbance_decoupling.robot` — the robot controllers (4-36) (ADD) and (4-38)
  (plain adaptive backstepping) for a chosen disturbance input matrix
  (:func:`disturbance_matrix`), the fused closed loop, the storage function (4-32) and the
  dissipation identity (4-37).
"""

from adaptctl.mrac.disturbance_decoupling.backstepping import (
    BacksteppingDesign,
    LowerTriangularSystem,
    design_add_backstepping,
)
from adaptctl.mrac.disturbance_decoupling.dae_design import ADDDesign, design_add
from adaptctl.mrac.disturbance_decoupling.robot import (
    GAMMA_RANGE,
    THESIS_ROBOT_GAINS,
    GammaRangeError,
    ModelTerms,
    RobotGains,
    RobotLawValues,
    SingleLinkModel,
    check_gamma,
    disturbance_matrix,
    robot_add_controller,
    robot_backstepping_law,
    robot_closed_loop,
    robot_dissipation_identity,
    robot_plain_controller,
    robot_storage,
)

__all__ = [
    "BacksteppingDesign",
    "LowerTriangularSystem",
    "design_add_backstepping",
    "ADDDesign",
    "design_add",
    "GAMMA_RANGE",
    "THESIS_ROBOT_GAINS",
    "GammaRangeError",
    "ModelTerms",
    "RobotGains",
    "RobotLawValues",
    "SingleLinkModel",
    "check_gamma",
    "disturbance_matrix",
    "robot_add_controller",
    "robot_backstepping_law",
    "robot_closed_loop",
    "robot_dissipation_identity",
    "robot_plain_controller",
    "robot_storage",
]
