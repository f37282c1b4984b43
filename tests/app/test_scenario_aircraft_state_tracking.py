"""Scenario ``aircraft-state-tracking``: designed from the nominal 747, run on a perturbed one."""

import json

import control
import numpy as np
import pytest

from adaptctl.scenarios import aircraft_state_tracking as ast
from adaptctl.scenarios import scenarios

T_SHORT = 3.0


def test_registered_and_short_run_reports_per_state_errors_with_units():
    assert "aircraft-state-tracking" in scenarios()
    res = ast.run(t_final=T_SHORT)
    m = res.metrics
    json.dumps(m)
    assert m["nonlinearity"] == "deadzone" and m["model_error"] == 0.2
    assert 0 < m["unmatched"] < 0.1
    d = m["designs"]
    assert set(d) == {"adaptive_inverse", "no_inverse", "fixed_nominal"}
    for x in d.values():
        assert x["bounded"]
        assert set(x["rms_state_error_final"]) == {"v [m/s]", "p [rad/s]", "r [rad/s]",
                                                   "phi [rad]", "psi [rad]"}
    ai = d["adaptive_inverse"]
    truth = np.array(ai["truth"])
    np.testing.assert_allclose(truth[0], [0.85, 0.85 * 0.04, 1.15, -1.15 * 0.06])
    assert np.array(ai["estimates_final"]).shape == truth.shape
    for k in ("adaptive_inverse", "no_inverse"):
        assert d[k]["controller_parameter_error"]["start"] > 0
    assert "controller_parameter_error" not in d["fixed_nominal"]


def test_true_plant_differs_from_the_design_and_the_model_error_matters():
    a = ast.simulation_problem(1.0, model_error=0.0)
    b = ast.simulation_problem(1.0, model_error=0.3, seed=2)
    assert np.allclose(a["plant"].A, a["design"].nominal.A)
    assert not np.allclose(b["plant"].A, b["design"].nominal.A)
    # the design is the same: it never sees the plant
    np.testing.assert_array_equal(a["design"].controller.x0, b["design"].controller.x0)
    ra = ast.simulate(2.0, "fixed_nominal", model_error=0.0)
    rb = ast.simulate(2.0, "fixed_nominal", model_error=0.3, seed=2)
    assert not np.allclose(ra.outputs, rb.outputs)


@pytest.mark.parametrize("kind", ["backlash", "hysteresis", "none"])
def test_each_nonlinearity_runs(kind):
    m = ast.run(t_final=1.0, nonlinearity=kind).metrics
    assert set(m["designs"]) == set(ast.designs(kind))
    assert all(x["bounded"] for x in m["designs"].values())
    if kind == "none":
        assert set(m["designs"]) == {"adaptive", "fixed_nominal"}


def test_reversal_count():
    assert ast.reversals(np.array([[0.0, 1.0, 2.0, 1.0, 0.0, 1.0]])) == [2]


def test_simulation_problem_contract():
    prob = ast.simulation_problem(t_final=1.0)
    resp = control.input_output_response(prob["sys"], prob["timepts"], prob["inputs"],
                                         prob["X0"], solve_ivp_kwargs=prob["solve_ivp_kwargs"])
    assert resp.outputs.shape[1] == prob["timepts"].size
    with pytest.raises(ValueError, match="unknown options"):
        ast.simulation_problem(1.0, colour="red")
    with pytest.raises(ValueError, match="design must be one of"):
        ast.simulation_problem(1.0, design="x")
    with pytest.raises(ValueError, match="nonlinearity must be one of"):
        ast.simulation_problem(1.0, nonlinearity="friction")


@pytest.mark.slow
def test_default_run_ratios_and_bounded():
    m = ast.run().metrics
    d = m["designs"]
    assert all(x["bounded"] for x in d.values())
    assert m["ratios"]["fixed_nominal/adaptive_inverse"] > 1.5
    assert d["adaptive_inverse"]["reversals"][0] <= 3 * max(d["fixed_nominal"]["reversals"])


def _drift_check(t_final):
    """Estimates in their box, settling; reversals of the adaptive design vs the fixed one."""
    ad = ast.simulate(t_final, "adaptive_inverse")
    fx = ast.simulate(t_final, "fixed_nominal")
    des = ad.problem["design"]
    xs = ast._controller_states(ad, ad.problem)
    box = des.bounds["box"]
    # the estimates in use are the box projection of the integrator state (eq. (91)); the
    # state itself overshoots a face by at most one integration step
    used = np.minimum(np.maximum(xs, box.lower[:, None]), box.upper[:, None])
    th = ast.signal_rows(ad, "thetaN")
    np.testing.assert_array_equal(th, used[des.initial.structure.theta_n_index()])
    width = (box.upper - box.lower)[:, None]
    assert np.all(np.abs(xs - used) <= 1e-3 * width)
    ma, mf = ast.metrics(ad, "adaptive_inverse"), ast.metrics(fx, "fixed_nominal")
    assert ma["bounded"] and mf["bounded"]
    for ra, rf in zip(ma["reversals"], mf["reversals"], strict=True):
        assert ra <= 3 * rf, (ma["reversals"], mf["reversals"])
    n = ad.time.size
    first = np.abs(xs[:, n // 6] - xs[:, 0])
    last = np.abs(xs[:, -1] - xs[:, -1 - n // 6])
    return first, last, ma


def test_short_run_estimates_in_box_and_reversals_like_the_fixed_design():
    first, last, m = _drift_check(12.0)
    assert first.max() > 0                                   # it adapts
    assert all(x > 0 for x in m["rms_state_error_final"].values())


def test_short_run_is_converged_in_the_step():
    a = ast.metrics(ast.simulate(4.0, step=0.02), "adaptive_inverse")
    b = ast.metrics(ast.simulate(4.0, step=0.01), "adaptive_inverse")
    assert a["rms_output_error_final"] == pytest.approx(b["rms_output_error_final"], rel=0.05)


@pytest.mark.slow
def test_600_s_estimates_bounded_and_settled_reversals_at_most_3x_fixed():
    first, last, m = _drift_check(600.0)
    # settled: over the last 100 s the estimates move far less than over the first 100 s
    assert last.max() <= 0.1 * first.max()
    assert set(m["rms_state_error_final"]) == {"v [m/s]", "p [rad/s]", "r [rad/s]",
                                               "phi [rad]", "psi [rad]"}


@pytest.mark.slow
def test_default_horizon_is_converged_in_the_step():
    """20, 10 and 5 ms RK4 steps agree within 5 % (output error and every state's error)."""
    ms = {h: ast.metrics(ast.simulate(step=h), "adaptive_inverse") for h in (0.02, 0.01, 0.005)}
    ref = ms[0.005]
    for h in (0.02, 0.01):
        assert ms[h]["rms_output_error_final"] == pytest.approx(ref["rms_output_error_final"],
                                                                rel=0.05)
        for k, x in ref["rms_state_error_final"].items():
            assert ms[h]["rms_state_error_final"][k] == pytest.approx(x, rel=0.05)
