"""What a report run records: one :class:`ScenarioRecord` per scenario, and the :class:`Report`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["INDEX_FILE", "METRICS_FILE", "Report", "ScenarioRecord"]

METRICS_FILE = "metrics.json"
INDEX_FILE = "index.html"


@dataclass
class ScenarioRecord:
    """Outcome of one scenario in the report.

    Attributes
    ----------
    name, summary, papers : str
        From the :class:`~adaptctl.scenarios.Scenario`.
    options : dict
        Keyword arguments the scenario's ``run`` was called with.
    status : str
        ``"ok"`` or ``"failed"``.
    metrics : dict or None
        The result's metrics (``None`` if the scenario failed before producing them).
    text : str
        The result's human-readable summary.
    plots : list of str
        Figures, as POSIX paths relative to the report directory.
    error : str or None
        ``"ExceptionType: message"`` of a failed scenario.
    warnings : list of str
        Distinct warnings the run and the plotting emitted (``"Category: message"``).
    seconds : float
        Wall-clock time of the run and the plotting.
    """

    name: str
    summary: str
    papers: str
    options: dict[str, Any]
    status: str = "ok"
    metrics: dict[str, Any] | None = None
    text: str = ""
    plots: list[str] = field(default_factory=list)
    error: str | None = None
    warnings: list[str] = field(default_factory=list)
    seconds: float = 0.0

    def as_json(self) -> dict[str, Any]:
        """The record as stored in ``metrics.json``."""
        return {
            "status": self.status,
            "summary": self.summary,
            "papers": self.papers,
            "options": self.options,
            "metrics": self.metrics,
            "plots": self.plots,
            "error": self.error,
            "warnings": self.warnings,
            "seconds": round(self.seconds, 3),
        }


@dataclass
class Report:
    """A rendered report: where it is and what each scenario gave."""

    outdir: Path
    records: list[ScenarioRecord]

    @property
    def index(self) -> Path:
        """Path of ``index.html``."""
        return self.outdir / INDEX_FILE

    @property
    def metrics_path(self) -> Path:
        """Path of ``metrics.json``."""
        return self.outdir / METRICS_FILE

    @property
    def failed(self) -> list[ScenarioRecord]:
        """The records of the scenarios that raised."""
        return [r for r in self.records if r.status != "ok"]

    @property
    def ok(self) -> bool:
        """True when every scenario ran."""
        return not self.failed
