"""Every script in examples/ runs to completion with a short horizon."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def test_examples_present():
    names = {p.name for p in EXAMPLES}
    assert {"interactor_user_plant.py", "certificate.py", "robot_add.py"} <= names


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs_short(script, tmp_path):
    env = {
        **os.environ,
        "ADAPTCTL_EXAMPLE_SHORT": "1",
        "ADAPTCTL_EXAMPLE_OUTDIR": str(tmp_path),
        "MPLBACKEND": "Agg",
        "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
    }
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"{script.name} failed:\n{done.stdout}\n{done.stderr}"
    assert done.stdout.strip(), f"{script.name} printed nothing"
    assert "Traceback" not in done.stderr
    # figures, if any, go to the directory the example was given, and are PNGs
    for figure in tmp_path.glob("*.png"):
        assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
