"""Scenario ``robot-add``: metrics, L2 gain vs gamma, dissipation along the run, CLI."""

import json

import control
import numpy as np
import pytest

from adaptctl.cli import main
from adaptctl.scenarios import scenarios
from adaptctl.scenarios.robot_add import (
    SCENARIO,
    disturbance_torque,
    run,
    simulate,
    simulation_problem,
)
from analysis import dissipation_margin, l2_gain
from mrac.disturbance_decoupling import robot_dissipation_identity, robot_storage
from plants.five_bar import QD_THESIS, FiveBarModel, FiveBarParameters

SHORT = {"t_final": 3.5, "window": (1.0, 2.5)}


@pytest.fixture(scope="module")
def short_result():
    return run(**SHORT)


def test_payload_shape_and_expected_ordering(short_result):
    m = short_result.metrics
    assert set(m) == {"scenario", "gamma", "designs"}
    assert m["scenario"] == "robot-add" and m["gamma"] == 0.1
    assert set(m["designs"]) == {"add", "plain"}
    for metrics in m["designs"].values():
        assert set(metrics) == {"rms_error", "rms_error_disturbance", "max_abs_tau", "l2_gain"}
        assert all(np.isfinite(v) and v > 0 for v in metrics.values())
    add, plain = m["designs"]["add"], m["designs"]["plain"]
    assert add["rms_error_disturbance"] < plain["rms_error_disturbance"]
    assert add["l2_gain"] <= 0.1
    json.dumps(m)  # serialisable
    assert "robot-add" in short_result.summary


def test_both_designs_reach_the_set_point():
    for design in ("add", "plain"):
        res = simulate(design=design, **SHORT)
        z1 = res.outputs[8:10]
        assert np.abs(z1[:, 0]).max() > 1.5
        assert np.abs(z1[:, -1]).max() < 1e-3, design


@pytest.mark.parametrize("gamma", [0.05, 0.1, 0.2])
def test_add_l2_gain_below_gamma(gamma):
    res = simulate(t_final=2.0, design="add", gamma=gamma, at_set_point=True,
                   window=(0.2, 1.8))
    assert l2_gain(res.time, res.inputs, res.outputs[8:10]) <= gamma


def test_dissipation_inequality_along_the_scenario_run():
    gamma = 0.1
    res = simulate(design="add", gamma=gamma, **SHORT)
    model, theta = FiveBarModel(), FiveBarParameters().theta
    X, d, QD = res.states, res.inputs, QD_THESIS[:2]
    V = [robot_storage(model, x[:2], x[2:4], x[4:], theta, QD) for x in X.T]
    Vdot = [robot_dissipation_identity(model, x[:2], x[2:4], d[:, k], QD, gamma)
            for k, x in enumerate(X.T)]
    assert dissipation_margin(res.time, V, res.outputs[8:10], d, gamma, Vdot=Vdot) <= 1e-8
    # after the fast initial transient, the sampled V agrees with the exact rate
    late = res.time >= 1.0
    np.testing.assert_allclose(np.gradient(V, res.time)[late][1:-1],
                               np.asarray(Vdot)[late][1:-1], atol=2e-3)


def test_simulation_problem_contract():
    prob = simulation_problem(t_final=0.5, design="plain")
    assert {"sys", "timepts", "inputs", "X0"} <= set(prob)
    res = control.input_output_response(prob["sys"], prob["timepts"], prob["inputs"],
                                        prob["X0"], solve_ivp_kwargs=prob["solve_ivp_kwargs"])
    np.testing.assert_allclose(res.outputs, simulate(t_final=0.5, design="plain").outputs)
    assert prob["inputs"].shape == (4, prob["timepts"].size)


def test_cli_json_and_plots(tmp_path, capsys):
    assert "robot-add" in scenarios() and SCENARIO.name == "robot-add"
    code = main(["run", "robot-add", "--json", "--t-final", "2.2", "--gamma", "0.2",
                 "--plot", str(tmp_path)])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["gamma"] == 0.2 and payload["scenario"] == "robot-add"
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(["robot_add_disturbance.png"] + [
        f"robot_add_{k}{s}.png" for k in ("torques", "errors", "velocities")
        for s in ("", "_window")])


def test_bad_input(capsys):
    with pytest.raises(ValueError, match="gamma must be finite and positive, got 0.0"):
        run(t_final=3.0, gamma=0.0)
    with pytest.raises(ValueError, match="t_final must exceed the disturbance onset"):
        run(t_final=1.0)
    with pytest.raises(ValueError, match="amplitude and omega must have length 4"):
        disturbance_torque([0.0], amplitude=(1.0, 1.0))
    with pytest.raises(ValueError, match="unknown options"):
        simulation_problem(t_final=1.0, colour="red")
    with pytest.raises(SystemExit):
        main(["run", "robot-add", "--gamma", "-0.1"])
    assert "positive" in capsys.readouterr().err


@pytest.mark.slow
def test_full_horizon_run_matches_expectations():
    for gamma in (0.05, 0.1, 0.2):
        m = run(gamma=gamma).metrics["designs"]
        assert m["add"]["rms_error_disturbance"] < m["plain"]["rms_error_disturbance"]
        assert m["add"]["l2_gain"] <= gamma
