"""The report's ``metrics.json``: every scenario's record, with the versions it ran with."""

from __future__ import annotations

import json
import platform
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import adaptctl
from adaptctl.report.records import Report, ScenarioRecord  # noqa: F401 (in the doctest)

__all__ = ["write_metrics"]


def _json_default(value: Any) -> Any:
    """JSON fallback for numpy scalars and arrays (``tolist``) and paths."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"metric value of type {type(value).__name__} is not JSON-serialisable")


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value, default=_json_default))


def _versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {"adaptctl": adaptctl.__version__, "python": platform.python_version()}
    for dist in ("control", "numpy", "scipy", "cvxpy", "matplotlib"):
        try:
            out[dist] = version(dist)
        except PackageNotFoundError:
            out[dist] = "not installed"
    return out


def write_metrics(report: Report, t_final: float | None = None) -> Path:
    """Write ``metrics.json``: ``{"generated", "versions", "t_final", "scenarios": {name: ...}}``.

    Each scenario entry holds ``status``, ``summary``, ``papers``, ``options``, ``metrics`` (the
    ``adaptctl run NAME --json`` payload), ``plots``, ``error``, ``warnings`` and ``seconds``.
    Numpy scalars and arrays in the metrics are written as numbers and lists.

    Examples
    --------
    >>> import json, tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     rec = ScenarioRecord("demo", "a demo", "eq. (1)", {"t_final": 2.0},
    ...                          metrics={"scenario": "demo", "rms": 0.25})
    ...     path = write_metrics(Report(Path(tmp), [rec]))
    ...     data = json.loads(path.read_text())
    >>> data["scenarios"]["demo"]["metrics"], data["scenarios"]["demo"]["status"]
    ({'scenario': 'demo', 'rms': 0.25}, 'ok')
    """
    payload = {
        "generated": datetime.now(UTC).isoformat(timespec="seconds"),
        "versions": _versions(),
        "t_final": t_final,
        "scenarios": {r.name: r.as_json() for r in report.records},
    }
    report.metrics_path.write_text(
        json.dumps(payload, indent=2, default=_json_default) + "\n", encoding="utf-8"
    )
    return report.metrics_path
