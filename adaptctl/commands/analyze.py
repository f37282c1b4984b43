"""``adaptctl analyze``: H-infinity certificate, singular values and loop margins of a loop.

For ``aircraft`` (or a square JSON plant with stable zeros) the analysed system is the nominal
output-tracking closed loop ``u = K_1*' x + K_2* r`` of Tao & Burkholder (2011), eqs. (56)-(57),
from ``r`` to ``y`` (it equals the reference model ``W_m = xi_m^-1``).  Its loop margins are
taken with the loop broken at the plant input ``u``: ``L(s) = -K_1*' (sI - A)^-1 B``, one
actuator channel at a time with the other channel(s) closed.  A plant without a nominal design
(non-square, non-minimum-phase, ...) is analysed open loop, without margins.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import control
import numpy as np

from adaptctl.analysis import (
    hinf_bound,
    loop_margins,
    plot_singular_values,
    singular_values,
    state_feedback_loop,
)
from adaptctl.analysis.errors import CertificateError
from adaptctl.analysis.signals import vector_names
from adaptctl.argtypes import sampling_period
from adaptctl.mrac import output_tracking_gains
from adaptctl.plantfile import load_plant

#: Largest plant ``adaptctl analyze`` accepts: the bounded-real LMI has ``n (n + 1) / 2``
#: unknowns, and its time and memory grow steeply (``benchmarks/size_limits.py``: about 10 s at
#: 30 states, over a minute at 40, 1.3 GB at 60); larger plants are refused before the file's
#: matrices are converted.
MAX_STATES = 30

BREAK_POINT = ("plant input u, loop-at-a-time (one channel broken, the others closed), "
               "L(s) = -K1' (sI - A)^-1 B")


def nominal_closed_loop(
    plant: control.StateSpace,
) -> tuple[control.StateSpace, np.ndarray, np.ndarray]:
    """Closed loop ``r -> y`` of ``u = K1' x + K2 r`` (Tao & Burkholder (2011), eqs. (56)-(57)).

    Returns ``(closed_loop, K1, K2)``; raises ``ValueError`` when the plant has no nominal
    design (non-square, improper, rank-deficient or with unstable zeros).

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> closed, K1, K2 = nominal_closed_loop(aircraft_lateral())
    >>> closed.input_labels, closed.output_labels, K1.shape
    (['r[0]', 'r[1]'], ['phi', 'psi'], (5, 2))
    """
    K1, K2 = output_tracking_gains(plant)
    closed = control.ss(
        plant.A + plant.B @ K1.T, plant.B @ K2, plant.C, np.zeros((plant.noutputs, plant.ninputs)),
        plant.dt, inputs=vector_names("r", plant.ninputs),
        outputs=list(plant.output_labels), states=list(plant.state_labels),
        name=f"{plant.name}_nominal",
    )
    return closed, K1, K2


def _finite(value):
    """JSON-safe float: ``None`` for inf/nan (infinite margin or no crossover)."""
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    value = float(value)
    return value if math.isfinite(value) else None


def analyze_report(plant: control.StateSpace) -> tuple[dict, list[control.StateSpace]]:
    """Everything ``adaptctl analyze`` prints (JSON-serialisable) and the systems to plot.

    Examples
    --------
    Unstable plant ``1/(s - 1)``: the nominal loop ``u = -2 x + r`` gives ``W_m = 1/(s + 1)``
    (norm 1) and the loop ``L = 2/(s - 1)`` at the plant input has a 60 deg phase margin.

    >>> import control
    >>> report, systems = analyze_report(control.ss([[1.0]], [[1.0]], [[1.0]], 0, name="G"))
    >>> report["hinf"]["status"], round(report["hinf"]["gamma"], 5)
    ('certified', 1.0)
    >>> [round(c["phase_margin_deg"], 6) for c in report["loop_margins"]["channels"]]
    [60.0]
    """
    report: dict = {
        "plant": plant.name,
        "states": plant.nstates,
        "inputs": list(plant.input_labels),
        "outputs": list(plant.output_labels),
        "dt": plant.dt if plant.isdtime(strict=True) else 0,
    }
    try:
        system, K1, K2 = nominal_closed_loop(plant)
        report["analysed"] = "nominal output-tracking closed loop r -> y, u = K1' x + K2 r"
        report["K1"] = K1.tolist()
        report["K2"] = K2.tolist()
        poles = np.linalg.eigvals(system.A)
        report["closed_loop_poles"] = [[float(p.real), float(p.imag)] for p in poles]
    except ValueError as exc:
        system, K1 = plant, None
        report["analysed"] = "open-loop plant (no nominal design)"
        report["nominal_design_error"] = str(exc)

    try:
        res = hinf_bound(system)
        report["hinf"] = {
            "status": "certified", "gamma": res.gamma, "gamma_lower": res.gamma_lower,
            "relative_gap": res.relative_gap, "omega_peak": _finite(res.omega_peak),
            "solver": res.solver, "solver_status": res.status, "sdp_status": res.sdp_status,
            "gamma_sdp": res.gamma_sdp, "witness": res.witness, "form": res.form,
            "lmi_max_eig": res.lmi_max_eig, "p_min_eig": res.p_min_eig,
        }
    except CertificateError as exc:
        report["hinf"] = {"status": "refused", "reason": str(exc)}

    sv = singular_values(system)
    peak_w = report["hinf"].get("omega_peak")
    if peak_w is not None and not (system.isdtime(strict=True) and system.dt is True):
        # the grid plus the certified peak frequency (the peak may fall between grid points)
        sv = singular_values(system, np.union1d(sv.omega, [peak_w]))
    report["singular_values"] = {
        "peak": sv.peak, "peak_db": 20 * math.log10(sv.peak) if sv.peak > 0 else None,
        "omega_peak": sv.omega_peak,
        "omega_range": [float(sv.omega[0]), float(sv.omega[-1])],
    }

    if K1 is None:
        report["loop_margins"] = None
    else:
        margins = loop_margins(state_feedback_loop(plant, K1))
        report["loop_margins"] = {
            "broken_at": BREAK_POINT,
            "channels": [{k: (_finite(v) if isinstance(v, float | list) else v)
                          for k, v in m.as_dict().items()} for m in margins],
        }
    systems = [system] if system is plant else [system, plant]
    return report, systems


def _num(value, fmt: str = ".6g", none: str = "inf") -> str:
    return none if value is None else format(value, fmt)


def format_report(report: dict) -> str:
    """Plain-text rendering of :func:`analyze_report`."""
    kind = f"discrete, dt={report['dt']}" if report["dt"] else "continuous"
    lines = [f"plant: {report['plant']} ({report['states']} states, inputs "
             f"{', '.join(report['inputs'])}; outputs {', '.join(report['outputs'])}; {kind})",
             f"analysed: {report['analysed']}"]
    if "nominal_design_error" in report:
        lines.append(f"  (no nominal design: {report['nominal_design_error']})")
    h = report["hinf"]
    if h["status"] == "certified":
        lines.append(
            f"H-infinity bound: ||G||_inf <= {h['gamma']:.8g}  [certified: bounded-real LMI, "
            f"{h['solver']} {h['solver_status']}, witness {h['witness']}, "
            f"max LMI eigenvalue {h['lmi_max_eig']:.3g}]")
        lines.append(f"  attained {h['gamma_lower']:.8g} at w = {_num(h['omega_peak'], '.4g')}"
                     f" rad/s (relative gap {h['relative_gap']:.2g})")
    else:
        lines.append(f"H-infinity bound: not certified ({h['reason']})")
    s = report["singular_values"]
    lines.append(f"singular-value peak: {s['peak']:.6g} ({_num(s['peak_db'], '.3f', '-inf')} dB)"
                 f" at w = {s['omega_peak']:.4g} rad/s on [{s['omega_range'][0]:.3g}, "
                 f"{s['omega_range'][1]:.3g}]")
    lm = report["loop_margins"]
    if lm is None:
        lines.append("loop margins: none (no nominal feedback loop)")
    else:
        lines.append(f"loop margins (broken at the {lm['broken_at']}):")
        for c in lm["channels"]:
            gm = "inf" if c["gain_margin"] is None else (
                f"{c['gain_margin']:.4g} ({c['gain_margin_db']:.2f} dB) at "
                f"{_num(c['omega_gain_margin'], '.4g', 'nan')} rad/s")
            pm = "inf" if c["phase_margin_deg"] is None else (
                f"{c['phase_margin_deg']:.2f} deg at {_num(c['omega_phase_margin'], '.4g')} rad/s")
            extra = ""
            if c["unstable_poles"]:
                gms = ", ".join(_num(g, ".4g") for g in c["gain_margins"])
                extra = (f"; loop open-loop unstable ({c['unstable_poles']} poles), "
                         f"gain crossings {gms}")
            lines.append(f"  {c['name']}: GM {gm}; PM {pm}; stability margin "
                         f"{_num(c['stability_margin'], '.4g')}{extra}")
    for path in report.get("plots", []):
        lines.append(f"wrote {path}")
    return "\n".join(lines)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``analyze`` subcommand."""
    p = sub.add_parser(
        "analyze",
        help="H-infinity certificate, singular values and loop margins of the nominal loop",
        description="Certified H-infinity bound (bounded-real LMI), singular-value peak and "
        "loop-at-a-time margins (broken at the plant input) of the nominal output-tracking "
        "closed loop of Tao & Burkholder (2011), eqs. (56)-(57); a plant without a nominal "
        f"design is analysed open loop. Plants above {MAX_STATES} states are refused.",
        epilog="examples: adaptctl analyze aircraft --json;  adaptctl analyze plant.json "
        "--plot out  (plant.json: {\"A\":..,\"B\":..,\"C\":..,\"dt\":0})",
    )
    p.add_argument("plant", nargs="?", default="aircraft",
                   help="'aircraft' (747 lateral, y=[phi, psi]) or a JSON plant file")
    p.add_argument("--json", action="store_true", help="print JSON (null = infinite/undefined)")
    p.add_argument("--plot", type=Path, default=None, metavar="DIR",
                   help="write the singular-value plot singular_values.png into DIR")
    p.add_argument("--dt", type=sampling_period, default=None,
                   help="sampling period of a zero-order-hold discretisation of the plant "
                   "(any continuous plant; a discrete plant file accepts only its own period)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    plant = load_plant(args.plant, dt=args.dt, max_states=MAX_STATES)
    report, systems = analyze_report(plant)
    if args.plot is not None:
        args.plot.mkdir(parents=True, exist_ok=True)
        path = args.plot / "singular_values.png"
        labels = [report["analysed"].split(",")[0]] + (["open-loop plant"] if len(systems) > 1
                                                         else [])
        plot_singular_values(systems, path=path, labels=labels,
                             title=f"singular values: {plant.name}")
        report["plots"] = [str(path)]
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return 0
