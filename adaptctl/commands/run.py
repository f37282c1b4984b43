"""``adaptctl run NAME``: run one reference scenario."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from adaptctl.argtypes import positive_float
from adaptctl.scenarios import scenarios


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``run`` subcommand with one sub-subcommand per scenario."""
    parser = sub.add_parser(
        "run",
        help="run a reference scenario",
        description="Run one reference scenario and print its metrics.",
        epilog="example: adaptctl run interactor --json",
    )
    names = parser.add_subparsers(dest="scenario", metavar="NAME")
    for scenario in scenarios().values():
        p = names.add_parser(
            scenario.name,
            help=scenario.summary,
            description=scenario.summary,
            epilog=f"example: adaptctl run {scenario.name} --json",
        )
        p.add_argument("--json", action="store_true", help="print the metrics as JSON")
        p.add_argument("--t-final", type=positive_float, default=None, metavar="T",
                       help="simulation horizon in seconds (scenario default if omitted)")
        p.add_argument("--plot", type=Path, default=None, metavar="DIR",
                       help="write PNG plots into DIR")
        if scenario.add_arguments is not None:
            scenario.add_arguments(p)
        p.set_defaults(func=_run, scenario_obj=scenario)
    parser.set_defaults(func=lambda args: parser.error("choose a scenario NAME") or 2)


def _run(args: argparse.Namespace) -> int:
    scenario = args.scenario_obj
    options = {
        k: v for k, v in vars(args).items()
        if k not in {"func", "scenario_obj", "scenario", "command", "json", "plot", "debug"}
    }
    if options.get("t_final") is None:
        options.pop("t_final", None)
    result = scenario.run(**options)
    if args.json:
        print(json.dumps(result.metrics, indent=2))
    else:
        print(result.summary)
    if args.plot is not None:
        if result.plot is None:
            print(f"scenario {scenario.name} has no plots")
        else:
            args.plot.mkdir(parents=True, exist_ok=True)
            for path in result.plot(args.plot):
                if not args.json:
                    print(f"wrote {path}")
    return 0
