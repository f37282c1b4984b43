"""Scenario ``robot-add``: worst-case L2 evidence, the gamma sweep, dissipation, CLI, defects."""

import argparse
import json
import math

import control
import numpy as np
import pytest

from adaptctl.analysis import dissipation_margin, hinf_bound
from adaptctl.cli import main
from adaptctl.mrac.disturbance_decoupling import (
    RobotGains,
    robot_dissipation_identity,
    robot_storage,
)
from adaptctl.mrac.disturbance_decoupling.evidence import reduced_linearization
from adaptctl.mrac.disturbance_decoupling.robot import GAMMA_RANGE, GammaRangeError, check_gamma
from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel, FiveBarParameters
from adaptctl.scenarios import robot_add, robot_add_evidence, scenarios
from adaptctl.scenarios.robot_add import (
    GAMMA_SWEEP,
    SCENARIO,
    disturbance_torque,
    run,
    simulate,
    simulation_problem,
)

SHORT = {"t_final": 3.5, "window": (1.0, 2.5)}
TINY = {"t_final": 1.0, "window": (0.2, 0.8)}
C1, C2 = 5.0, 15.0


def _no_nan(text):
    def refuse(token):
        raise AssertionError(f"JSON holds {token}")
    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def tiny_result():
    return run(**TINY)


def test_payload_holds_worst_case_evidence_that_add_passes(tiny_result):
    m = tiny_result.metrics
    assert set(m) == {"scenario", "gamma", "disturbance", "initial_pose_deg", "designs",
                      "checks"}
    assert m["scenario"] == "robot-add" and m["gamma"] == 0.1 and m["disturbance"] == "active"
    assert m["initial_pose_deg"] == [0.0, 0.0]
    for metrics in m["designs"].values():
        assert set(metrics) >= {"rms_error", "rms_error_disturbance", "max_abs_tau",
                                "first_abs_tau", "bounded", "dissipation", "l2_gain",
                                "l2_gain_by_signal", "worst_signal", "l2_gain_linearized",
                                "omega_peak"}
        ratios = metrics["l2_gain_by_signal"]
        assert set(ratios) == {"sines", "chirp", "steps", "noise", "worst_direction"}
        assert metrics["l2_gain"] == max(ratios.values()) == ratios[metrics["worst_signal"]]
        # a lower bound of the true gain: below the linearised H-infinity norm (small signals)
        assert metrics["l2_gain"] <= metrics["l2_gain_linearized"] * 1.02
        assert metrics["bounded"] is True
        diss = metrics["dissipation"]
        assert math.isclose(diss["slack"],
                            diss["gamma_sq_int_d_sq"] + diss["V0"] - diss["int_z1_sq"])
    add, plain = m["designs"]["add"], m["designs"]["plain"]
    assert add["l2_gain"] <= 0.1 and add["l2_gain_linearized"] <= 0.1
    assert add["dissipation"]["slack"] >= 0
    assert all(m["checks"].values()), m["checks"]
    assert add["l2_gain"] < plain["l2_gain"]
    # the 90-degree initial error: |tau(0)| includes c1 |z1| / (4 gamma^2) for ADD
    assert add["first_abs_tau"] > plain["first_abs_tau"] > 50.0
    _no_nan(json.dumps(m))
    assert "robot-add" in tiny_result.summary and "<= gamma = 0.1" in tiny_result.summary


