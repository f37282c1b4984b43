"""The ``adaptctl`` command line: help with examples, user errors as one line with status 2."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adaptctl.cli import build_parser, main
from adaptctl.scenarios import scenarios

ROOT = Path(__file__).resolve().parents[2]


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _all_commands() -> list[tuple[str, ...]]:
    """Every command path: ``("run",)``, ``("run", "interactor")``, ``("report",)``, ..."""
    paths = []

    def walk(parser, prefix):
        for name, sub in _subparsers(parser).items():
            paths.append(prefix + (name,))
            walk(sub, prefix + (name,))

    walk(build_parser(), ())
    return paths


def cli(argv: list[str], capsys) -> tuple[int, str, str]:
    """Run ``adaptctl argv`` in-process: (status, stdout, stderr)."""
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse exits for --help and for parse errors
        status = exc.code
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def assert_user_error(status: int, err: str, *needles: str) -> str:
    """Status 2, no traceback, and exactly one message line (besides argparse's usage)."""
    assert status == 2
    assert "Traceback" not in err
    message = [
        line for line in err.splitlines()
        if line.strip() and not line.startswith("usage:") and not line.startswith(" ")
    ]
    assert len(message) == 1, err
    assert "error" in message[0]
    for needle in needles:
        assert needle in message[0], (needle, message[0])
    return message[0]


COMMANDS = _all_commands()


def test_expected_commands_exist():
    top = {path[0] for path in COMMANDS}
    assert {"run", "report", "interactor"} <= top
    assert {("run", name) for name in scenarios()} <= set(COMMANDS)


def test_top_level_help(capsys):
    status, out, _ = cli(["--help"], capsys)
    assert status == 0 and "example" in out
    for name in {path[0] for path in COMMANDS}:
        assert name in out


@pytest.mark.parametrize("path", COMMANDS, ids=" ".join)
def test_every_command_help_has_an_example(path, capsys):
    status, out, err = cli([*path, "--help"], capsys)
    assert status == 0, err
    assert "example" in out.lower()
    assert f"adaptctl {' '.join(path)}" in out  # the example shows this very command


def test_unknown_scenario(capsys):
    status, _, err = cli(["run", "no-such-scenario"], capsys)
    assert_user_error(status, err, "no-such-scenario")
    status, _, err = cli(["report", "out", "--only", "no-such-scenario"], capsys)
    assert_user_error(status, err, "no-such-scenario")


def test_unknown_command(capsys):
    status, _, err = cli(["no-such-command"], capsys)
    assert_user_error(status, err, "no-such-command")


@pytest.mark.parametrize("horizon", ["-1", "0", "nan", "inf", "soon"])
def test_bad_horizon(horizon, capsys, tmp_path):
    simulated = [name for name in scenarios()]
    for name in simulated:
        status, _, err = cli(["run", name, "--t-final", horizon], capsys)
        assert_user_error(status, err, "--t-final", horizon)
    status, _, err = cli(["report", str(tmp_path / "r"), "--t-final", horizon], capsys)
    assert_user_error(status, err, "--t-final", horizon)
    assert not (tmp_path / "r").exists()  # nothing ran


def test_report_outdir_is_a_file(capsys, tmp_path):
    target = tmp_path / "taken"
    target.write_text("x")
    status, _, err = cli(["report", str(target), "--only", *list(scenarios())[:1]], capsys)
    assert_user_error(status, err, str(target), "not a directory")


def test_unreadable_plant_files(capsys, tmp_path):
    missing = tmp_path / "missing.json"
    status, _, err = cli(["interactor", str(missing)], capsys)
    assert_user_error(status, err, "missing.json")

    garbage = tmp_path / "garbage.json"
    garbage.write_text("{not json")
    status, _, err = cli(["interactor", str(garbage)], capsys)
    assert_user_error(status, err, "garbage.json")

    incomplete = tmp_path / "incomplete.json"
    incomplete.write_text(json.dumps({"A": [[0.0]], "B": [[1.0]]}))
    status, _, err = cli(["interactor", str(incomplete)], capsys)
    assert_user_error(status, err, "incomplete.json")

    folder = tmp_path / "folder.json"
    folder.mkdir()
    status, _, err = cli(["interactor", str(folder)], capsys)
    assert_user_error(status, err, "folder.json")


def test_plant_file_that_reads(capsys, tmp_path):
    """A readable plant file works, so the failures above are about the files."""
    plant = tmp_path / "plant.json"
    plant.write_text(json.dumps({"A": [[-1.0, 0.0], [0.0, -2.0]], "B": [[1.0, 0.0], [0.0, 1.0]],
                                 "C": [[1.0, 1.0], [0.0, 1.0]], "dt": 0}))
    status, out, err = cli(["interactor", str(plant), "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    # C B is nonsingular: relative degrees 1, diagonal interactor, K_p = C B
    assert data["relative_degrees"] == [1, 1] and data["is_diagonal"] is True
    assert np.allclose(data["Kp"], [[1.0, 1.0], [0.0, 1.0]])


def test_through_a_subprocess(tmp_path):
    """The installed entry point behaves the same: no traceback, status 2, one line."""
    cmd = [sys.executable, "-m", "adaptctl.cli"]
    done = subprocess.run(cmd + ["run", "no-such-scenario"], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert_user_error(done.returncode, done.stderr, "no-such-scenario")
    done = subprocess.run(cmd + ["interactor", str(tmp_path / "missing.json")], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert_user_error(done.returncode, done.stderr, "missing.json")
    done = subprocess.run(cmd + ["report", "--help"], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0 and "example" in done.stdout
