"""Five-bar (2-DOF planar parallel) robot of Abareghi (2015), Chapter 4.

Two motors on a horizontal base drive the active joints ``q1``, ``q2``; the passive joints
``q3``, ``q4`` close the loop at the end effector.  The package is split by concern:

- :mod:`~adaptctl.plants.five_bar.parameters`: the link parameters (Table 4-1), the ten base
  parameters
  ``Theta`` and the thesis's poses and initial estimate;
- :mod:`~adaptctl.plants.five_bar.kinematics`: the loop-closure constraint, the passive angles in
  closed
  form, the velocity map ``W`` and its rate (numeric fast path);
- :mod:`~adaptctl.plants.five_bar.dynamics`: the four-joint model ``M, C, G``, the reduced model in
  the
  active coordinates and its regressor (linear in ``Theta``);
- :mod:`~adaptctl.plants.five_bar.symbolic`: the one symbolic statement of the constraint and the
  dynamics, the DAE :func:`five_bar_dae` and the lambdified closed forms;
- :mod:`~adaptctl.plants.five_bar.system`: the python-control system :func:`five_bar_robot`;
- :mod:`~adaptctl.plants.five_bar.model`: :class:`FiveBarModel`, the interface of the robot
  controllers;
- :mod:`~adaptctl.plants.five_bar.singularity`: the singularity measure, a terminal event on it and
  :func:`simulate_five_bar`, which stops at a singular pose with a
  :class:`~adaptctl.analysis.errors.SingularConfigurationError` instead of stalling the solver.
"""

from adaptctl.plants.five_bar.dynamics import (
    RobotTerms,
    coriolis_matrix,
    full_regressor,
    gravity_vector,
    inertia_matrix,
    reduced_dynamics,
    reduced_terms,
    regressor,
)
from adaptctl.plants.five_bar.kinematics import (
    constraint,
    constraint_jacobian,
    constraint_jacobian_rate,
    full_state,
    passive_angles,
    velocity_map,
    velocity_map_rate,
)
from adaptctl.plants.five_bar.model import FiveBarModel
from adaptctl.plants.five_bar.parameters import (
    Q0_THESIS,
    QD_THESIS,
    THETA0_THESIS,
    FiveBarParameters,
)
from adaptctl.plants.five_bar.singularity import (
    SINGULARITY_EVENT_TOL,
    simulate_five_bar,
    singularity_event,
    singularity_measure,
)
from adaptctl.plants.five_bar.symbolic import five_bar_dae
from adaptctl.plants.five_bar.system import (
    FIVE_BAR_INPUTS,
    FIVE_BAR_OUTPUTS,
    FIVE_BAR_STATES,
    five_bar_robot,
)

__all__ = [
    "FiveBarParameters",
    "FiveBarModel",
    "THETA0_THESIS",
    "Q0_THESIS",
    "QD_THESIS",
    "FIVE_BAR_STATES",
    "FIVE_BAR_INPUTS",
    "FIVE_BAR_OUTPUTS",
    "five_bar_robot",
    "five_bar_dae",
    "SINGULARITY_EVENT_TOL",
    "singularity_measure",
    "singularity_event",
    "simulate_five_bar",
    "constraint",
    "constraint_jacobian",
    "constraint_jacobian_rate",
    "passive_angles",
    "full_state",
    "inertia_matrix",
    "coriolis_matrix",
    "gravity_vector",
    "velocity_map",
    "velocity_map_rate",
    "reduced_dynamics",
    "reduced_terms",
    "RobotTerms",
    "full_regressor",
    "regressor",
]
