"""Every reference scenario's ``--json`` metrics agree with a committed snapshot.

The snapshot ``scenario_metrics.json`` was written by this module (``python
tests/app/test_scenario_snapshots.py``) before a restructuring of the library; a refactoring
that changes a scenario's numbers beyond round-off fails here. Horizons are short so the whole
check stays cheap; each one still runs the scenario's adaptive loops past their transients.
"""

from __future__ import annotations

import io
import json
import math
import sys
from contextlib import redirect_stdout
from pathlib import Path

import pytest

from adaptctl.cli import main

SNAPSHOT = Path(__file__).with_name("scenario_metrics.json")

#: command-line arguments of each snapshot run
RUNS = {
    "interactor": [],
    "aircraft-mrac": ["--t-final", "10"],
    "aircraft-mrac-discrete": ["--t-final", "10"],
    "aircraft-mrac-campaign": ["--samples", "2", "--t-final", "10"],
    "aircraft-state-tracking": ["--t-final", "10"],
    "robot-add": ["--t-final", "3"],
    "dae-add": ["--t-final", "3"],
}

RTOL, ATOL = 1e-9, 1e-12


def run_metrics(name: str) -> dict:
    """The metrics ``adaptctl run NAME --json`` prints."""
    out = io.StringIO()
    with redirect_stdout(out):
        status = main(["run", name, "--json", *RUNS[name]])
    assert status == 0, out.getvalue()
    return json.loads(out.getvalue())


def differences(got, want, path: str = "$") -> list[str]:
    """Paths where ``got`` and ``want`` differ beyond round-off (floats) or exactly (others)."""
    if isinstance(want, dict):
        if not isinstance(got, dict) or set(got) != set(want):
            return [f"{path}: keys {sorted(got) if isinstance(got, dict) else got!r} "
                    f"!= {sorted(want)}"]
        return [d for k in want for d in differences(got[k], want[k], f"{path}.{k}")]
    if isinstance(want, list):
        if not isinstance(got, list) or len(got) != len(want):
            return [f"{path}: {got!r} != {want!r}"]
        return [d for i, (g, w) in enumerate(zip(got, want, strict=True))
                for d in differences(g, w, f"{path}[{i}]")]
    if isinstance(want, float) and not isinstance(got, bool) and isinstance(got, int | float):
        if math.isclose(got, want, rel_tol=RTOL, abs_tol=ATOL):
            return []
        return [f"{path}: {got!r} != {want!r}"]
    return [] if got == want else [f"{path}: {got!r} != {want!r}"]


def test_snapshot_covers_every_scenario():
    from adaptctl.scenarios import scenarios

    assert set(json.loads(SNAPSHOT.read_text())) == set(scenarios()) == set(RUNS)


@pytest.mark.parametrize("name", sorted(RUNS))
def test_scenario_metrics_match_snapshot(name):
    want = json.loads(SNAPSHOT.read_text())[name]
    assert differences(run_metrics(name), want) == []


def test_differences_catches_a_changed_number():
    want = {"a": [1.0, {"b": 2.0}], "ok": True}
    assert differences({"a": [1.0, {"b": 2.0 + 1e-13}], "ok": True}, want) == []
    assert differences({"a": [1.0, {"b": 2.001}], "ok": True}, want) == ["$.a[1].b: 2.001 != 2.0"]
    assert differences({"a": [1.0, {"b": 2.0}], "ok": False}, want) == ["$.ok: False != True"]


if __name__ == "__main__":
    SNAPSHOT.write_text(json.dumps({name: run_metrics(name) for name in RUNS}, indent=1) + "\n")
    print(f"wrote {SNAPSHOT}", file=sys.stderr)
