"""``adaptctl design PLANT``: an output-tracking MRAC design for a user's nominal model.

Builds :func:`adaptctl.mrac.design_mrac` from the nominal model in ``PLANT`` (a JSON plant file, or
``aircraft``), prints the design (output order, interactor degrees, ``W_m``, ``K_p``, signs of
``d*_i``, gains, bounds, scales) and simulates it on the nominal model with the chosen actuator
nonlinearity, next to the same adaptive controller without inverse.

The simulated actuator is the family's representative one
(:attr:`adaptctl.blocks.NonlinearityFamily.example`) on every channel, ``W`` = ``--width``,
default ``u_s / 10`` with ``u_s`` the design's command scale: dead-zone ``m_r = 0.9``,
``m_l = 1.1``, ``b_r = W``, ``b_l = -0.8 W``; backlash ``m = 0.9``, ``c_r = W``,
``c_l = -0.8 W``; hysteresis ``m = 0.9``, ``m_t = 0.3``, ``c_r = W``, ``c_l = -0.8 W``.
The reference makes ``y_m`` a sum of two sinusoids per output of amplitude ``--signal-scale``
at ``0.3 a .. 1.1 a`` rad/s, switched on smoothly.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from adaptctl.analysis.errors import AdaptctlError
from adaptctl.argtypes import nonnegative_float, positive_float, sampling_period
from adaptctl.blocks import FAMILIES, family
from adaptctl.mrac import design_mrac, simulate_loop
from adaptctl.plantfile import load_plant

__all__ = ["register", "design_report", "simulate_design"]


def _actuator(kind: str, M: int, W: float, dt):
    """The family's representative actuator of size ``W`` on each of the ``M`` channels."""
    fam = family(kind)
    params = {key: [value] * M for key, value in fam.example(W).items()}
    return fam.system(**params, dt=dt, name="actuator")


def _reference(timepts: np.ndarray, M: int, a: float, scale: float, gain: float) -> np.ndarray:
    t = np.asarray(timepts, dtype=float)
    rows = [np.sin((0.3 + 0.2 * i) * a * t) * 0.6 + 0.4 * np.sin((1.1 - 0.15 * i) * a * t + i)
            for i in range(M)]
    onset = (1.0 - np.exp(-t * a / 2)) ** 2
    return gain * scale * onset * np.vstack(rows)


def simulate_design(plant, design, kind: str, *, t_final: float, width: float):
    """Simulate ``design`` (and the design without inverse) on ``plant`` with the actuator.

    Returns a dict of metrics per design and the responses.
    """
    M = plant.ninputs
    dt = design.dt or 0
    step = dt if dt else min(0.02, 0.05 / design.a)
    timepts = np.arange(0.0, t_final + step / 2, step)
    gain = 1.0 / float(np.real(design.reference_model(1.0 if dt else 0.0)[0, 0]))
    r = _reference(timepts, M, design.a, design.scales["y"], gain)
    others = {"adaptive_inverse": design}
    if kind is not None:
        others["no_inverse"] = design_mrac(
            plant, method=design.method, a=design.a, output_order=list(design.output_order),
            signal_scale=design.scales["y"])
    out, responses = {}, {}
    for name, des in others.items():
        nl = None if kind is None else _actuator(kind, M, width, dt)
        resp = simulate_loop(des.closed_loop(plant, nl), timepts, r,
                             step=None if dt else step)
        e = resp.outputs[[resp.output_labels.index(f"e[{i}]") for i in range(M)]]
        v = resp.outputs[[resp.output_labels.index(f"v[{i}]") for i in range(M)]]
        sq = np.sum(e**2, axis=0)
        k = int(0.8 * (timepts.size - 1))
        m = {"rms_error": float(np.sqrt(np.mean(sq))),
             "rms_error_final": float(np.sqrt(np.mean(sq[k:]))),
             "max_abs_v": float(np.abs(v).max())}
        if des.inverse is not None:
            m["estimates_final"] = resp.outputs[[i for i, s in enumerate(resp.output_labels)
                                                 if s.startswith("thetaN[")], -1].tolist()
        out[name] = m
        responses[name] = resp
    return out, responses


