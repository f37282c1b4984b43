"""``adaptctl report OUTDIR``: run every reference scenario and write an HTML report."""

from __future__ import annotations

import argparse
from pathlib import Path

import adaptctl.scenarios as registry
from adaptctl.argtypes import positive_float
from adaptctl.report import render_report

_EPILOG = """\
examples:
  adaptctl report report/                          every scenario, report defaults
  adaptctl report /tmp/quick --t-final 2           every scenario, 2 s horizons
  adaptctl report /tmp/one --only interactor       just the named scenario(s)

OUTDIR receives index.html (open it in a browser), metrics.json and one folder of PNG
figures per scenario. The report is written next to OUTDIR and renamed into place once
complete: an interrupted run (Ctrl-C) leaves the previous report as it was. OUTDIR must be
new, empty or a previous report. The exit status is 1 if any scenario failed (it is shown
as failed in the report, with its message), 2 for bad arguments or an unwritable OUTDIR,
130 when interrupted.
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``report`` subcommand."""
    parser = sub.add_parser(
        "report",
        help="run every reference scenario and write an HTML report with plots",
        description="Run the reference scenarios and write OUTDIR/index.html (tables of\n"
        "metrics, PNG figures, the paper equations each scenario exercises) and\n"
        "OUTDIR/metrics.json (every scenario's metrics, as `adaptctl run NAME --json`).",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("outdir", type=Path, metavar="OUTDIR",
                        help="directory for the report (created if needed)")
    parser.add_argument("--t-final", type=positive_float, default=None, metavar="T",
                        help="horizon in seconds for every simulated scenario "
                        "(default: each scenario's report horizon)")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME",
                        choices=list(registry.scenarios()),
                        help="run only these scenarios (default: all)")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress bar on standard error (default: only on a terminal)")
    parser.set_defaults(func=_report)


def _report(args: argparse.Namespace) -> int:
    report = render_report(args.outdir, names=args.only, t_final=args.t_final,
                           progress=args.progress)
    for record in report.failed:
        print(f"scenario {record.name} failed: {record.error}")
    print(f"report written to {report.index} "
          f"({len(report.records) - len(report.failed)} of {len(report.records)} scenarios ok)")
    return 0 if report.ok else 1
