"""``aircraft-state-tracking``: 747 state tracking designed from a nominal model, run on another.

Tao & Burkholder (2011), eqs. (105)-(118): every design is built by
:func:`adaptctl.mrac.design_state_tracking` from the nominal 747 lateral model
(:func:`adaptctl.plants.aircraft_lateral`, ``y = [psi, phi]``) and simulated on a *different* true
plant, ``adaptctl.plants.perturbed_plant(nominal, model_error, seed=seed, fixed_states=("phi",
"psi"))`` (a seeded relative error of the dynamic rows of ``A`` and of the actuator columns of
``B``; the kinematic rows are exact).  The design never sees the true plant nor the true actuator.

Designs (``--nonlinearity deadzone|backlash|hysteresis``, default ``deadzone``)

* ``adaptive_inverse``: the design with the adaptive inverse of that nonlinearity;
* ``no_inverse``: the adaptive design without inverse (``v = u_d``) on the same actuator;
* ``fixed_nominal``: the nominal matching gains ``K_1, K_2`` (no adaptation, no inverse).

With ``--nonlinearity none`` the actuator is ideal and the designs are ``adaptive`` and
``fixed_nominal``.

True actuators (asymmetric, slopes != 1; override with ``actuator={...}`` in :func:`run`),
channel order (rudder, aileron), in rad:

* dead-zone: ``m_r = (0.85, 1.2)``, ``m_l = (1.15, 0.9)``, ``b_r = (0.04, 0.05)``,
  ``b_l = (-0.06, -0.03)``;
* backlash: ``m = (0.85, 1.2)``, ``c_r = (0.04, 0.03)``, ``c_l = (-0.03, -0.05)``;
* hysteresis: ``m = (0.85, 1.2)``, ``m_t = (0.4, 0.5)``, ``c_r = (0.04, 0.03)``,
  ``c_l = (-0.03, -0.05)``.

Command: two sinusoids per axis (periods 12-27 s, smooth onset) of amplitude 0.02 rad in
heading and roll (``signal_scale`` of the design); fixed-step RK4, 20 ms, output every 50 ms.
The matching condition of the state-tracking design holds for the nominal model but not for
the perturbed one (two surfaces cannot match three perturbed dynamic rows): the JSON reports
the relative unmatched part ``unmatched`` and the least-squares "true" matching parameters are
the reference of ``controller_parameter_error``.

Metrics per design: ``rms_state_error`` and ``rms_state_error_final`` (last 20 %) *per state*,
with units (``v`` in m/s, ``p``, ``r`` in rad/s, ``phi``, ``psi`` in rad; they are not summed),
``rms_output_error_final`` (``|y - y_m|`` over the last 20 %, rad: the figure of merit of the
ratios), ``max_abs_v`` (rad), ``reversals`` (sign changes of the surface command's slope, per
surface), ``bounded``; with an inverse ``truth`` and ``estimates_final`` of the inverse
parameters; for adaptive designs ``controller_parameter_error`` (Euclidean distance of the
controller estimates other than the inverse parameters to the true plant's matching
parameters, at ``start`` and ``end``).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import control
import numpy as np

from adaptctl.analysis import initial_state, rk4_options
from adaptctl.analysis import simulate as fast_simulate
from adaptctl.argtypes import seed as seed_arg
from adaptctl.blocks import family
from adaptctl.mrac import closed_loop, design_state_tracking, nominal_controller
from adaptctl.plants import aircraft_lateral, perturbed_plant
from adaptctl.scenarios import Scenario, ScenarioResult
from adaptctl.scenarios._aircraft_plots import channel_panels, signal_rows

__all__ = ["SCENARIO", "SETTINGS", "ACTUATORS", "designs", "simulation_problem", "simulate",
           "run", "add_arguments", "reference"]

T_FINAL = 80.0
OUTPUT_DT = 0.05
STEP = 0.02
ONSET = 3.0
OUTPUTS = ("psi", "phi")
STATE_UNITS = {"v": "m/s", "p": "rad/s", "r": "rad/s", "phi": "rad", "psi": "rad"}
SETTINGS = dict(amplitude=0.02, model_error=0.2, seed=0, nonlinearity="deadzone",
                actuator=None, unmatched_tolerance=0.1)
#: True actuator parameters (rudder, aileron) per nonlinearity.
ACTUATORS = {
    "deadzone": dict(mr=(0.85, 1.2), ml=(1.15, 0.9), br=(0.04, 0.05), bl=(-0.06, -0.03)),
    "backlash": dict(m=(0.85, 1.2), cr=(0.04, 0.03), cl=(-0.03, -0.05)),
    "hysteresis": dict(m=(0.85, 1.2), mt=(0.4, 0.5), cr=(0.04, 0.03), cl=(-0.03, -0.05)),
}
NONLINEARITIES = (*ACTUATORS, "none")
V_BOUND = Y_BOUND = 10.0


def reference(timepts: np.ndarray, amplitude: float) -> np.ndarray:
    """Heading and roll command of peak about ``amplitude`` (rad), switched on smoothly.

    Examples
    --------
    >>> reference(np.array([0.0, 10.0]), 0.02).round(4)
    array([[ 0.    , -0.0096],
           [ 0.    ,  0.0079]])
    """
    t = np.asarray(timepts, dtype=float)
    shape = np.vstack([0.6 * np.sin(0.4 * t) + 0.4 * np.sin(0.23 * t + 1.0),
                       0.6 * np.sin(0.3 * t) + 0.4 * np.sin(0.53 * t + 2.0)])
    return amplitude * (1.0 - np.exp(-t / ONSET)) ** 2 * shape


def _settings(options: dict[str, Any]) -> dict[str, Any]:
    unknown = set(options) - set(SETTINGS)
    if unknown:
        raise ValueError(f"unknown options {sorted(unknown)}; known: {sorted(SETTINGS)}")
    s = {**SETTINGS, **options}
    if s["nonlinearity"] not in NONLINEARITIES:
        raise ValueError(f"nonlinearity must be one of {NONLINEARITIES}, got "
                         f"{s['nonlinearity']!r}")
    return s


def _actuator(kind: str, params: dict[str, Any] | None):
    """The true actuator block and its inverse parameters ``theta*`` (M, p)."""
    fam = family(kind)
    p = {**ACTUATORS[kind], **(params or {})}
    a = {k: np.asarray(v, dtype=float) for k, v in p.items()}
    theta = fam.theta(a)        # refuses an unknown or missing parameter, naming it
    return fam.system(**a), theta


def designs(nonlinearity: str = "deadzone") -> tuple[str, ...]:
    """The designs compared for a nonlinearity (``"none"``: ``adaptive``, ``fixed_nominal``)."""
    if nonlinearity == "none":
        return ("adaptive", "fixed_nominal")
    return ("adaptive_inverse", "no_inverse", "fixed_nominal")


def _problem(design: str, s: dict[str, Any]):
    kind = s["nonlinearity"]
    if design not in designs(kind):
        raise ValueError(f"design must be one of {designs(kind)}, got {design!r}")
    nominal = aircraft_lateral(outputs=OUTPUTS)
    true = perturbed_plant(nominal, float(s["model_error"]), seed=int(s["seed"]),
                           fixed_states=("phi", "psi"))
    blk, theta_true = (None, None) if kind == "none" else _actuator(kind, s["actuator"])
    amp = float(s["amplitude"])
    if design == "adaptive_inverse":
        des = design_state_tracking(nominal, nonlinearity=kind, signal_scale=amp)
    else:
        des = design_state_tracking(nominal, signal_scale=amp)
    tol = float(s["unmatched_tolerance"])
    if design == "fixed_nominal":
        des.check_plant(true, unmatched_tolerance=tol)
        loop = closed_loop(true, nominal_controller(des.initial.K1, des.initial.K2),
                           des.reference_model, nonlinearity=blk, name="fixed_nominal_loop")
    else:
        loop = des.closed_loop(true, blk, unmatched_tolerance=tol, name=f"{design}_loop")
    return loop, des, true, theta_true


def simulation_problem(t_final: float | None = None, design: str = "adaptive_inverse",
                       **options: Any) -> dict[str, Any]:
    """Arguments of ``control.input_output_response`` for one closed loop.

    Examples
    --------
    >>> prob = simulation_problem(t_final=1.0, design="fixed_nominal")
    >>> prob["sys"].input_labels[:2], prob["inputs"].shape
    (['r[0]', 'r[1]'], (4, 21))
    """
    s = _settings(options)
    tf = float(T_FINAL if t_final is None else t_final)
    if not (np.isfinite(tf) and tf > 0):
        raise ValueError(f"t_final must be finite and positive, got {tf}")
    loop, des, true, theta_true = _problem(design, s)
    timepts = np.arange(0.0, tf + OUTPUT_DT / 2, OUTPUT_DT)
    r = reference(timepts, float(s["amplitude"]))
    return {"sys": loop, "timepts": timepts, "inputs": np.vstack([r, np.zeros_like(r)]),
            "X0": initial_state(loop), "solve_ivp_kwargs": rk4_options(STEP),
            "design": des, "plant": true, "theta_true": theta_true}


def simulate(t_final: float | None = None, design: str = "adaptive_inverse", *,
             step: float = STEP, **options: Any) -> control.TimeResponseData:
    """Simulate one design with :func:`adaptctl.analysis.simulate` (fixed-step RK4 of ``step``)."""
    prob = simulation_problem(t_final, design, **options)
    resp = fast_simulate(prob["sys"], prob["timepts"], prob["inputs"], prob["X0"],
                         solve_ivp_kwargs=rk4_options(step))
    resp.problem = prob
    return resp


def reversals(v: np.ndarray, tol: float = 1e-9) -> list[int]:
    """Per channel, the number of sign changes of the slope of a sampled command ``v``."""
    out = []
    for row in np.atleast_2d(v):
        dv = np.diff(row)
        dv = dv[np.abs(dv) > tol]
        out.append(int(np.count_nonzero(np.diff(np.sign(dv)))))
    return out


def _controller_states(resp, prob) -> np.ndarray:
    loop, ctrl = prob["sys"], prob["design"].controller
    names = [f"{ctrl.name}_{s}" for s in ctrl.state_labels]
    lab = list(loop.state_labels)
    if names[0] not in lab:
        return np.zeros((0, resp.time.size))
    start = lab.index(names[0])
    return resp.states[start:start + ctrl.nstates]


def metrics(resp: control.TimeResponseData, design: str) -> dict[str, Any]:
    """Per-design metrics (see the module docstring)."""
    prob = resp.problem
    ex, e, v, y = (signal_rows(resp, k) for k in ("ex", "e", "v", "y"))
    k = int(np.floor(0.8 * (resp.time.size - 1)))
    states = list(prob["plant"].state_labels)
    finite = bool(np.all(np.isfinite(resp.states)) and np.all(np.isfinite(resp.outputs)))

    def per_state(x):
        return {f"{s} [{STATE_UNITS.get(s, '')}]": float(np.sqrt(np.mean(x[j] ** 2)))
                for j, s in enumerate(states)}

    out = {"rms_state_error": per_state(ex), "rms_state_error_final": per_state(ex[:, k:]),
           "rms_output_error_final": float(np.sqrt(np.mean(np.sum(e[:, k:] ** 2, axis=0)))),
           "max_abs_v": float(np.abs(v).max()), "reversals": reversals(v),
           "bounded": finite and float(np.abs(v).max()) < V_BOUND
           and float(np.abs(y).max()) < Y_BOUND}
    des = prob["design"]
    if design != "fixed_nominal":
        th_true = prob["theta_true"] if design == "adaptive_inverse" else None
        true = des.true_parameters(prob["plant"], th_true)
        st = des.initial.structure
        keep = np.ones(st.total, bool)
        keep[st.theta_n_index()] = False
        xs = _controller_states(resp, prob)
        est = np.minimum(np.maximum(xs, des.bounds["box"].lower[:, None]),
                         des.bounds["box"].upper[:, None])
        dist = np.linalg.norm((est - np.concatenate(true.Theta)[:, None])[keep], axis=0)
        out["controller_parameter_error"] = {"start": float(dist[0]), "end": float(dist[-1])}
        if design == "adaptive_inverse":
            out["truth"] = np.asarray(th_true).round(12).tolist()
            out["estimates_final"] = signal_rows(resp, "thetaN")[:, -1].reshape(
                th_true.shape).tolist()
    return out


def run(t_final: float | None = None, **options: Any) -> ScenarioResult:
    """Run the designs of ``aircraft-state-tracking``.

    Examples
    --------
    >>> SCENARIO.name, SCENARIO.run is run
    ('aircraft-state-tracking', True)
    """
    s = _settings(options)
    names = designs(s["nonlinearity"])
    responses = {d: simulate(t_final, d, **options) for d in names}
    per = {d: metrics(r, d) for d, r in responses.items()}
    prob = responses[names[0]].problem
    check = prob["design"].check_plant(prob["plant"], unmatched_tolerance=1.0)
    best = names[0]
    ratios = {f"{other}/{best}": per[other]["rms_output_error_final"]
              / max(per[best]["rms_output_error_final"], 1e-300) for other in names[1:]}
    payload = {"scenario": "aircraft-state-tracking", "nonlinearity": s["nonlinearity"],
               "model_error": float(s["model_error"]), "seed": int(s["seed"]),
               "unmatched": check["unmatched"], "designs": per, "ratios": ratios}
    tf = responses[best].time[-1]
    lines = [f"aircraft-state-tracking: 747 lateral designed from the nominal model, run on a "
             f"plant with model error {s['model_error']} (seed {s['seed']}, unmatched part "
             f"{check['unmatched']:.3f}), nonlinearity {s['nonlinearity']}, horizon {tf:g} s",
             f"{'design':18s} {'rms |e| final':>14s} {'max|v|':>8s} {'reversals':>10s} "
             "bounded"]
    for d, m in per.items():
        lines.append(f"{d:18s} {m['rms_output_error_final']:14.3e} {m['max_abs_v']:8.3f} "
                     f"{str(m['reversals']):>10s} {m['bounded']}")
        lines.append("    final state error: " + ", ".join(
            f"{k} {x:.2e}" for k, x in m["rms_state_error_final"].items()))
    lines += [f"final-window output RMS ratio {k} = {r:.2f}" for k, r in ratios.items()]

    def plot(outdir: Path) -> list[Path]:
        return _plot(responses, Path(outdir))

    return ScenarioResult(metrics=payload, summary="\n".join(lines), plot=plot)


def _plot(responses: dict[str, control.TimeResponseData], outdir: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")

    paths = []
    for key, sig, title, labels in (
            ("errors", "e", "Output errors y - y_m", ("psi [rad]", "phi [rad]")),
            ("controls", "v", "Surface commands v", ("rudder [rad]", "aileron [rad]"))):
        paths.append(channel_panels(responses, sig, title, labels,
                                    outdir / f"aircraft_state_tracking_{key}.png"))
    return paths


def _model_error(text: str) -> float:
    value = float(text)
    if not (np.isfinite(value) and 0 <= value < 1):
        raise argparse.ArgumentTypeError(f"model error must be in [0, 1), got {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--model-error E``, ``--nonlinearity KIND``, ``--seed N``."""
    parser.add_argument("--model-error", type=_model_error, default=SETTINGS["model_error"],
                        metavar="E", help="relative model error of the true plant (default 0.2)")
    parser.add_argument("--nonlinearity", choices=NONLINEARITIES,
                        default=SETTINGS["nonlinearity"],
                        help="true actuator nonlinearity (default deadzone)")
    parser.add_argument("--seed", type=seed_arg, default=SETTINGS["seed"],
                        help="seed of the model error (default 0)")


SCENARIO = Scenario(
    name="aircraft-state-tracking",
    summary="747 lateral state tracking designed from a nominal model, run on a perturbed one",
    run=run,
    add_arguments=add_arguments,
    report_options={"t_final": 80.0},
    papers="Tao & Burkholder (2011): eqs. (85)-(91), (95)-(118)",
    order=22,
)
