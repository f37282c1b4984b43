"""How the command line reports errors: bad input exits 2, a failed computation 1, one line each.

No traceback is printed unless ``--debug`` is given, where the exception propagates.
"""

from __future__ import annotations

import json

import pytest

from adaptctl.analysis.errors import AdaptctlError, SimulationDivergedError
from adaptctl.cli import CLIError, main
from adaptctl.scenarios import scenarios


def run(capsys, *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture
def scenario():
    """The interactor scenario, whose ``run`` a test may replace."""
    return scenarios()["interactor"]


def test_bad_input_is_one_line_and_status_2(capsys, tmp_path):
    bad = tmp_path / "plant.json"
    bad.write_text(json.dumps({"A": [[0.0, 1.0]], "B": [[1.0]], "C": [[1.0]]}))
    status, out, err = run(capsys, "interactor", str(bad))
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("adaptctl interactor: error: ")
    assert "Traceback" not in err


def test_missing_file_is_bad_input(capsys, tmp_path):
    status, _, err = run(capsys, "interactor", str(tmp_path / "none.json"))
    assert status == 2 and "cannot read plant file" in err and err.count("\n") == 1


@pytest.mark.parametrize(("exc", "status", "word"), [
    (SimulationDivergedError("simulation of 'loop' diverged (NaN/inf; first output at t = 3)"),
     1, "failed"),
    (FloatingPointError("overflow in the estimator"), 1, "failed"),
    (AdaptctlError("plant is not minimum phase:\n  zeros [1.0]"), 2, "error"),
    (CLIError("choose a scenario"), 2, "error"),
    (ValueError("t_final must be positive, got -1"), 2, "error"),
])
def test_each_kind_of_error_maps_to_its_status(capsys, monkeypatch, scenario, exc, status, word):
    def fail(**options):
        raise exc

    monkeypatch.setattr(scenario, "run", fail)
    got, out, err = run(capsys, "run", "interactor", "--json")
    assert got == status and out == ""
    assert err.startswith(f"adaptctl run: {word}: ") and err.count("\n") == 1
    assert " ".join(str(exc).split()) in err and "Traceback" not in err


def test_debug_lets_the_exception_through(capsys, monkeypatch, scenario):
    def fail(**options):
        raise SimulationDivergedError("diverged at t = 2")

    monkeypatch.setattr(scenario, "run", fail)
    with pytest.raises(SimulationDivergedError, match="diverged at t = 2"):
        main(["--debug", "run", "interactor"])


def test_interrupt_is_one_line_and_status_130(capsys, monkeypatch, scenario):
    def interrupted(**options):
        raise KeyboardInterrupt

    monkeypatch.setattr(scenario, "run", interrupted)
    status, _, err = run(capsys, "run", "interactor")
    assert status == 130 and err == "adaptctl run: interrupted\n"


def test_simulation_diverged_is_not_bad_input():
    assert issubclass(SimulationDivergedError, RuntimeError)
    assert not issubclass(SimulationDivergedError, ValueError)
    assert issubclass(CLIError, AdaptctlError) and issubclass(AdaptctlError, ValueError)
