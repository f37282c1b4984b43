"""``adaptctl interactor``: relative degrees, xi_m, K_p and its LDU/SDU for a plant."""

from __future__ import annotations

import argparse
import json

import numpy as np

from adaptctl.analysis.errors import AdaptctlError
from adaptctl.analysis.validation import MAX_STATES
from adaptctl.argtypes import finite_float, sampling_period
from adaptctl.plantfile import load_plant
from adaptctl.scenarios.interactor import interactor_report


def format_report(report: dict) -> str:
    """Plain-text rendering of :func:`interactor_report`."""
    def matrix(m) -> str:
        return np.array2string(np.asarray(m), precision=6, suppress_small=True)

    def diag(values) -> str:
        return "diag(" + ", ".join(f"{v:.6g}" for v in values) + ")"

    lines = [f"relative degrees: {report['relative_degrees']}",
             f"interactor degrees l_i: {report['degrees']}  (diagonal: {report['is_diagonal']})",
             "xi_m(D):"]
    for row in report["xi_m"]:
        lines.append("  [" + ", ".join(row) + "]")
    lines += ["K_p =", matrix(report["Kp"])]
    if report["ldu"] is None:
        lines.append(f"no LDU/SDU: {report['decomposition_error']}")
    else:
        minors = ", ".join(f"{v:.6g}" for v in report["leading_minors"])
        lines += [f"leading minors: {minors}",
                  "LDU: L =", matrix(report["ldu"]["L"]),
                  f"     D* = {diag(report['ldu']['D'])}",
                  "     U =", matrix(report["ldu"]["U"]),
                  "SDU: S =", matrix(report["sdu"]["S"]),
                  f"     D_s = {diag(report['sdu']['Ds'])}",
                  "     U_s =", matrix(report["sdu"]["Us"]),
                  f"cond(S) = {report['cond_S']:.3g}"]
    return "\n".join(lines)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``interactor`` subcommand."""
    p = sub.add_parser(
        "interactor",
        help="interactor matrix, K_p and its LDU/SDU of a plant",
        description="Relative degrees, modified left interactor xi_m(D), high-frequency gain "
        "K_p and its LDU/SDU decompositions (Tao & Burkholder 2011, eqs. (16)-(27)).",
        epilog="examples: adaptctl interactor aircraft --json;  "
        "adaptctl interactor plant.json --a 2  (plant.json: {\"A\":..,\"B\":..,\"C\":..,\"dt\":0})",
    )
    p.add_argument("plant", nargs="?", default="aircraft",
                   help="'aircraft' (747 lateral, y=[phi, psi]) or a JSON plant file")
    p.add_argument("--a", type=finite_float, nargs="+", default=None, metavar="A",
                   help="shift(s) a_i of d_i(D) = (D + a_i)^l_i (default 1 continuous, 0 discrete)")
    p.add_argument("--dt", type=sampling_period, default=None,
                   help="sampling period of a zero-order-hold discretisation of the plant "
                   "(any continuous plant; a discrete plant file accepts only its own period)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    plant = load_plant(args.plant, dt=args.dt, max_states=MAX_STATES)
    a = None if args.a is None else (args.a[0] if len(args.a) == 1 else args.a)
    try:
        report = interactor_report(plant, a=a)
    except AdaptctlError as exc:                 # name the plant the message is about
        raise type(exc)(f"plant {args.plant!r}: {exc}") from None
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return 0
