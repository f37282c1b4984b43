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
