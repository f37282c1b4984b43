"""Box parameter projection (Tao & Burkholder (2011), projection terms f_i)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.mrac.projection import ParameterBox, box_project, box_projection

finite = st.floats(-10, 10, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(finite, finite, finite, st.floats(0, 5)), min_size=1, max_size=6))
def test_projected_derivative_never_points_out(rows):
    theta = np.array([r[0] for r in rows])
    g = np.array([r[1] for r in rows])
    lo = np.array([min(r[2], r[2] + r[3]) for r in rows])
    hi = lo + np.array([r[3] for r in rows])
    theta = np.clip(theta, lo, hi)
    out = box_projection(theta, g, lo, hi)
    # unchanged strictly inside, zero only where it would leave
    inside = (theta > lo) & (theta < hi)
    assert np.array_equal(out[inside], g[inside])
    assert np.all(out[(theta <= lo)] >= 0) and np.all(out[(theta >= hi)] <= 0)
    # projection can only decrease the distance to any point of the box
    target = (lo + hi) / 2
    assert (theta - target) @ out <= (theta - target) @ g + 1e-12


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(finite, finite, st.floats(0, 5)), min_size=1, max_size=6))
def test_discrete_projection_is_nearest_point(rows):
    theta = np.array([r[0] for r in rows])
    lo = np.array([r[1] for r in rows])
    hi = lo + np.array([r[2] for r in rows])
    p = box_project(theta, lo, hi)
    assert ParameterBox(lo, hi, lo.size).contains(p)
    # nearest point: no box corner/centre is closer than p
    for q in (lo, hi, (lo + hi) / 2):
        assert np.linalg.norm(theta - p) <= np.linalg.norm(theta - q) + 1e-12


def test_box_validation_messages():
    with pytest.raises(ValueError, match=r"lower\[1\] = 2.0 > upper\[1\] = 1.0"):
        ParameterBox([0, 2], [1, 1], 2)
    with pytest.raises(ValueError, match="must have 3 entries"):
        ParameterBox([0, 0], 1, 3)
    with pytest.raises(ValueError, match="NaN"):
        ParameterBox([np.nan], 1, 1)
    box = ParameterBox(0.0, 1.0, 2)
    with pytest.raises(ValueError, match=r"theta\[1\] = 1.5 is outside"):
        box.check([0.5, 1.5])


def test_estimate_held_inside_bounds_under_disturbance():
    """Design (c) with a large input bias: the unprojected m b_r estimate leaves its bound."""
    from adaptctl.analysis import interactor
    from adaptctl.blocks import adaptive_deadzone_inverse, deadzone
    from adaptctl.mrac import closed_loop, known_plant_inverse_controller, output_tracking_gains
    from adaptctl.mrac.closed_loop import simulate_loop
    from adaptctl.plants import aircraft_lateral

    P = aircraft_lateral(outputs=("psi", "phi"))
    xi = interactor(P, a=0.5)
    K1, K2 = output_tracking_gains(P, xi)
    T = np.arange(0, 20.0 + 1e-9, 0.05)
    r = 0.25 * 0.08 * np.vstack([np.sin(0.4 * T), np.sin(0.3 * T)])
    w = np.full((2, T.size), -0.15)          # actuator bias the inverse tries to absorb
    peak = {}
    for name, upper in (("free", np.inf), ("projected", 0.06)):
        ctrl = known_plant_inverse_controller(
            xi, K1, K2, gamma=1000.0, common_filter=[1, 10, 25],
            theta_n_bounds=([0.5, 0.0, 0.5, -0.3], [2.0, upper, 2.0, 0.0]))
        loop = closed_loop(P, ctrl, xi.reference_model(),
                           nonlinearity=deadzone([1.0] * 2, [1.0] * 2, [0.05] * 2, [-0.05] * 2),
                           inverse=adaptive_deadzone_inverse(2))
        resp = simulate_loop(loop, T, r, w, step=0.02)
        th = resp.outputs[[loop.output_labels.index(f"thetaN[{k}]") for k in (1, 5)]]
        peak[name] = th.max()
    assert peak["free"] > 0.06 + 0.01          # the disturbance drives it out ...
    assert peak["projected"] <= 0.06 + 1e-3    # ... projection holds it (RK4 step tolerance)
