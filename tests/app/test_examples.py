"""Every script in examples/ runs to completion with a short horizon.

The scripts are started together (each in its own interpreter, as a user runs them) and each
test waits for its own, so the examples run side by side instead of one after the other.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def launched(tmp_path_factory):
    """Start every example with ADAPTCTL_EXAMPLE_SHORT=1; ``{name: (process, workdir)}``."""
    runs = {}
    for script in EXAMPLES:
        workdir = tmp_path_factory.mktemp(script.stem)
        env = {
            **os.environ,
            "ADAPTCTL_EXAMPLE_SHORT": "1",
            "ADAPTCTL_EXAMPLE_OUTDIR": str(workdir),
            "MPLBACKEND": "Agg",
            "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
        }
        out = open(workdir / "stdout.txt", "w")  # closed after the wait
        err = open(workdir / "stderr.txt", "w")
        proc = subprocess.Popen([sys.executable, str(script)], cwd=workdir, env=env,
                                stdout=out, stderr=err, stdin=subprocess.DEVNULL)
        runs[script.name] = (proc, workdir, out, err)
    yield runs
    for proc, _, out, err in runs.values():
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        out.close()
        err.close()


def test_examples_present():
    names = {p.name for p in EXAMPLES}
    assert {"interactor_user_plant.py", "aircraft_mrac.py", "certificate.py",
            "robot_add.py", "mrac_user_plant.py"} <= names


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs_short(script, launched):
    proc, workdir, out, err = launched[script.name]
    status = proc.wait(timeout=600)
    out.close()
    err.close()
    stdout = (workdir / "stdout.txt").read_text()
    stderr = (workdir / "stderr.txt").read_text()
    assert status == 0, f"{script.name} failed:\n{stdout}\n{stderr}"
    assert stdout.strip(), f"{script.name} printed nothing"
    assert "Traceback" not in stderr
    # the figures go to the directory the example was given, and are PNGs
    figures = list(workdir.glob("*.png"))
    assert figures, f"{script.name} wrote no figure into ADAPTCTL_EXAMPLE_OUTDIR"
    for figure in figures:
        assert figure.read_bytes()[:8] == PNG_SIGNATURE
