"""Singular poses of the five-bar robot end a simulation with the time and the pose."""

import math

import numpy as np
import pytest

from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.mrac.disturbance_decoupling import robot_closed_loop
from adaptctl.plants.five_bar import (
    Q0_THESIS,
    QD_THESIS,
    SINGULARITY_EVENT_TOL,
    THETA0_THESIS,
    FiveBarModel,
    FiveBarParameters,
    five_bar_robot,
    passive_angles,
    simulate_five_bar,
    singularity_event,
    singularity_measure,
)


def test_measure_is_the_sine_between_links_3_and_4_and_changes_sign_at_the_boundary():
    for qa in ([0.0, 0.0], [0.5, 0.9], [1.2, 2.0], QD_THESIS[:2]):
        q = np.concatenate([qa, passive_angles(qa)])
        assert math.isclose(singularity_measure(qa), abs(math.sin(q[0] + q[2] - q[1] - q[3])),
                            rel_tol=1e-9)
    # along q1 = pi the loop closes for small q2 and not for q2 = 0: the measure crosses zero
    values = [singularity_measure([np.pi, q2]) for q2 in np.linspace(0.0, 2.5, 11)]
    assert values[0] < 0 < max(values)
    with pytest.raises(SingularConfigurationError):
        passive_angles([np.pi, 0.0])
    assert singularity_measure(Q0_THESIS[:2]) > 50 * SINGULARITY_EVENT_TOL
    event = singularity_event()
    assert event.terminal and event.direction == -1
    with pytest.raises(ValueError, match="tol must lie in"):
        singularity_event(tol=1e-9)


def test_free_fall_into_a_singular_pose_raises_with_time_and_pose():
    robot = five_bar_robot()  # no torque: the arms fall until links 3 and 4 align
    with pytest.raises(SingularConfigurationError,
                       match=r"(at|after) t = 0\.\d+ s: q1, q2 = -?\d+\.\d+, -?\d+\.\d+ deg"):
        simulate_five_bar(robot, np.linspace(0.0, 2.0, 201), 0.0, [0.0, 0.0, 0.0, 0.0])


def test_a_loop_driven_to_a_singular_set_point_stops_instead_of_stalling():
    """Without the event the solver crawls towards the aligned pose (minutes); with it the
    simulation ends as the measure passes the threshold."""
    params = FiveBarParameters()
    aligned = np.array([-1.0918212587096674, -2.049770306769485])  # |sin| ~ 7e-7
    assert singularity_measure(aligned) < 1e-5
    loop = robot_closed_loop(FiveBarModel(), params.theta, aligned, design="plain")
    x0 = np.concatenate([[0.0, 0.0, 0.0, 0.0], THETA0_THESIS])
    with pytest.raises(SingularConfigurationError, match="singular pose at t = ") as info:
        simulate_five_bar(loop, np.linspace(0.0, 10.0, 201), 0.0, x0,
                          solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-8})
    t = float(str(info.value).split("t = ")[1].split(" s")[0])
    assert 0.0 < t < 10.0
    # a regular run passes through untouched
    res = simulate_five_bar(loop, np.linspace(0.0, 0.2, 11), 0.0, x0)
    assert res.time[-1] == 0.2


def test_states_are_found_by_label_and_events_are_not_overridden():
    robot = five_bar_robot()
    with pytest.raises(ValueError, match="sets its own terminal event"):
        simulate_five_bar(robot, [0.0, 0.1], 0.0, [0.5, 0.9, 0.0, 0.0], events=[])
    res = simulate_five_bar(robot, [0.0, 0.01], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                            [0.5, 0.9, 0.0, 0.0], states=("q1", "q2"))
    assert res.time[-1] == 0.01
