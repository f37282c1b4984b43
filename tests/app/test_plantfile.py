"""Plant files and ``--dt``: the same meaning for every plant source (a zero-order hold of the
continuous plant), checked against ``control.sample_system``."""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

from adaptctl.analysis.errors import PlantFileError
from adaptctl.cli import main
from adaptctl.plantfile import load_plant
from adaptctl.plants import aircraft_lateral


def write(tmp_path, **plant) -> str:
    path = tmp_path / "plant.json"
    path.write_text(json.dumps(plant))
    return str(path)


def test_dt_discretises_a_continuous_plant_file_like_the_aircraft(tmp_path):
    P = aircraft_lateral()
    spec = write(tmp_path, A=P.A.tolist(), B=P.B.tolist(), C=P.C.tolist(), dt=0)
    from_file = load_plant(spec, dt=0.1)
    builtin = load_plant("aircraft", dt=0.1)
    zoh = control.sample_system(P, 0.1, method="zoh")
    assert from_file.dt == builtin.dt == 0.1
    for M in ("A", "B", "C", "D"):
        np.testing.assert_allclose(getattr(from_file, M), getattr(zoh, M), atol=1e-12)
        np.testing.assert_allclose(getattr(from_file, M), getattr(builtin, M), atol=1e-12)
    # before, --dt relabelled the continuous matrices as discrete: A would be P.A itself
    assert not np.allclose(from_file.A, P.A)


def test_dt_interactor_of_a_file_equals_that_of_the_aircraft(tmp_path, capsys):
    P = aircraft_lateral()
    spec = write(tmp_path, A=P.A.tolist(), B=P.B.tolist(), C=P.C.tolist())
    assert main(["interactor", spec, "--dt", "0.1", "--json"]) == 0
    from_file = json.loads(capsys.readouterr().out)
    assert main(["interactor", "aircraft", "--dt", "0.1", "--json"]) == 0
    builtin = json.loads(capsys.readouterr().out)
    assert from_file["degrees"] == builtin["degrees"] == [1, 1]
    np.testing.assert_allclose(from_file["Kp"], builtin["Kp"], rtol=1e-10)


def test_dt_on_a_discrete_file_accepts_only_its_own_period(tmp_path):
    spec = write(tmp_path, A=[[0.5]], B=[[1.0]], C=[[1.0]], dt=0.1)
    assert load_plant(spec, dt=0.1).dt == 0.1
    with pytest.raises(PlantFileError, match=r"already discrete with dt = 0.1; --dt 0.2"):
        load_plant(spec, dt=0.2)


def test_values_accepted_from_a_file_are_exact(tmp_path):
    spec = write(tmp_path, A=[[-1, 2], [0, -3]], B=[[1], [0]], C=[[0, 1]], D=0)
    P = load_plant(spec)
    assert P.A.tolist() == [[-1.0, 2.0], [0.0, -3.0]] and P.D.tolist() == [[0.0]]
    assert P.dt == 0 and P.name == "plant"
