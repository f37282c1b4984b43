"""``adaptctl interactor`` and the ``interactor`` scenario."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adaptctl.analysis.errors import PlantFileError
from adaptctl.cli import main
from adaptctl.mrac import ldu, sdu
from adaptctl.plantfile import load_plant
from adaptctl.plants import aircraft_lateral
from adaptctl.scenarios import scenarios


def test_text_output_for_aircraft(capsys):
    assert main(["interactor", "aircraft"]) == 0
    out = capsys.readouterr().out
    assert "relative degrees: [2, 2]" in out
    assert "s^2 + 2*s + 1" in out
    assert "0.04095" in out and "LDU" in out and "SDU" in out


def test_json_output_matches_library(capsys):
    assert main(["interactor", "aircraft", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    P = aircraft_lateral()
    Kp = P.C @ P.A @ P.B
    np.testing.assert_allclose(report["Kp"], Kp, rtol=1e-12)
    L, D, U = ldu(Kp)
    np.testing.assert_allclose(report["ldu"]["L"], L)
    np.testing.assert_allclose(report["ldu"]["D"], np.diag(D))
    S, Ds, Us = sdu(Kp)
    np.testing.assert_allclose(report["sdu"]["S"], S)
    assert report["relative_degrees"] == [2, 2] and report["xi_m"][1][0] == "0"


def test_json_plant_file_and_shift(tmp_path, capsys):
    plant = {"A": [[-1, 0], [0, -2]], "B": [[1, 0], [0, 1]], "C": [[1, 1], [1, 2]], "dt": 0}
    path = tmp_path / "plant.json"
    path.write_text(json.dumps(plant))
    assert main(["interactor", str(path), "--a", "3", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["degrees"] == [1, 1] and report["xi_m"][0][0] == "s + 3"
    np.testing.assert_allclose(report["Kp"], [[1, 1], [1, 2]])


def test_discrete_aircraft(capsys):
    assert main(["interactor", "aircraft", "--dt", "0.1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["degrees"] == [1, 1] and report["xi_m"][0][0] == "z" and report["dt"] == 0.1


def test_zero_leading_minor_reported_not_raised(tmp_path, capsys):
    plant = {"A": [[-1, 0], [0, -2]], "B": [[0, 1], [1, 0]], "C": [[1, 0], [0, 1]]}
    path = tmp_path / "plant.json"
    path.write_text(json.dumps(plant))
    assert main(["interactor", str(path)]) == 0
    out = capsys.readouterr().out
    assert "no LDU/SDU" in out and "Delta_1" in out


@pytest.mark.parametrize(
    "content,message",
    [
        ("not json", "not valid JSON"),
        ('{"A": [[1]]}', "lacks B, C"),
        ('{"A": [[-1]], "B": [[1, 2]], "C": [[1]]}', "square"),
    ],
)
def test_bad_plant_files_exit_2(tmp_path, capsys, content, message):
    path = tmp_path / "bad.json"
    path.write_text(content)
    assert main(["interactor", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_missing_file():
    with pytest.raises(PlantFileError, match="cannot read plant file"):
        load_plant("/nonexistent/plant.json")


def test_interactor_scenario_checks():
    result = scenarios()["interactor"].run()
    cases = result.metrics["cases"]
    assert set(cases) == {"aircraft", "aircraft_discrete_dt0.05", "nondiagonal_a1",
                          "nondiagonal_a2"}
    np.testing.assert_allclose(cases["nondiagonal_a2"]["Kp"], [[1, 1], [2, 4]], atol=1e-9)
    for case in cases.values():
        checks = case["checks"]
        assert checks["ldu_residual"] < 1e-12 and checks["sdu_residual"] < 1e-12
        assert checks["S_min_eig"] > 0
        assert checks["limit_error_at_max_radius"] < 1e-3
        assert checks["reference_model_error"] < 1e-9
        assert checks["reference_model_order"] == sum(case["degrees"])
    assert json.loads(json.dumps(result.metrics))["scenario"] == "interactor"
