"""Scenario ``aircraft-state-tracking``: state tracking with unknown (A, B) and dead-zones."""

import json

import control
import numpy as np
import pytest

from adaptctl.scenarios import aircraft_state_tracking as ast
from adaptctl.scenarios import scenarios


def test_registered_and_reference_model_matchable():
    assert "aircraft-state-tracking" in scenarios()
    rm = ast.reference_model()
    from mrac import state_tracking_matching

    K1, K2 = state_tracking_matching(rm["A"], rm["B"], rm["Am"], rm["Bm"])
    np.testing.assert_allclose(rm["A"] + rm["B"] @ K1.T, rm["Am"], atol=1e-10)
    cert = rm["certificate"]
    assert cert.status == "optimal" and cert.min_eig > 0
    np.testing.assert_allclose(cert.P @ rm["Am"] + rm["Am"].T @ cert.P, -np.eye(5), atol=1e-6)


def test_adaptive_inverse_beats_no_inverse_fivefold():
    res = ast.run(deadzone=0.05)
    m = res.metrics
    assert m["scenario"] == "aircraft-state-tracking"
    assert m["lyapunov"]["status"] == "optimal"
    d = m["designs"]
    assert set(d) == {"adaptive_inverse", "no_inverse", "fixed_nominal"}
    assert all(x["bounded"] for x in d.values())
    assert 5 * d["adaptive_inverse"]["rms_error_final"] <= d["no_inverse"]["rms_error_final"]
    assert 5 * d["adaptive_inverse"]["rms_error_final"] <= d["fixed_nominal"]["rms_error_final"]
    assert d["adaptive_inverse"]["max_abs_v"] < 0.4
    json.dumps(m)


@pytest.mark.slow
@pytest.mark.parametrize("width", [0.01, 0.1])
def test_width_sweep(width):
    d = ast.run(deadzone=width).metrics["designs"]
    assert all(x["bounded"] for x in d.values())
    assert 5 * d["adaptive_inverse"]["rms_error_final"] <= d["no_inverse"]["rms_error_final"]


def test_simulation_problem_contract():
    prob = ast.simulation_problem(t_final=1.0)
    resp = control.input_output_response(prob["sys"], prob["timepts"], prob["inputs"],
                                         prob["X0"], solve_ivp_kwargs=prob["solve_ivp_kwargs"])
    assert resp.outputs.shape[1] == prob["timepts"].size
    with pytest.raises(ValueError, match="unknown options"):
        ast.simulation_problem(1.0, colour="red")
    with pytest.raises(ValueError, match="design must be one of"):
        ast.simulation_problem(1.0, design="x")
