"""The reference report: every scenario run, tabulated and plotted in one HTML page.

:func:`render_report` runs each :class:`~adaptctl.scenarios.Scenario` of the registry with its
``report_options`` (optionally overridden, e.g. a shorter ``t_final``), lets each result write its
PNG figures into ``OUTDIR/<scenario>/``, and writes

* ``OUTDIR/index.html`` -- a self-contained page (inline style, no script, no network resource)
  with, per scenario, the paper equations it exercises, its options, its metrics as tables and
  its figures, linked relatively;
* ``OUTDIR/metrics.json`` -- every scenario's metrics exactly as ``adaptctl run NAME --json``
  prints them, with the options used, the figures, the run time and the status.

A scenario that raises is recorded as failed, with its message, and the others still run.
The report is written into a staging directory next to ``OUTDIR`` and renamed into place at
the end (:func:`~adaptctl.report.staging.staged_directory`): an interrupted run leaves the
previous report as it was, and ``index.html`` lists exactly the figures beside it.
"""

from adaptctl.report.html import write_html
from adaptctl.report.metrics import write_metrics
from adaptctl.report.records import Report, ScenarioRecord
from adaptctl.report.run import render_report, run_scenario, scenario_options

__all__ = [
    "Report",
    "ScenarioRecord",
    "render_report",
    "run_scenario",
    "scenario_options",
    "write_html",
    "write_metrics",
]