@pytest.mark.parametrize("gamma", GAMMA_SWEEP)
def test_linearised_gain_is_the_closed_form_and_matches_linfnorm(gamma):
    """At the set point (q1 = q2 = 90 deg) the gravity regressor has rank one, so one joint
    direction has no adaptive integral action and the worst gain is the DC gain there:
    1 / (c1 (c2 + 1/(4 gamma^2)) + 1) for ADD (active channels), 1 / (c1 c2 + 1) for plain."""
    expected = {"add": 1.0 / (C1 * (C2 + 1.0 / (4 * gamma**2)) + 1.0),
                "plain": 1.0 / (C1 * C2 + 1.0)}
    for design in ("add", "plain"):
        prob = simulation_problem(t_final=0.1, design=design, gamma=gamma, at_set_point=True)
        lin = reduced_linearization(prob["sys"], prob["X0"], outputs=["z1_1", "z1_2"])
        bound = hinf_bound(lin)
        norm = float(control.linfnorm(lin)[0])
        assert bound.gamma_lower <= norm * (1 + 1e-7) and norm <= bound.gamma * (1 + 1e-7)
        assert math.isclose(norm, expected[design], rel_tol=1e-3)  # finite-difference Jacobian
    assert expected["add"] <= gamma
    assert (expected["plain"] <= gamma) == (gamma >= 0.02)


def test_reduced_linearisation_keeps_the_transfer_matrix():
    prob = simulation_problem(t_final=0.1, design="add", at_set_point=True)
    full = control.linearize(prob["sys"], prob["X0"], np.zeros(2))
    full = full[[8, 9], :]
    lin = reduced_linearization(prob["sys"], prob["X0"], outputs=["z1_1", "z1_2"])
    assert lin.nstates < full.nstates
    assert np.all(np.linalg.eigvals(lin.A).real < 0)
    for w in (0.05, 1.0, 30.0):
        np.testing.assert_allclose(lin(1j * w), full(1j * w), rtol=1e-6, atol=1e-12)


def test_short_gamma_sweep_separates_the_designs(monkeypatch, tmp_path):
    """The sweep of ``run(gamma_sweep=True)`` on two gammas and a short horizon, with its plots."""
    monkeypatch.setattr(robot_add, "GAMMA_SWEEP", (0.1, 0.002))
    result = run(gamma_sweep=True, **TINY)
    sweep = result.metrics["sweep"]
    add, plain = sweep["add"], sweep["plain"]
    assert sweep["gamma"] == [0.1, 0.002]
    assert add["below_gamma"] == [True, True]
    assert all(g <= gam for g, gam in zip(add["l2_gain"], sweep["gamma"], strict=True))
    # gamma = 0.1 is the main run's: reused, not recomputed
    assert add["l2_gain"][0] == result.metrics["designs"]["add"]["l2_gain"]
    # the plain design has no gamma: one gain, above the small gamma
    assert isinstance(plain["l2_gain"], float)
    assert plain["below_gamma"] == [True, False] and plain["l2_gain"] > 0.002
    # the price of a small gamma: the first-instant torque grows like 1/gamma^2
    assert add["first_abs_tau"][1] > 100 * add["first_abs_tau"][0]
    _no_nan(json.dumps(result.metrics))
    assert "plain: L2 gain" in result.summary
    names = {p.name for p in result.plot(tmp_path)}
    assert {"robot_add_gain_vs_gamma.png", "robot_add_torque_vs_gamma.png"} <= names


def test_both_designs_reach_the_set_point():
    for design in ("add", "plain"):
        res = simulate(design=design, **SHORT)
        z1 = res.outputs[8:10]
        assert np.abs(z1[:, 0]).max() > 1.5
        assert np.abs(z1[:, -1]).max() < 1e-3, design


def test_dissipation_inequality_along_the_scenario_run():
    gamma = 0.1
    res = simulate(design="add", gamma=gamma, **SHORT)
    model, theta = FiveBarModel(), FiveBarParameters().theta
    X, d, QD = res.states, res.inputs, QD_THESIS[:2]
    assert d.shape[0] == 2  # the thesis's channels: the actuated joints
    V = [robot_storage(model, x[:2], x[2:4], x[4:], theta, QD) for x in X.T]
    Vdot = [robot_dissipation_identity(model, x[:2], x[2:4], d[:, k], QD, gamma)
            for k, x in enumerate(X.T)]
    assert dissipation_margin(res.time, V, res.outputs[8:10], d, gamma, Vdot=Vdot) <= 1e-8
    late = res.time >= 1.0
    np.testing.assert_allclose(np.gradient(V, res.time)[late][1:-1],
                               np.asarray(Vdot)[late][1:-1], atol=2e-3)


