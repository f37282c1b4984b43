"""``adaptctl design PLANT``: the design of a user's plant, printed and simulated."""

import io
import json
from contextlib import redirect_stderr, redirect_stdout

from adaptctl.cli import main

PLANT = {"A": [[-1.0, 0.3], [0.2, -2.0]], "B": [[1.0, 0.4], [0.2, 1.5]],
         "C": [[1, 0], [0, 1]], "dt": 0.1}


def _run(args):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            status = main(args)
        except SystemExit as exc:              # argparse refuses a flag's value
            status = exc.code
    return status, out.getvalue(), err.getvalue()


def test_design_json_and_simulation(tmp_path):
    path = tmp_path / "plant.json"
    path.write_text(json.dumps(PLANT))
    status, out, _ = _run(["design", str(path), "--nonlinearity", "deadzone", "--json",
                           "--t-final", "20", "--plot", str(tmp_path)])
    assert status == 0
    payload = json.loads(out)
    des = payload["design"]
    assert des["interactor_degrees"] == [1, 1] and des["signs"] == [1.0, 1.0]
    assert des["dt"] == 0.1 and len(des["gains"]["Gamma"]) == 2
    assert des["bounds"]["inverse"] is not None and des["bounds"]["d0"] is not None
    sim = payload["simulation"]["designs"]
    assert sim["adaptive_inverse"]["rms_error_final"] < sim["no_inverse"]["rms_error_final"]
    assert len(sim["adaptive_inverse"]["estimates_final"]) == 8
    assert len(list(tmp_path.glob("*.png"))) == 2


def test_design_text_of_a_discrete_plant_names_its_adaptation(tmp_path):
    path = tmp_path / "plant.json"
    path.write_text(json.dumps(PLANT))
    status, out, _ = _run(["design", str(path), "--t-final", "0"])
    assert status == 0
    assert "normalisation: one weighted m_i^2 per row (step 1.5, m2_floor 0.002)" in out
    assert "adaptation: least squares per row, G_i(0) = diag(Gamma_i)" in out


def test_design_text_for_the_aircraft_with_sdu():
    status, out, _ = _run(["design", "aircraft", "--method", "sdu", "--signal-scale", "0.08",
                           "--t-final", "0"])
    assert status == 0
    assert "outputs (design order): ['psi', 'phi']" in out
    assert "eigenvalue bounds of P" in out and "signs of d*_i: [-1.0, 1.0]" in out


def test_design_refuses_bad_input(tmp_path):
    path = tmp_path / "nmp.json"
    path.write_text(json.dumps({"A": [[0.0, 1.0], [-1.0, -1.0]], "B": [[0.0], [1.0]],
                                "C": [[-1.0, 1.0]], "dt": 0}))
    status, _, err = _run(["design", str(path), "--t-final", "0"])
    assert status == 2 and "not minimum phase" in err
    status, _, err = _run(["design", "aircraft", "--signal-scale", "-1", "--t-final", "0"])
    assert status == 2 and "signal_scale" in err
