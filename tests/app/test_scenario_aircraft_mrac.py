"""Scenarios ``aircraft-mrac`` and ``aircraft-mrac-discrete``: designs from the nominal 747
model, simulated on a perturbed true plant with asymmetric actuator nonlinearities."""

import json
import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pytest

from adaptctl.scenarios import aircraft_mrac as am
from adaptctl.scenarios import aircraft_mrac_discrete as amd
from adaptctl.scenarios import scenarios

KEYS = {"rms_error", "rms_error_final", "max_abs_v", "bounded", "truth", "estimates_final",
        "controller_parameter_error"}


def _check_payload(m, name, designs):
    assert m["scenario"] == name
    assert set(m["designs"]) == set(designs)
    assert m["outputs"] == ["psi", "phi"]           # output_order="auto"
    for d in m["designs"].values():
        assert set(d) >= KEYS and d["bounded"] is True
        ce = d["controller_parameter_error"]
        assert ce["start"] > 0.01                    # the nominal design is not the truth
    json.dumps(m)


def test_registered():
    assert {"aircraft-mrac", "aircraft-mrac-discrete"} <= set(scenarios())


def test_short_runs_report_truth_estimates_and_parameter_errors():
    res = am.run(t_final=8.0)
    _check_payload(res.metrics, "aircraft-mrac", am.DESIGNS)
    ai = res.metrics["designs"]["adaptive_inverse"]
    blk, theta = am.true_nonlinearity("deadzone")
    assert ai["truth"] == theta.ravel().tolist()
    assert ai["estimates_final"] != [1.0, 0.0, 1.0, 0.0] * 2      # the inverse adapts
    fixed = res.metrics["designs"]["fixed_nominal"]["controller_parameter_error"]
    assert fixed["start"] == fixed["end"]
    resd = amd.run(t_final=20.0, nonlinearity="none")
    _check_payload(resd.metrics, "aircraft-mrac-discrete", ("adaptive", "fixed_nominal"))


def test_true_plant_differs_from_the_nominal_model_and_the_truth_is_asymmetric():
    nominal = am.aircraft_lateral(outputs=("phi", "psi"))
    true = am.true_plant(0.2, seed=0)
    assert not np.allclose(true.B, nominal.B) and not np.allclose(true.A, nominal.A)
    np.testing.assert_array_equal(true.A[3:], nominal.A[3:])      # kinematics exact
    for kind in ("deadzone", "backlash", "hysteresis"):
        _, th = am.true_nonlinearity(kind)
        assert not np.allclose(th[0], th[1])
        assert not np.allclose(th[:, 0], 1.0)                       # slopes != 1
    _, th = am.true_nonlinearity("deadzone", truth={"mr": [0.7, 1.3]})
    assert th[:, 0].tolist() == [0.7, 1.3]


def test_simulation_problem_is_input_output_response_arguments():
    prob = am.simulation_problem(t_final=2.0, design="adaptive_inverse")
    assert set(prob) >= {"sys", "timepts", "inputs", "X0"}
    resp = control.input_output_response(prob["sys"], prob["timepts"], prob["inputs"],
                                         prob["X0"], solve_ivp_kwargs=prob["solve_ivp_kwargs"])
    ref = am.simulate(t_final=2.0, design="adaptive_inverse")
    np.testing.assert_allclose(resp.outputs, ref.outputs)
    probd = amd.simulation_problem(t_final=2.0, design="no_inverse", nonlinearity="backlash")
    assert probd["sys"].dt == amd.DT and "solve_ivp_kwargs" not in probd
    control.input_output_response(probd["sys"], probd["timepts"], probd["inputs"], probd["X0"])


def test_fixed_nominal_is_exact_only_on_the_nominal_model():
    """With no model error and a linear actuator the nominal matching gains give y = y_m;
    with model error they do not."""
    res = am.simulate(t_final=20.0, design="fixed_nominal", nonlinearity="none",
                      model_error=0.0)
    e = res.outputs[[res.output_labels.index("e[0]"), res.output_labels.index("e[1]")]]
    assert np.abs(e).max() < 1e-4
    res = am.simulate(t_final=20.0, design="fixed_nominal", nonlinearity="none",
                      model_error=0.2)
    e = res.outputs[[res.output_labels.index("e[0]"), res.output_labels.index("e[1]")]]
    assert np.abs(e).max() > 1e-3