def test_simulation_problem_contract():
    prob = simulation_problem(t_final=0.5, design="plain")
    assert {"sys", "timepts", "inputs", "X0"} <= set(prob)
    res = control.input_output_response(prob["sys"], prob["timepts"], prob["inputs"],
                                        prob["X0"], solve_ivp_kwargs=prob["solve_ivp_kwargs"])
    np.testing.assert_allclose(res.outputs, simulate(t_final=0.5, design="plain").outputs)
    assert prob["inputs"].shape == (2, prob["timepts"].size)
    every = simulation_problem(t_final=0.5, disturbance="all")
    assert every["inputs"].shape == (4, every["timepts"].size)
    assert every["sys"].input_labels == ["d1", "d2", "d3", "d4"]
    # the window's edges are grid points, so a horizon just past the onset has a window
    t = simulation_problem(t_final=2.001)["timepts"]
    assert 2.0 in t and t[-1] == 2.001


def test_unbounded_run_never_passes(monkeypatch):
    """A run whose torques leave TORQUE_LIMIT is flagged and no verdict passes on it."""
    res = simulate(t_final=0.2, design="plain")
    assert robot_add.is_bounded(res)
    monkeypatch.setattr(robot_add_evidence, "TORQUE_LIMIT", 1.0)
    assert not robot_add.is_bounded(res)
    good = {"bounded": True, "l2_gain": 0.01, "l2_gain_linearized": 0.01,
            "dissipation": {"slack": 1.0}}
    assert all(robot_add.verdicts(good, 0.1).values())
    assert not any(robot_add.verdicts(dict(good, bounded=False), 0.1).values())
    assert not robot_add.verdicts(dict(good, l2_gain=0.2), 0.1)["add_l2_gain_le_gamma"]


def test_initial_pose_near_the_set_point_asks_for_a_small_first_torque():
    near = simulate(t_final=0.1, design="add", initial_pose=np.deg2rad([89.0, 91.0]))
    far = simulate(t_final=0.1, design="add")
    assert np.abs(near.outputs[6:8, 0]).max() < 0.1 * np.abs(far.outputs[6:8, 0]).max()
    np.testing.assert_allclose(near.states[:2, 0], np.deg2rad([89.0, 91.0]))


def test_cli_json_and_plots(tmp_path, capsys):
    """``--t-final 2.001`` (window edge inside the last step) writes finite JSON."""
    assert "robot-add" in scenarios() and SCENARIO.name == "robot-add"
    code = main(["run", "robot-add", "--json", "--t-final", "2.001", "--gamma", "0.2",
                 "--plot", str(tmp_path)])
    assert code == 0
    payload = _no_nan(capsys.readouterr().out)
    assert payload["gamma"] == 0.2 and payload["scenario"] == "robot-add"
    assert all(np.isfinite(v["rms_error_disturbance"]) for v in payload["designs"].values())
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(["robot_add_disturbance.png"] + [
        f"robot_add_{k}{s}.png" for k in ("torques", "errors", "velocities")
        for s in ("", "_window")])


