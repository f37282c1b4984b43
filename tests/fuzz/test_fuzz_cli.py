"""Fuzz campaign over the command line: every subcommand and flag, and hostile plant files.

Each case is one bad input (one parametrized item, counted by the ``fuzz`` marker): the command
must exit with status 2 and print exactly one line on stderr, without a traceback, naming the
flag or file and the offending value.  The cases run in-process through
:func:`adaptctl.cli.main` (fast); a handful run as real ``python -m adaptctl.cli`` processes,
started together.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from adaptctl.cli import main
from adaptctl.scenarios import scenarios

ROOT = Path(__file__).resolve().parents[2]

BAD_NUMBERS = ["nan", "inf", "-inf", "x", "1e999", ""]
BAD_POSITIVE = BAD_NUMBERS + ["0", "-1"]


def run(capsys, argv: list[str]) -> tuple[int, str]:
    """Exit status and stderr of ``adaptctl argv`` run in-process."""
    try:
        status = main(argv)
    except SystemExit as exc:                      # argparse usage errors
        status = exc.code
    return status, capsys.readouterr().err


def check_refused(status: int, err: str, match: str) -> None:
    assert status == 2, f"exit status {status}, stderr {err!r}"
    assert err.count("\n") == 1 and err.endswith("\n"), f"not one line: {err!r}"
    assert "Traceback" not in err
    assert re.search(match, err, re.IGNORECASE), f"{err!r} lacks {match!r}"


# --------------------------------------------------------------------------------------------
# flags of every subcommand


def _flag_cases():
    cases = []

    def add(cid, argv, match):
        cases.append(pytest.param(argv, match, id=cid, marks=pytest.mark.fuzz("cli")))

    for text in BAD_NUMBERS:
        add(f"interactor--a={text!r}", ["interactor", "aircraft", f"--a={text}"],
            rf"--a.*{re.escape(text)}")
    add("interactor--a-zero", ["interactor", "aircraft", "--a", "0"], r"a_i must be positive")
    add("interactor--a-negative", ["interactor", "aircraft", "--a", "1", "-2"], r"-2")
    add("interactor--a-three", ["interactor", "aircraft", "--a", "1", "2", "3"],
        r"one value per output row")
    add("interactor--a-discrete", ["interactor", "aircraft", "--dt", "0.1", "--a", "1"],
        r"\|root\| < 1")
    for command in ("interactor", "analyze"):
        for text in BAD_POSITIVE + ["5000"]:
            add(f"{command}--dt={text!r}", [command, "aircraft", f"--dt={text}"],
                rf"--dt.*{re.escape(text)}")
        add(f"{command}-unknown-flag", [command, "aircraft", "--bogus"], r"--bogus")
        add(f"{command}-missing-file", [command, "no/such/plant.json"],
            r"cannot read plant file 'no/such/plant.json'")
    add("analyze--plot-no-dir", ["analyze", "aircraft", "--plot"], r"--plot")
    add("no-such-command", ["fly"], r"fly")
    add("run-no-scenario", ["run"], r"scenario")
    add("run-unknown-scenario", ["run", "moon-landing"], r"moon-landing")
    for name in scenarios():
        for text in BAD_POSITIVE:
            add(f"run-{name}--t-final={text!r}", ["run", name, f"--t-final={text}"],
                rf"--t-final.*{re.escape(text)}")
        add(f"run-{name}--plot-no-dir", ["run", name, "--plot"], r"--plot")
        add(f"run-{name}-unknown-flag", ["run", name, "--bogus", "1"], r"--bogus")
    for name in ("aircraft-mrac", "aircraft-mrac-discrete", "aircraft-state-tracking"):
        for text in BAD_POSITIVE + ["0.5"]:
            add(f"run-{name}--deadzone={text!r}", ["run", name, f"--deadzone={text}"],
                rf"--deadzone.*{re.escape(text)}")
    for text in BAD_POSITIVE:
        add(f"run-robot-add--gamma={text!r}", ["run", "robot-add", f"--gamma={text}"],
            rf"--gamma.*{re.escape(text)}")
    for text in BAD_POSITIVE:
        add(f"report--t-final={text!r}", ["report", "/tmp/adaptctl-fuzz-never",
                                          f"--t-final={text}"], rf"--t-final.*{re.escape(text)}")
    add("report-unknown-only", ["report", "/tmp/adaptctl-fuzz-never", "--only", "moon"],
        r"--only.*moon")
    add("report-progress-value", ["report", "/tmp/adaptctl-fuzz-never", "--progress=yes"],
        r"--progress")
    add("report-no-outdir", ["report"], r"OUTDIR")
    return cases


def _new_flag_cases():
    """``adaptctl design`` and the scenario flags added after the first campaign."""
    cases = []

    def add(cid, argv, match):
        cases.append(pytest.param(argv, match, id=cid, marks=pytest.mark.fuzz("cli")))

    for flag in ("--a", "--signal-scale", "--width", "--t-final", "--dt"):
        for text in BAD_NUMBERS + ["-1"] + ([] if flag == "--t-final" else ["0"]):
            add(f"design{flag}={text!r}", ["design", "aircraft", f"{flag}={text}"],
                rf"{flag}.*{re.escape(text)}")
    add("design-no-plant", ["design"], r"plant")
    add("design-missing-file", ["design", "no/such/plant.json"],
        r"cannot read plant file 'no/such/plant.json'")
    add("design-method", ["design", "aircraft", "--method", "qr"], r"--method.*qr")
    add("design-nonlinearity", ["design", "aircraft", "--nonlinearity", "relay"],
        r"--nonlinearity.*relay")
    add("design-output-order", ["design", "aircraft", "--output-order", "3,1"],
        r"--output-order.*3,1")
    add("design-plot-no-dir", ["design", "aircraft", "--plot"], r"--plot")
    add("design-unknown-flag", ["design", "aircraft", "--bogus"], r"--bogus")
    for text in ("x", "1,2,3", "nan,0", "0,inf", "", "1e999,0"):
        add(f"robot-add--initial-pose={text!r}", ["run", "robot-add", f"--initial-pose={text}"],
            r"--initial-pose")
    add("robot-add--disturbance", ["run", "robot-add", "--disturbance", "none"],
        r"--disturbance.*none")
    add("robot-add--gamma-sweep-value", ["run", "robot-add", "--gamma-sweep=yes"],
        r"--gamma-sweep")
    add("robot-add--gamma-range", ["run", "robot-add", "--gamma", "1e300"], r"--gamma.*range")
    for name in ("aircraft-mrac", "aircraft-state-tracking"):
        for text in BAD_NUMBERS + ["-0.5", "5"]:
            add(f"{name}--model-error={text!r}", ["run", name, f"--model-error={text}"],
                rf"--model-error.*{re.escape(text)}")
        add(f"{name}--nonlinearity", ["run", name, "--nonlinearity", "relay"],
            r"--nonlinearity.*relay")
        for text in ("x", "-1", "1.5", ""):
            add(f"{name}--seed={text!r}", ["run", name, f"--seed={text}"],
                rf"--seed.*{re.escape(text)}")
    for text in BAD_POSITIVE:
        add(f"aircraft-mrac--width={text!r}", ["run", "aircraft-mrac", f"--width={text}"],
            rf"--width.*{re.escape(text)}")
        add(f"dae-add--gamma={text!r}", ["run", "dae-add", f"--gamma={text}"],
            rf"--gamma.*{re.escape(text)}")
    for text in ("x", "0", "-3", "2.5", "", "1e999"):
        add(f"aircraft-mrac-campaign--samples={text!r}",
            ["run", "aircraft-mrac-campaign", f"--samples={text}"],
            rf"--samples.*{re.escape(text)}")
    return cases


@pytest.mark.parametrize(("argv", "match"), _new_flag_cases())
def test_bad_new_flag_exits_2_with_one_line(capsys, argv, match):
    check_refused(*run(capsys, argv), match)


@pytest.mark.parametrize(("argv", "match"), _flag_cases())
def test_bad_flag_exits_2_with_one_line(capsys, argv, match):
    check_refused(*run(capsys, argv), match)


@pytest.mark.fuzz("cli")
def test_report_into_a_file_exits_2_before_running(capsys, tmp_path):
    target = tmp_path / "file.txt"
    target.write_text("not a directory")
    check_refused(*run(capsys, ["report", str(target)]), r"not a directory")


# --------------------------------------------------------------------------------------------
# hostile plant files, through interactor and analyze


def _plant(**changes) -> str:
    plant = {"A": [[-1.0, 0.0], [0.0, -2.0]], "B": [[1.0, 0.0], [0.0, 1.0]],
             "C": [[1.0, 1.0], [1.0, 2.0]], "dt": 0}
    plant.update(changes)
    return json.dumps(plant)


def _raw(text_a: str) -> str:
    """A plant file whose A is the literal JSON text ``text_a`` (NaN, Infinity...)."""
    return '{"A": ' + text_a + ', "B": [[1.0, 0.0], [0.0, 1.0]], "C": [[1.0, 1.0], [1.0, 2.0]]}'


PLANT_FILES = [
    ("A-NaN", _raw("[[NaN, 0.0], [0.0, -2.0]]"), r"A must be finite.*nan"),
    ("A-Infinity", _raw("[[Infinity, 0.0], [0.0, -2.0]]"), r"A must be finite.*inf"),
    ("A--Infinity", _raw("[[-Infinity, 0.0], [0.0, -2.0]]"), r"A must be finite.*inf"),
    ("A-null", _plant(A=[[None, 0.0], [0.0, -2.0]]), r"A must hold numbers.*None"),
    ("B-null", _plant(B=None), r"B must hold numbers|B .*null|B must be a list"),
    ("C-NaN-entry", _plant(C=[[1.0, float("nan")], [1.0, 2.0]]), r"C must be finite"),
    ("A-string", _plant(A="identity"), r"A must be a list.*identity"),
    ("A-string-entry", _plant(A=[["-1", 0.0], [0.0, -2.0]]), r"A must hold numbers"),
    ("A-complex-string", _plant(A=[["1+2j", 0.0], [0.0, -2.0]]), r"A must hold numbers"),
    ("A-bool", _plant(A=[[True, 0.0], [0.0, -2.0]]), r"A must hold numbers.*true"),
    ("A-ragged", _plant(A=[[-1.0, 0.0], [0.0]]), r"A is ragged"),
    ("A-empty", _plant(A=[]), r"A is empty"),
    ("A-object", _plant(A={"0": 1}), r"A must be a list"),
    ("A-3d", _plant(A=[[[1.0]]]), r"A must be a matrix|shape"),
    ("A-nonsquare", _plant(A=[[-1.0, 0.0]]), r"A must be square"),
    ("B-rows", _plant(B=[[1.0, 0.0]]), r"inconsistent shapes"),
    ("D-shape", _plant(D=[[0.0]] * 3), r"inconsistent shapes"),
    ("missing-C", json.dumps({"A": [[-1.0]], "B": [[1.0]]}), r"lacks C"),
    ("unknown-key", _plant(E=[[1.0]]), r"unknown keys \['E'\]"),
    ("not-an-object", "[1, 2, 3]", r"must hold a JSON object.*list"),
    ("invalid-json", "{not json", r"not valid JSON"),
    ("empty-file", "", r"not valid JSON"),
    ("deep-nesting", "[" * 100000 + "]" * 100000, r"nested too deeply|not valid JSON"),
    ("dt-NaN", '{"A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "dt": NaN}', r"dt.*nan"),
    ("dt-Infinity", '{"A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "dt": Infinity}', r"dt.*inf"),
    ("dt-negative", _plant(dt=-0.1), r"dt.*-0\.1"),
    ("dt-string", _plant(dt="fast"), r"dt.*fast"),
    ("dt-true", _plant(dt=True), r"dt.*true"),
    ("dt-list", _plant(dt=[0.1]), r"dt.*\[0\.1\]"),
    # the list lengths are enough to refuse it (before any conversion)
    ("too-many-states", _plant(A=[[0.0]] * 1001, B=[[1.0]] * 1001, C=[[1.0] * 1001]),
     r"1001 states.*limit of"),
    ("too-many-outputs", _plant(C=[[1.0, 1.0]] * 101), r"101 inputs/outputs|limit"),
]

INTERACTOR_ONLY = [
    ("rank-deficient-B", _plant(B=[[1.0, 1.0], [1.0, 1.0]]), r"rank deficient.*rank B = 1"),
    ("rank-deficient-C", _plant(C=[[1.0, 1.0], [2.0, 2.0]]), r"rank deficient"),
    ("rank-deficient-B-4", json.dumps({
        "A": [[-1.0, -1, 2, -1], [-1, 1, 1, -2], [-2, -1, 2, 0], [1, -1, -1, 1]],
        "B": [[1.0, -1], [-1, 1], [0, 0], [-1, 1]], "C": [[0.0, 1, 1, 1], [-1, 1, -1, 0]]}),
     r"rank deficient"),
    ("nonzero-D", _plant(D=[[1.0, 0.0], [0.0, 0.0]]), r"strictly proper"),
    ("non-square", _plant(C=[[1.0, 1.0]]), r"square"),
]

ANALYZE_ONLY = [
    ("above-analyze-limit", _plant(A=[[-1.0 if i == j else 0.0 for j in range(31)]
                                      for i in range(31)], B=[[1.0]] * 31, C=[[1.0] * 31]),
     r"31 states.*limit of 30"),
]


def _file_cases():
    cases = []
    for command in ("interactor", "analyze"):
        extra = INTERACTOR_ONLY if command == "interactor" else ANALYZE_ONLY
        for cid, content, match in PLANT_FILES + extra:
            cases.append(pytest.param(command, content, match, id=f"{command}-{cid}",
                                      marks=pytest.mark.fuzz("plant-file")))
    return cases


@pytest.mark.parametrize(("command", "content", "match"), _file_cases())
def test_bad_plant_file_exits_2_naming_the_file(capsys, tmp_path, command, content, match):
    path = tmp_path / "plant.json"
    path.write_text(content)
    status, err = run(capsys, [command, str(path)])
    check_refused(status, err, match)
    assert str(path) in err


@pytest.mark.fuzz("plant-file")
@pytest.mark.parametrize("command", ["interactor", "analyze"])
def test_non_utf8_file_names_the_file(capsys, tmp_path, command):
    path = tmp_path / "latin1.json"
    path.write_bytes('{"A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "name": "é"}'.encode("latin-1"))
    status, err = run(capsys, [command, str(path)])
    check_refused(status, err, r"not UTF-8.*0xe9")
    assert str(path) in err


@pytest.mark.fuzz("plant-file")
@pytest.mark.parametrize("command", ["interactor", "analyze"])
def test_oversized_file_is_refused_before_reading(capsys, tmp_path, command):
    path = tmp_path / "huge.json"
    with open(path, "wb") as f:                     # sparse: no data is written or read
        f.truncate(65 * 2**20)
    status, err = run(capsys, [command, str(path)])
    check_refused(status, err, r"bytes, above the limit")


@pytest.mark.fuzz("plant-file")
@pytest.mark.parametrize("command", ["interactor", "analyze"])
def test_directory_as_plant_file(capsys, tmp_path, command):
    status, err = run(capsys, [command, str(tmp_path)])
    check_refused(status, err, r"cannot read plant file")


@pytest.mark.fuzz("plant-file")
@pytest.mark.parametrize("command", ["interactor", "analyze"])
def test_dt_on_a_discrete_file_with_another_period(capsys, tmp_path, command):
    path = tmp_path / "discrete.json"
    path.write_text(_plant(A=[[0.5, 0.0], [0.0, 0.2]], dt=0.1))
    status, err = run(capsys, [command, str(path), "--dt", "0.2"])
    check_refused(status, err, r"already discrete with dt = 0\.1; --dt 0\.2")


# --------------------------------------------------------------------------------------------
# real processes (started together, checked one item each)

SUBPROCESS_CASES = {
    "interactor-NaN-file": (["interactor", "{nan_file}"], r"A must be finite"),
    "run-robot-add-gamma-x": (["run", "robot-add", "--gamma", "x"], r"--gamma.*'x'"),
    "analyze-dt-nan": (["analyze", "aircraft", "--dt=nan"], r"--dt.*nan"),
}


@pytest.fixture(scope="module")
def subprocess_results(tmp_path_factory):
    nan_file = tmp_path_factory.mktemp("plant") / "nan.json"
    nan_file.write_text(_raw("[[NaN, 0.0], [0.0, -2.0]]"))
    procs = {}
    for cid, (argv, _) in SUBPROCESS_CASES.items():
        args = [a.format(nan_file=nan_file) for a in argv]
        procs[cid] = subprocess.Popen(
            [sys.executable, "-m", "adaptctl.cli", *args], cwd=ROOT, text=True,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    results = {}
    for cid, proc in procs.items():
        out, err = proc.communicate(timeout=300)
        results[cid] = (proc.returncode, out, err)
    return results


@pytest.mark.parametrize("cid", [pytest.param(c, id=c, marks=pytest.mark.fuzz("cli-subprocess"))
                                 for c in SUBPROCESS_CASES])
def test_real_process_exits_2_with_one_line(subprocess_results, cid):
    status, out, err = subprocess_results[cid]
    assert out == ""
    check_refused(status, err, SUBPROCESS_CASES[cid][1])