def design_report(design) -> str:
    """Plain-text rendering of :meth:`adaptctl.mrac.MRACDesign.summary`."""
    s = design.summary()

    def arr(v) -> str:
        return np.array2string(np.asarray(v, dtype=float), precision=4, suppress_small=True,
                               max_line_width=96)

    lines = [f"method {s['method']}, nonlinearity {s['nonlinearity']}, "
             f"{'discrete dt = ' + str(s['dt']) if s['dt'] else 'continuous'}",
             f"outputs (design order): {s['outputs']}"]
    if s["order_scores"]:
        lines.append("output-order scores min|d_i|/||K_p||: " + ", ".join(
            f"[{k}] {v:.3g}" for k, v in s["order_scores"].items()))
    lines += [f"interactor degrees: {s['interactor_degrees']} (diagonal: {s['diagonal']}), "
              f"a = {s['a']:.4g}",
              f"W_m: {s['W_m']}", "K_p =", arr(s["Kp"]),
              f"signs of d*_i: {s['signs']}",
              f"scales: y {s['scales']['y']:.3g}, u {s['scales']['u']:.3g}, "
              f"x {s['scales']['x']:.3g}, m^2 {s['scales']['m2']:.3g}",
              f"adaptation rates: inverse {s['gains']['inverse_rate']:.3g}/s, controller "
              f"{s['gains']['theta_rate']:.3g}/s; gamma_d {s['gains']['d']}, gamma_L "
              f"{s['gains']['L']}, Gamma_P {s['gains']['P']}",
              f"filters f_i: {s['gains']['filters']}"]
    nz = s["gains"].get("normalisation")
    if nz:
        lines.append(f"normalisation: one weighted m_i^2 per row (step {s['gains']['step']:g}, "
                     f"m2_floor {s['gains']['m2_floor']:g}); constants c_i {arr(nz['constant'])}")
    if s["gains"].get("adaptation") == "least_squares":
        lines.append(f"adaptation: least squares per row, G_i(0) = diag(Gamma_i), information "
                     f"rate {s['gains']['information_rate']:.3g} w^G_i up to "
                     f"{s['gains']['information_cap']:g}")
    for i, g in enumerate(s["gains"]["Gamma"]):
        lines.append(f"Gamma_{i}: {arr(g)}")
    b = s["bounds"]
    if b.get("inverse"):
        lines += ["inverse bounds lower:", arr(b["inverse"][0]), "inverse bounds upper:",
                  arr(b["inverse"][1])]
    lines += [f"d bounds: {arr(b['d'][0])} .. {arr(b['d'][1])}"]
    if b.get("d0") is not None:
        lines.append(f"d0: {arr(b['d0'])}")
    if b.get("P") is not None:
        lines.append(f"eigenvalue bounds of P: {b['P']}")
    return "\n".join(lines)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``design`` subcommand."""
    p = sub.add_parser(
        "design",
        help="MRAC design (LDU/SDU, adaptive inverse) for a nominal plant, simulated on it",
        description="Output-tracking MRAC with an adaptive actuator inverse designed from a "
        "nominal model (Tao & Burkholder 2011, Section III): prints the design and simulates "
        "it on the nominal model with the chosen actuator nonlinearity.",
        epilog="example: adaptctl design plant.json --nonlinearity deadzone --method ldu --json",
    )
    p.add_argument("plant", help="'aircraft' (747 lateral, y=[phi, psi]) or a JSON plant file")
    p.add_argument("--nonlinearity", choices=(*FAMILIES, "none"),
                   default="deadzone", help="actuator nonlinearity form (default deadzone)")
    p.add_argument("--method", choices=("ldu", "sdu"), default="ldu",
                   help="decomposition of K_p (default ldu)")
    p.add_argument("--output-order", choices=("auto", "given"), default="auto",
                   help="choose the output order (auto) or keep the file's (default auto)")
    p.add_argument("--a", type=lambda text: positive_float(text, what="a"),
                   default=None, help="reference-model shift a")
    p.add_argument("--signal-scale", type=lambda text: positive_float(text, what="signal_scale"),
                   default=1.0, metavar="S",
                   help="expected output amplitude (default 1)")
    p.add_argument("--width", type=lambda text: positive_float(text, what="width"),
                   default=None, metavar="W",
                   help="half-width of the simulated nonlinearity (default u_s/10)")
    p.add_argument("--t-final", type=lambda text: nonnegative_float(text, what="t_final"),
                   default=None, metavar="T",
                   help="simulation horizon (default 40/a s; 0 skips the simulation)")
    p.add_argument("--dt", type=sampling_period, default=None,
                   help="for 'aircraft': zero-order-hold sampling period")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--plot", type=Path, default=None, metavar="DIR",
                   help="write PNG plots of the simulation into DIR")
    p.set_defaults(func=_run)


def _plot(responses, outdir: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    first = next(iter(responses.values()))
    M = sum(1 for s in first.output_labels if s.startswith("y_m["))
    for sig, title in (("y", "Outputs and reference-model outputs"), ("e", "Tracking errors")):
        fig, axes = plt.subplots(M, 1, figsize=(7, 2.2 * M + 0.5), sharex=True, squeeze=False)
        for i, ax in enumerate(axes[:, 0]):
            if sig == "y":
                ax.plot(first.time, first.outputs[first.output_labels.index(f"y_m[{i}]")],
                        "k:", label="y_m")
            for name, resp in responses.items():
                ax.plot(resp.time, resp.outputs[resp.output_labels.index(f"{sig}[{i}]")],
                        label=name)
            ax.set_ylabel(f"{sig}[{i}]")
            ax.grid(True)
        axes[0, 0].legend(fontsize=7)
        axes[0, 0].set_title(title)
        axes[-1, 0].set_xlabel("t [s]")
        fig.tight_layout()
        paths.append(outdir / f"design_{'outputs' if sig == 'y' else 'errors'}.png")
        fig.savefig(paths[-1], dpi=100)
        plt.close(fig)
    return paths


def _run(args: argparse.Namespace) -> int:
    plant = load_plant(args.plant, dt=args.dt)
    kind = None if args.nonlinearity == "none" else args.nonlinearity
    design = design_mrac(plant, method=args.method, nonlinearity=kind, a=args.a,
                         output_order="auto" if args.output_order == "auto" else None,
                         signal_scale=args.signal_scale)
    t_final = 40.0 / design.a if args.t_final is None else float(args.t_final)
    if not (np.isfinite(t_final) and t_final >= 0):
        raise AdaptctlError(f"--t-final must be finite and >= 0, got {args.t_final}")
    width = design.scales["u"] / 10 if args.width is None else float(args.width)
    if not (np.isfinite(width) and width > 0):
        raise AdaptctlError(f"--width must be finite and positive, got {args.width}")
    sim, responses = ({}, {}) if t_final == 0 else simulate_design(
        plant, design, kind, t_final=t_final, width=width)
    if args.json:
        print(json.dumps({"design": design.summary(), "simulation": {
            "t_final": t_final, "width": width, "designs": sim}}, indent=2))
    else:
        print(design_report(design))
        if sim:
            print(f"simulation on the nominal model, {kind or 'linear'} actuator (width "
                  f"{width:.3g}), horizon {t_final:.3g} s:")
            for name, m in sim.items():
                print(f"  {name:18s} rms {m['rms_error']:.3e}  final {m['rms_error_final']:.3e}"
                      f"  max|v| {m['max_abs_v']:.3g}")
    if args.plot is not None and responses:
        for path in _plot(responses, args.plot):
            if not args.json:
                print(f"wrote {path}")
    return 0
