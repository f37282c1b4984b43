"""``adaptctl analyze``: certificate, singular values and margins against independent results."""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

from adaptctl.analysis import interactor
from adaptctl.cli import main
from adaptctl.plants import aircraft_lateral


def _run_json(capsys, *argv):
    assert main(["analyze", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_text_output_for_aircraft(capsys):
    assert main(["analyze"]) == 0
    out = capsys.readouterr().out
    assert "nominal output-tracking closed loop" in out
    assert "H-infinity bound: ||G||_inf <= 1.0000" in out and "certified" in out
    assert "singular-value peak: 1 " in out
    assert "broken at the plant input u" in out
    assert "delta_r: GM inf; PM 86.58 deg" in out and "delta_a: GM 1.501" in out


def test_aircraft_json_agrees_with_independent_computations(capsys):
    report = _run_json(capsys, "aircraft")
    plant = aircraft_lateral()
    A, B, C = plant.A, plant.B, plant.C
    K1, K2 = np.array(report["K1"]), np.array(report["K2"])
    # the nominal closed loop r -> y is the reference model W_m = xi_m^-1 (eqs. (56)-(57))
    Wm = interactor(plant).reference_model()
    for w in [0.0, 0.3, 2.0]:
        T = C @ np.linalg.solve(1j * w * np.eye(5) - A - B @ K1.T, B @ K2)
        np.testing.assert_allclose(T, np.atleast_2d(Wm(1j * w)), atol=1e-9)
    closed = control.ss(A + B @ K1.T, B @ K2, C, 0)
    norm = control.linfnorm(closed)[0]
    h = report["hinf"]
    assert h["status"] == "certified" and h["solver"] == "CLARABEL"
    assert h["solver_status"] == "optimal"
    assert norm <= h["gamma"] <= norm * (1 + 1e-5)
    assert h["gamma_lower"] == pytest.approx(1.0, rel=1e-9)  # |W_m(0)| = 1
    assert report["singular_values"]["peak"] == pytest.approx(norm, rel=1e-6)

    # loop-at-a-time margins at the plant input, from the explicit 2x2 formula
    def loop(s):
        return -K1.T @ np.linalg.solve(s * np.eye(5) - A, B)

    for c in report["loop_margins"]["channels"]:
        i, j = c["channel"], 1 - c["channel"]

        def scalar(w, i=i, j=j):
            Lw = loop(1j * w)
            return Lw[i, i] - Lw[i, j] * Lw[j, i] / (1 + Lw[j, j])

        def wrap(deg):
            return (deg + 180.0) % 360.0 - 180.0

        wpm = c["omega_phase_margin"]
        assert abs(scalar(wpm)) == pytest.approx(1.0, rel=1e-6)
        pm = 180.0 + np.degrees(np.angle(scalar(wpm)))
        assert wrap(pm) == pytest.approx(wrap(c["phase_margin_deg"]), abs=1e-5)
        if c["gain_margin"] is not None:
            # the plant has an integrator: evaluate a phase crossover at w = 0 as a limit
            wgm = max(c["omega_gain_margin"], 1e-9)
            assert 1 / abs(scalar(wgm)) == pytest.approx(c["gain_margin"], rel=1e-6)
        grid = np.logspace(-3, 3, 3001)
        assert c["stability_margin"] <= min(abs(1 + scalar(w)) for w in grid) + 1e-12
    names = [c["name"] for c in report["loop_margins"]["channels"]]
    assert names == ["delta_r", "delta_a"]


def test_square_json_plant_and_plot(tmp_path, capsys):
    plant = {"A": [[-1, 0.5], [0, -2]], "B": [[1, 0], [0.2, 1]], "C": [[1, 0], [0, 1]], "dt": 0}
    path = tmp_path / "plant.json"
    path.write_text(json.dumps(plant))
    outdir = tmp_path / "plots"
    report = _run_json(capsys, str(path), "--plot", str(outdir))
    assert report["analysed"].startswith("nominal output-tracking closed loop")
    assert (outdir / "singular_values.png").read_bytes()[:4] == b"\x89PNG"
    assert report["plots"] == [str(outdir / "singular_values.png")]
    # relative degree 1 in each row: W_m = diag(1/(s+1)), whose norm is 1
    assert report["hinf"]["gamma"] == pytest.approx(1.0, rel=1e-5)
    assert len(report["loop_margins"]["channels"]) == 2


def test_non_square_plant_is_analysed_open_loop(tmp_path, capsys):
    plant = {"A": [[-1, 0], [0, -3]], "B": [[1], [1]], "C": [[1, 0], [0, 2]], "dt": 0}
    path = tmp_path / "wide.json"
    path.write_text(json.dumps(plant))
    report = _run_json(capsys, str(path))
    assert report["analysed"].startswith("open-loop plant")
    assert report["loop_margins"] is None and "square" in report["nominal_design_error"]
    G = control.ss(plant["A"], plant["B"], plant["C"], 0)
    norm = control.linfnorm(G)[0]
    assert norm <= report["hinf"]["gamma"] <= norm * (1 + 1e-5)
    assert main(["analyze", str(path)]) == 0
    assert "loop margins: none" in capsys.readouterr().out


def test_unstable_discrete_plant_is_refused_a_certificate(tmp_path, capsys):
    plant = {"A": [[1.1, 0], [0, 0.5]], "B": [[1], [1]], "C": [[1, 1], [0, 1]], "dt": 0.1}
    path = tmp_path / "unstable.json"
    path.write_text(json.dumps(plant))
    report = _run_json(capsys, str(path))
    assert report["hinf"]["status"] == "refused"
    assert "not Schur" in report["hinf"]["reason"] and report["dt"] == 0.1
    assert main(["analyze", str(path)]) == 0
    assert "H-infinity bound: not certified (A is not Schur" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("{not json", "not valid JSON"),
        (json.dumps({"A": [[-1]], "B": [[1]]}), "lacks C"),
        (json.dumps({"A": [[-1, 0]], "B": [[1]], "C": [[1]]}), "does not describe a plant"),
    ],
)
def test_bad_plant_file_exits_2(tmp_path, capsys, content, match):
    path = tmp_path / "bad.json"
    path.write_text(content)
    assert main(["analyze", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("adaptctl analyze: error:") and match in err


def test_missing_plant_file_exits_2(tmp_path, capsys):
    assert main(["analyze", str(tmp_path / "nope.json")]) == 2
    assert "cannot read plant file" in capsys.readouterr().err