def test_bad_options():
    with pytest.raises(ValueError, match="design must be one of"):
        am.simulation_problem(1.0, design="magic")
    with pytest.raises(ValueError, match="design must be one of"):
        am.simulation_problem(1.0, design="no_inverse", nonlinearity="none")
    with pytest.raises(ValueError, match="width must be finite and positive"):
        am.simulation_problem(1.0, width=-0.1)
    with pytest.raises(ValueError, match="nonlinearity must be one of"):
        am.simulation_problem(1.0, nonlinearity="friction")
    with pytest.raises(ValueError, match="model_error"):
        am.simulation_problem(1.0, model_error=1.5)
    with pytest.raises(ValueError, match="unknown deadzone parameters"):
        am.simulation_problem(1.0, truth={"speed": 3})


def test_diverging_simulation_raises():
    """A loop that blows up (unstable plant, no feedback) raises instead of returning NaN."""
    from adaptctl.analysis.errors import SimulationDivergedError
    from adaptctl.mrac import closed_loop, nominal_controller, simulate_loop

    P = control.ss([[30.0]], [[1.0]], [[1.0]], [[0.0]])
    loop = closed_loop(P, nominal_controller(np.zeros((1, 1)), np.eye(1)),
                       control.ss([], [], [], [[1.0]], inputs="r[0]", outputs="y_m[0]"))
    T = np.linspace(0, 40, 81)
    with pytest.raises(SimulationDivergedError, match="diverged|failed"):
        simulate_loop(loop, T, np.ones((1, T.size)), step=0.05)


def test_cli_json_and_plots(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "adaptctl.cli", "run", "aircraft-mrac-discrete", "--json",
         "--nonlinearity", "hysteresis", "--model-error", "0.1", "--seed", "3",
         "--t-final", "20", "--plot", str(tmp_path)],
        capture_output=True, text=True, check=True, cwd=str(Path(__file__).parents[2]))
    payload = json.loads(out.stdout)
    assert payload["scenario"] == "aircraft-mrac-discrete"
    assert payload["nonlinearity"] == "hysteresis" and payload["seed"] == 3
    assert set(payload["designs"]["adaptive_inverse"]) >= KEYS
    assert len(list(tmp_path.glob("*.png"))) == 4


def _nominal_feedback_radius(dt, model_error):
    """Largest |eigenvalue| (discrete) or real part (continuous) of ``A + B K_1^T`` of the true
    plant with the nominal matching gains ``K_1`` (the fixed nominal design's state feedback)."""
    des = am.build_designs(None, dt)["fixed_nominal"]
    true = des.check_plant(am.true_plant(model_error, 0, dt))
    ev = np.linalg.eigvals(true.A + true.B @ des.initial["matching"].K1.T)
    return float(np.max(np.abs(ev))) if dt else float(np.max(ev.real))


def test_discrete_nominal_matching_feedback_is_fragile_to_the_model_error():
    """Why the discrete point-4 baselines prove little: the sampled nominal model's matching
    feedback puts closed-loop poles on its sampling zeros (-0.94, -0.87); on the true plant of
    model error 0.2 one of them is at -1.17, so ``fixed_nominal`` without nonlinearity diverges
    and the baselines with a nonlinearity stay bounded only because the actuator's dead band
    or play quenches that alternating mode.  In continuous time the same feedback is stable."""
    assert _nominal_feedback_radius(amd.DT, 0.0) == pytest.approx(0.971, abs=1e-3)
    assert _nominal_feedback_radius(amd.DT, 0.1) < 1.0
    assert _nominal_feedback_radius(amd.DT, 0.2) > 1.15
    assert _nominal_feedback_radius(None, 0.2) < 0.0


# ---- point-4 targets at the default horizons (slow)
TARGET_NL = 5.0
TARGET_NONE = 3.0


def _ratios(module, nonlinearity, model_error):
    return module.run(nonlinearity=nonlinearity, model_error=model_error).metrics["ratios"]


POINT4 = [
    pytest.param(am, "deadzone", id="continuous-deadzone"),
    pytest.param(am, "backlash", id="continuous-backlash"),
    pytest.param(am, "hysteresis", id="continuous-hysteresis"),
    pytest.param(amd, "deadzone", id="discrete-deadzone"),
    pytest.param(amd, "backlash", id="discrete-backlash"),
    pytest.param(amd, "hysteresis", id="discrete-hysteresis"),
]


@pytest.mark.slow
@pytest.mark.parametrize("module, nonlinearity", POINT4)
def test_adaptive_inverse_beats_no_inverse_and_fixed_nominal_fivefold(module, nonlinearity):
    ratios = _ratios(module, nonlinearity, 0.2)
    assert min(ratios.values()) >= TARGET_NL, ratios


@pytest.mark.slow
@pytest.mark.parametrize("module", [
    pytest.param(am, id="continuous"),
    pytest.param(amd, id="discrete"),
])
def test_adaptive_beats_fixed_nominal_threefold_without_nonlinearity(module):
    metrics = module.run(nonlinearity="none", model_error=0.3).metrics
    adaptive = metrics["designs"]["adaptive"]
    # a ratio of two diverged runs is no evidence: the adaptive design must also track
    amplitude = am.AMPLITUDE[module is amd]
    assert adaptive["bounded"] and adaptive["rms_error_final"] < 0.1 * amplitude, adaptive
    assert metrics["ratios"]["fixed_nominal_over_adaptive"] >= TARGET_NONE, metrics["ratios"]


