"""State-tracking MRAC designed from a nominal model (mrac.design_state_tracking)."""

import control
import numpy as np
import pytest

from adaptctl.analysis.errors import AdaptctlError
from adaptctl.blocks import deadzone
from adaptctl.mrac import simulate_loop
from adaptctl.mrac.state_tracking_design import StateTrackingAssumptionError, design_state_tracking
from adaptctl.plants import aircraft_lateral, perturbed_plant

AMP = 0.02


@pytest.fixture(scope="module")
def nominal():
    return aircraft_lateral(outputs=("psi", "phi"))


@pytest.fixture(scope="module")
def design(nominal):
    return design_state_tracking(nominal, nonlinearity="deadzone", signal_scale=AMP)


def _plant(nominal, A=None, B=None):
    return control.ss(nominal.A if A is None else A, nominal.B if B is None else B, nominal.C,
                      nominal.D, states=list(nominal.state_labels))


def _snapshot(des):
    ctrl = des.controller
    return [des.Am, des.Bm, des.P, ctrl.x0, ctrl.law.G, ctrl.law.gT_cat, ctrl.law.box.lower,
            ctrl.law.box.upper, des.signs, des.L0]


def test_designs_from_the_same_nominal_are_identical_whatever_the_true_plant(nominal):
    """The true plant enters only closed_loop: two designs, two different true plants."""
    d1 = design_state_tracking(nominal, nonlinearity="deadzone", signal_scale=AMP)
    d2 = design_state_tracking(nominal, nonlinearity="deadzone", signal_scale=AMP)
    p1 = perturbed_plant(nominal, 0.2, seed=1, fixed_states=("phi", "psi"))
    p2 = perturbed_plant(nominal, 0.3, seed=7, fixed_states=("phi", "psi"))
    dz = deadzone([1.0, 1.0], [1.0, 1.0], [0.02, 0.02], [-0.02, -0.02])
    loops = [d.closed_loop(p, dz, unmatched_tolerance=0.2) for d, p in ((d1, p1), (d2, p2))]
    for a, b in zip(_snapshot(d1), _snapshot(d2), strict=True):
        np.testing.assert_array_equal(a, b)
    assert loops[0].nstates == loops[1].nstates
    assert {"r[0]", "w[0]"} <= set(loops[0].input_labels)
    for sig in ("y[0]", "y_m[0]", "e[0]", "ex[4]", "v[1]", "u[1]", "ud[0]", "thetaN[7]"):
        assert sig in loops[0].output_labels
    # the initial estimates are the nominal matching parameters with the identity inverse
    np.testing.assert_allclose(d1.Am,
                               np.asarray(nominal.A) + np.asarray(nominal.B) @ d1.initial.K1.T,
                               atol=1e-10)
    np.testing.assert_array_equal(d1.initial.Theta[0][:4], [1.0, 0.0, 1.0, 0.0])


def test_defaults_give_a_stable_matchable_reference_and_a_well_posed_law(design, nominal):
    assert np.all(np.linalg.eigvals(design.Am).real < 0)
    # unit DC gain from r to y
    C = np.asarray(nominal.C)
    np.testing.assert_allclose(-C @ np.linalg.solve(design.Am, design.Bm), np.eye(2), atol=1e-9)
    Q = -(design.P @ design.Am + design.Am.T @ design.P)
    assert np.linalg.eigvalsh(design.P).min() > 0 and np.linalg.eigvalsh(Q).min() > 0
    box = design.bounds["box"]
    assert box.contains(design.controller.x0)
    assert np.all(np.isfinite(box.lower)) and np.all(np.isfinite(box.upper))
    assert design.signs.tolist() == [-1.0, 1.0]


@pytest.mark.parametrize("case", ["input_matching", "L0", "signs", "unmatched", "shape",
                                  "discrete"])
def test_closed_loop_refuses_plants_that_break_the_structural_assumptions(design, nominal,
                                                                          case):
    A, B = np.asarray(nominal.A), np.asarray(nominal.B)
    if case == "input_matching":            # B_m no longer in the range of B
        B2 = B.copy()
        B2[3, 1] = 0.3
        plant, match = _plant(nominal, B=B2), "input matching"
    elif case == "L0":                      # B mixes the surfaces: K_p has another L_0
        plant, match = _plant(nominal, B=B @ np.array([[1.0, 0.0], [2.0, 1.0]])), "L_0"
    elif case == "signs":
        plant, match = _plant(nominal, B=B @ np.diag([1.0, -1.0])), "signs of d"
    elif case == "unmatched":               # a large error in a row B does not reach
        A2 = A.copy()
        A2[0, 2] *= 1.5
        plant, match = _plant(nominal, A=A2), "matching condition"
    elif case == "shape":
        plant, match = control.ss(-np.eye(3), np.ones((3, 2)), np.ones((2, 3)), 0), "states"
    else:
        plant, match = control.c2d(nominal, 0.1), "continuous-time"
    with pytest.raises(StateTrackingAssumptionError, match=match):
        design.closed_loop(plant, deadzone([1.0, 1.0], [1.0, 1.0], [0.0, 0.0], [0.0, 0.0]))


