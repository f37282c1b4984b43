"""Scenarios ``aircraft-mrac`` and ``aircraft-mrac-discrete``: the three designs compared."""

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

KEYS = {"rms_error", "rms_error_final", "max_abs_v", "bounded"}


def _check(result, name, width):
    m = result.metrics
    assert m["scenario"] == name
    assert set(m["designs"]) == {"adaptive_inverse", "no_inverse", "fixed_nominal"}
    for d in m["designs"].values():
        assert set(d) >= KEYS and d["bounded"] is True
        assert d["max_abs_v"] < 0.5                     # physically plausible deflections
    ai, ni = m["designs"]["adaptive_inverse"], m["designs"]["no_inverse"]
    assert 5 * ai["rms_error_final"] <= ni["rms_error_final"], (width, m)
    json.dumps(m)


def test_registered():
    names = scenarios()
    assert {"aircraft-mrac", "aircraft-mrac-discrete"} <= set(names)


def test_continuous_adaptive_inverse_beats_no_inverse_fivefold():
    _check(am.run(deadzone=0.05), "aircraft-mrac", 0.05)


def test_discrete_adaptive_inverse_beats_no_inverse_fivefold():
    for width in (0.01, 0.1):
        _check(amd.run(deadzone=width), "aircraft-mrac-discrete", width)


@pytest.mark.slow
@pytest.mark.parametrize("width", [0.01, 0.02, 0.1])
def test_continuous_width_sweep(width):
    _check(am.run(deadzone=width), "aircraft-mrac", width)


@pytest.mark.slow
@pytest.mark.parametrize("width", [0.02, 0.05])
def test_discrete_width_sweep(width):
    _check(amd.run(deadzone=width), "aircraft-mrac-discrete", width)


def test_simulation_problem_is_input_output_response_arguments():
    prob = am.simulation_problem(t_final=2.0, design="adaptive_inverse")
    assert set(prob) >= {"sys", "timepts", "inputs", "X0"}
    resp = control.input_output_response(prob["sys"], prob["timepts"], prob["inputs"],
                                         prob["X0"], solve_ivp_kwargs=prob["solve_ivp_kwargs"])
    ref = am.simulate(t_final=2.0, design="adaptive_inverse")
    np.testing.assert_allclose(resp.outputs, ref.outputs)
    probd = amd.simulation_problem(t_final=2.0, design="no_inverse")
    assert probd["sys"].dt == amd.DT and "solve_ivp_kwargs" not in probd
    control.input_output_response(probd["sys"], probd["timepts"], probd["inputs"], probd["X0"])


def test_without_dead_zone_effect_the_designs_agree_on_the_nominal_model():
    """Sanity: fixed_nominal tracks the reference model when the dead-zone is tiny and the
    nominal model exact."""
    res = am.simulate(t_final=20.0, design="fixed_nominal", deadzone=1e-6, model_error=0.0)
    e = res.outputs[[res.output_labels.index("e[0]"), res.output_labels.index("e[1]")]]
    assert np.abs(e).max() < 1e-4


def test_bad_options():
    with pytest.raises(ValueError, match="design must be one of"):
        am.simulation_problem(1.0, design="magic")
    with pytest.raises(ValueError, match="deadzone width must be finite and positive"):
        am.simulation_problem(1.0, deadzone=-0.1)
    with pytest.raises(ValueError, match="unknown options"):
        am.simulation_problem(1.0, speed=3)
    with pytest.raises(ValueError, match="model_error"):
        am.simulation_problem(1.0, model_error=1.5)
    with pytest.raises(ValueError, match="2/d0_i"):
        amd.simulation_problem(1.0, gamma_inverse=100.0)


def test_diverging_simulation_raises():
    """A loop that blows up (unstable plant, no feedback) raises instead of returning NaN."""
    from analysis.errors import SimulationDivergedError
    from mrac import closed_loop, nominal_controller, simulate_loop

    P = control.ss([[30.0]], [[1.0]], [[1.0]], [[0.0]])
    loop = closed_loop(P, nominal_controller(np.zeros((1, 1)), np.eye(1)),
                       control.ss([], [], [], [[1.0]], inputs="r[0]", outputs="y_m[0]"))
    T = np.linspace(0, 40, 81)
    with pytest.raises(SimulationDivergedError, match="diverged|failed"):
        simulate_loop(loop, T, np.ones((1, T.size)), step=0.05)


def test_cli_json_and_plots(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "adaptctl.cli", "run", "aircraft-mrac-discrete", "--json",
         "--deadzone", "0.02", "--t-final", "20", "--plot", str(tmp_path)],
        capture_output=True, text=True, check=True, cwd=str(Path(__file__).parents[2]))
    payload = json.loads(out.stdout)
    assert payload["scenario"] == "aircraft-mrac-discrete"
    assert set(payload["designs"]["adaptive_inverse"]) >= KEYS
    assert len(list(tmp_path.glob("*.png"))) == 4