# ---- the defaults of design_mrac sit inside a wide safe range: each default gain varied 3x
# either way still meets the point-4 ratios (dead-zone, model error 0.2)
GAIN_VARIATIONS = [(key, f) for key in ("inverse_rate", "theta_rate", "d", "L")
                   for f in (1 / 3, 3.0)]


def _varied(key, factor, dt):
    base = am.build_designs("deadzone", dt)["adaptive_inverse"].gains
    return {key: float(np.asarray(base[key]).ravel()[0]) * factor}


@pytest.mark.slow
@pytest.mark.parametrize("module", [am, amd], ids=["continuous", "discrete"])
@pytest.mark.parametrize("key, factor", GAIN_VARIATIONS)
def test_default_gains_varied_threefold_still_meet_the_ratios(module, key, factor):
    dt = amd.DT if module is amd else None
    ratios = module.run(nonlinearity="deadzone", model_error=0.2,
                        gains=_varied(key, factor, dt)).metrics["ratios"]
    assert min(ratios.values()) >= TARGET_NL, (key, factor, ratios)


@pytest.mark.slow
@pytest.mark.parametrize("nonlinearity", ["deadzone", "backlash", "hysteresis"])
@pytest.mark.parametrize("key, factor", [(key, f) for key in (
    "m2_floor", "information_rate", "information_cap") for f in (1 / 3, 3.0)])
def test_discrete_least_squares_gains_varied_threefold_still_meet_the_ratios(
        nonlinearity, key, factor):
    """The discrete design's own defaults (the constant of the per-row normalisation and the
    least-squares information rate and cap) 3x either way, on every nonlinearity.  (The
    normalised step ``g`` is no free gain: it is admissible in (0, 2) only.)"""
    ratios = amd.run(nonlinearity=nonlinearity, model_error=0.2,
                     gains=_varied(key, factor, amd.DT)).metrics["ratios"]
    assert min(ratios.values()) >= TARGET_NL, (key, factor, ratios)


def test_discrete_least_squares_learns_what_the_gradient_law_creeps_towards():
    """Without nonlinearity, model error 0.2: the discrete gradient law (86) ends with the
    controller parameter error hardly reduced (0.107 -> 0.093) and a tracking error of about
    4e-4 rad; least squares, from the same initial gains, learns the correlation of the
    regressor: it ends about twice as close to the true plant's matching parameters (0.051)
    and tracks four times better (1e-4 rad)."""
    runs = {a: amd.run(nonlinearity="none", model_error=0.2, t_final=120.0,
                       gains={"adaptation": a}).metrics["designs"]["adaptive"]
            for a in ("gradient", "least_squares")}
    ls, grad = runs["least_squares"], runs["gradient"]
    assert ls["bounded"] and grad["bounded"]
    assert grad["controller_parameter_error"]["end"] > 0.8 * grad["controller_parameter_error"][
        "start"]
    assert ls["controller_parameter_error"]["end"] < 0.6 * grad["controller_parameter_error"][
        "end"], runs
    assert ls["rms_error_final"] < grad["rms_error_final"] / 3, runs


@pytest.mark.slow
@pytest.mark.parametrize("factor", [1 / 3, 3.0])
def test_hysteresis_inverse_rate_varied_threefold_still_meets_the_ratios(factor):
    """The inner-segment entry's gain rests on its expected amplitude (``INNER_ACTIVITY``):
    the continuous hysteresis design meets the ratios with the inverse rate 3x either way."""
    base = am.build_designs("hysteresis", None)["adaptive_inverse"].gains
    ratios = am.run(nonlinearity="hysteresis", model_error=0.2,
                    gains={"inverse_rate": base["inverse_rate"] * factor}).metrics["ratios"]
    assert min(ratios.values()) >= TARGET_NL, (factor, ratios)


@pytest.mark.parametrize("factor", [1 / 3, 3.0])
def test_inverse_rate_varied_threefold_short(factor):
    """Short version: the discrete design with the inverse rate varied 3x either way still
    beats the controller without inverse clearly (dead-zone, model error 0.2)."""
    gains = _varied("inverse_rate", factor, amd.DT)
    rms = {d: am.metrics(am.simulate(60.0, d, dt=amd.DT, gains=gains))["rms_error_final"]
           for d in ("adaptive_inverse", "no_inverse")}
    assert rms["no_inverse"] > 3 * rms["adaptive_inverse"], rms