def test_the_nominal_plant_passes_with_no_unmatched_part(design, nominal):
    rep = design.check_plant(nominal)
    assert rep["unmatched"] < 1e-12 and rep["L0_error"] < 1e-12


def test_bad_options(nominal):
    with pytest.raises(AdaptctlError, match="nonlinearity"):
        design_state_tracking(nominal, nonlinearity="friction")
    with pytest.raises(AdaptctlError, match="unknown gains"):
        design_state_tracking(nominal, gains={"speed": 1.0})
    with pytest.raises(AdaptctlError, match="signal_scale"):
        design_state_tracking(nominal, signal_scale=-1.0)
    with pytest.raises(AdaptctlError, match="cannot match"):
        design_state_tracking(nominal, reference=(-np.eye(5), np.asarray(nominal.B)))
    with pytest.raises(AdaptctlError, match="continuous-time"):
        design_state_tracking(control.c2d(nominal, 0.1))


def test_projection_holds_every_estimate_at_and_beyond_the_faces(design):
    """Eqs. (85)-(91): at a face (or beyond it) no component of the law points further out."""
    law = design.controller.law
    box = law.box
    rng = np.random.default_rng(3)
    nin = len(law.inputs)
    for where in ("lower", "upper", "beyond_lower", "beyond_upper"):
        base = box.lower if "lower" in where else box.upper
        off = 0.0 if not where.startswith("beyond") else 0.1 * (box.upper - box.lower)
        x = base - off if "lower" in where else base + off
        for _ in range(5):
            u = rng.standard_normal(nin)
            g = law.updfcn(0.0, x, u)
            if "lower" in where:
                assert np.all(g >= 0.0)
            else:
                assert np.all(g <= 0.0)
            # the estimates in use are the box projection of the state
            assert box.contains(law._theta(x))
    # inside the box the law is the unprojected one: -s_i Gamma_i ebar_i omega_i
    x = 0.5 * (box.lower + box.upper)
    u = rng.standard_normal(nin)
    w = u[law._gidx] * law._wsign
    ebar = law.G @ u[law._ex]
    np.testing.assert_allclose(law.updfcn(0.0, x, u),
                               -law.law_gain * ebar[law.row_of] * w, rtol=1e-12)


def test_estimates_stay_in_their_box_along_a_short_aggressive_run(nominal):
    """Gains 100x the defaults drive estimates onto the faces; projection keeps them there."""
    des = design_state_tracking(nominal, nonlinearity="deadzone", signal_scale=AMP,
                                gains={"rate": 100.0})
    true = perturbed_plant(nominal, 0.2, seed=0, fixed_states=("phi", "psi"))
    loop = des.closed_loop(true, deadzone([0.85, 1.2], [1.15, 0.9], [0.04, 0.05],
                                          [-0.06, -0.03]))
    T = np.arange(0, 6.0 + 1e-9, 0.05)
    r = AMP * np.vstack([np.sin(0.4 * T), np.sin(0.3 * T + 1)])
    resp = simulate_loop(loop, T, r, step=0.02)
    th = resp.outputs[[i for i, s in enumerate(loop.output_labels) if s.startswith("thetaN")]]
    box = des.bounds["box"]
    idx = des.initial.structure.theta_n_index()
    assert np.all(th >= box.lower[idx, None]) and np.all(th <= box.upper[idx, None])
    assert np.max(np.abs(th[:, -1] - th[:, 0])) > 1e-3      # it did adapt


def test_defaults_work_on_another_plant_without_tuning():
    """A 3-state, 2-input plant (not the 747): the default design, run on a plant with other
    actuator effectiveness and an unknown dead-zone, reduces its output error."""
    A = np.array([[-0.5, 1.0, 0.0], [0.0, -1.0, 0.5], [0.2, 0.0, -2.0]])
    B = np.array([[1.0, 0.0], [0.0, 0.0], [0.3, 1.0]])
    B[1, 0] = 0.4
    G = control.ss(A, B, np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), 0,
                   states=["a", "b", "c"])
    des = design_state_tracking(G, nonlinearity="deadzone", signal_scale=0.5)
    true = control.ss(A, B @ np.diag([0.8, 1.25]), G.C, 0, states=["a", "b", "c"])
    loop = des.closed_loop(true, deadzone([0.8, 1.1], [1.2, 0.9], [0.05, 0.1], [-0.1, -0.05]))
    T = np.arange(0, 12.0 + 1e-9, 0.1)
    r = 0.5 * np.vstack([np.sin(0.5 * T), np.cos(0.3 * T)])
    resp = simulate_loop(loop, T, r, step=0.05)
    e = resp.outputs[[loop.output_labels.index(f"e[{i}]") for i in range(2)]]
    n = T.size // 4
    assert np.isfinite(e).all()
    assert np.sqrt(np.mean(e[:, -n:] ** 2)) < 0.5 * np.sqrt(np.mean(e[:, :n] ** 2))