@pytest.mark.parametrize("value", ["1e300", "1e-20", "inf", "-0.1", "0"])
def test_cli_refuses_gamma_out_of_range(value, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", "robot-add", "--gamma", value])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "gamma" in err and "Traceback" not in err


GAMMAS = [1e-300, 1e-200, 9.99e-5, 1e-4, 1e-3, 0.1, 999.0, 1e3, 1000.5, 1e150, 1e300, 0.0,
          -0.1, -1e-4, float("nan"), float("inf"), -float("inf")]


def _accepts(call) -> bool:
    """True if ``call()`` gets past the gamma check, False if it raises GammaRangeError."""
    try:
        call()
    except GammaRangeError:
        return False
    except ValueError:                            # a later check: the gamma was accepted
        return True
    return True


@pytest.mark.parametrize("gamma", GAMMAS, ids=repr)
def test_scenario_and_library_accept_the_same_gammas(gamma):
    """One check, :func:`check_gamma` with one range: the library's controllers, the scenario's
    entry points and its ``--gamma`` option accept and refuse exactly the same values."""
    lo, hi = GAMMA_RANGE
    expected = bool(np.isfinite(gamma) and gamma > 0 and lo <= gamma <= hi)
    assert _accepts(lambda: check_gamma(gamma)) is expected
    assert _accepts(lambda: RobotGains.build(2, 10, gamma=gamma)) is expected
    # past the gamma check each entry point stops at a later, cheap check
    assert _accepts(lambda: run(t_final=1.0, gamma=gamma)) is expected
    assert _accepts(lambda: simulation_problem(t_final=0.1, gamma=gamma,
                                               design="bogus")) is expected
    with pytest.raises(GammaRangeError) as refused:       # the sweep checks every gamma first
        robot_add.sweep_gammas((gamma, -1.0))
    assert ("got -1.0" in str(refused.value)) is expected
    parser = argparse.ArgumentParser()
    robot_add.add_arguments(parser)
    try:
        parsed = parser.parse_args(["--gamma", repr(gamma)]).gamma
    except SystemExit:
        parsed = None
    assert (parsed is not None) is expected
    if expected:
        assert parsed == gamma


def test_the_scenario_range_is_the_library_range():
    assert robot_add.GAMMA_RANGE is GAMMA_RANGE
    with pytest.raises(GammaRangeError, match=r"gamma = 1e-05 is outside the range"):
        check_gamma(1e-5)


def test_cli_refuses_bad_initial_pose(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", "robot-add", "--initial-pose", "180,0"])
    assert exc.value.code == 2
    assert "initial_pose" in capsys.readouterr().err


def test_bad_input(capsys):
    with pytest.raises(ValueError, match="gamma must be finite and positive, got 0.0"):
        run(t_final=3.0, gamma=0.0)
    with pytest.raises(ValueError, match=r"gamma = 1e-05 is outside the range"):
        run(t_final=3.0, gamma=1e-5)
    with pytest.raises(ValueError, match="t_final must exceed the disturbance onset"):
        run(t_final=1.0)
    with pytest.raises(ValueError, match="disturbance must be one of"):
        run(t_final=3.0, disturbance="passive")
    with pytest.raises(ValueError, match="amplitude and omega must both have length 2"):
        disturbance_torque([0.0], amplitude=(1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="amplitude must have length 4"):
        simulation_problem(t_final=1.0, disturbance="all", amplitude=(1.0, 1.0),
                           omega=(1.0, 1.0))
    with pytest.raises(ValueError, match="unknown options"):
        simulation_problem(t_final=1.0, colour="red")
    with pytest.raises(SystemExit):
        main(["run", "robot-add", "--disturbance", "passive"])
    assert "invalid choice" in capsys.readouterr().err


@pytest.mark.slow
def test_full_gamma_sweep():
    """Over GAMMA_SWEEP: ADD's worst-case and linearised gains stay below gamma at every gamma;
    the plain design's gain is one number, above gamma for the small ones."""
    result = run(gamma_sweep=True)
    sweep = result.metrics["sweep"]
    assert sweep["gamma"] == list(GAMMA_SWEEP)
    assert all(sweep["add"]["below_gamma"])
    assert all(sweep["add"]["bounded"])
    plain = sweep["plain"]["l2_gain"]
    assert sweep["plain"]["below_gamma"] == [plain <= g for g in GAMMA_SWEEP]
    assert not all(sweep["plain"]["below_gamma"])
    assert all(r >= 1.0 for r in np.diff(sweep["add"]["max_abs_tau"]))  # grows as gamma falls
    assert all(result.metrics["checks"].values())


@pytest.mark.slow
def test_full_horizon_all_channels():
    for gamma in (0.05, 0.2):
        m = run(gamma=gamma, disturbance="all")
        d = m.metrics["designs"]
        assert d["add"]["rms_error_disturbance"] < d["plain"]["rms_error_disturbance"]
        assert all(m.metrics["checks"].values())
