"""``aircraft-mrac``: 747 lateral MRAC designed from a nominal model, run on a different plant.

The central result of Tao & Burkholder (2011), Section III (eqs. (54)-(93)): an adaptive actuator
inverse plus an adaptive state-feedback controller built on the LDU decomposition of ``K_p``,
for a MIMO plant whose ``A, B, C`` and actuator parameters are unknown.  Every design is built by
:func:`adaptctl.mrac.design_mrac` from the *nominal* 747 model
(:func:`adaptctl.plants.aircraft_lateral`) and
simulated on a *true* plant it never sees:

* true plant: :func:`adaptctl.plants.perturbed_plant` of the nominal model with relative error
  ``--model-error E`` (default 0.2; rows of ``A`` except the kinematic ``phi``, ``psi`` rows and
  the actuator columns of ``B``, drawn from ``--seed``, default 0); the discrete scenario perturbs
  the continuous model and then discretises it;
* true actuators (``--nonlinearity``, default ``deadzone``) on rudder and aileron, asymmetric
  and with slopes != 1, scaled by ``--width W`` (default 0.05 rad):

  - ``deadzone``: ``m_r = (0.8, 1.2)``, ``m_l = (1.15, 0.85)``, ``b_r = W (0.8, 1.2)``,
    ``b_l = -W (1.2, 0.7)``;
  - ``backlash``: ``m = (0.85, 1.2)``, ``c_r = W (0.8, 1.0)``, ``c_l = -W (0.6, 0.9)``;
  - ``hysteresis``: ``m = (0.9, 1.15)``, ``m_t = (0.3, 0.25)``, ``c_r = W (1.0, 0.8)``,
    ``c_l = -W (0.7, 1.0)``;

  (override with ``--truth JSON``, the keyword arguments of :func:`adaptctl.blocks.deadzone`,
  :func:`adaptctl.blocks.backlash` or :func:`adaptctl.blocks.hysteresis`);
* the designer knows the form of the nonlinearity, not its values (Tao & Burkholder's
  assumption): the nominal inverse is the identity (unit slopes, no dead band or play), so the
  fixed nominal design does not compensate the actuator at all and the adaptive inverse starts
  from nothing.

Designs: ``adaptive_inverse`` (adaptive LDU controller and adaptive inverse), ``no_inverse``
(the same adaptive controller, ``v = u_d``) and ``fixed_nominal`` (the nominal matching gains
of eq. (57) and the fixed nominal inverse); with ``--nonlinearity none``: ``adaptive`` and
``fixed_nominal``.  All use the outputs in the order chosen by ``output_order="auto"``
(``y = [psi, phi]``: with ``[phi, psi]`` ``d*_1 = 0.041`` and the rudder's nonlinearity is not
learned, see :func:`adaptctl.mrac.design.choose_output_order`), the default ``a``, gains, filters
and bounds of :func:`adaptctl.mrac.design_mrac` for ``signal_scale = 0.08`` rad.

Reference: two sinusoids per axis (periods 12-27 s, zero mean, smooth onset
``(1 - exp(-t/3))^2``) with model output ``y_m`` peaking near 0.08 rad (continuous; 0.06 rad
discrete), so each surface changes sign every few seconds and both branches of each
nonlinearity are excited; ``r = y_desired / W_m(0)``.  Horizon 80 s (continuous, fixed-step RK4,
``h = 0.02`` s) and 120 s (discrete, ``dt = 0.5`` s).

Metrics per design: ``rms_error`` (rad, over the run), ``rms_error_final`` (last 20 %),
``max_abs_v``, ``bounded``, ``truth`` and ``estimates_final`` (inverse parameters, channel-major
``thetaN``), ``controller_parameter_error`` (``start``/``end``: relative distance
``||Theta - Theta*|| / ||Theta*||`` of the controller parameters, inverse entries excluded, to
the true plant's matching parameters in the same parametrisation).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import control
import numpy as np

from adaptctl.analysis import initial_state, rk4_options
from adaptctl.analysis import simulate as fast_simulate
from adaptctl.analysis.errors import AdaptctlError
from adaptctl.argtypes import positive_float_up_to
from adaptctl.argtypes import seed as seed_arg
from adaptctl.blocks import family
from adaptctl.blocks.family import BREAK
from adaptctl.mrac.design import MRACDesign, design_mrac
from adaptctl.plants import aircraft_lateral, perturbed_plant
from adaptctl.scenarios import Scenario, ScenarioResult
from adaptctl.scenarios._aircraft_plots import channel_panels, signal_rows

__all__ = ["SCENARIO", "DESIGNS", "NONLINEARITY_DESIGNS", "simulation_problem", "simulate",
           "run", "metrics", "add_arguments", "add_mrac_arguments", "reference", "designs_for",
           "true_nonlinearity", "true_plant", "build_designs", "TRUTH", "truth_parameters"]

DESIGNS = ("adaptive_inverse", "no_inverse", "fixed_nominal")
NONLINEARITY_DESIGNS = {None: ("adaptive", "fixed_nominal")}
T_FINAL = 80.0
OUTPUT_DT = 0.05
STEP = 0.02
ONSET = 3.0      # s, time constant of the smooth command onset
V_BOUND = 10.0   # rad: far beyond any surface, a clear sign of instability
Y_BOUND = 10.0   # rad
SIGNAL_SCALE = 0.08
AMPLITUDE = {False: 0.08, True: 0.06}   # continuous, discrete
MODEL_ERROR = 0.2
WIDTH = 0.05
#: The true actuators (rudder, aileron) per family: slopes as they are, break points and
#: crossings (the parameters of role ``BREAK``) in units of the width ``W`` (module docstring).
TRUTH = {
    "deadzone": dict(mr=(0.8, 1.2), ml=(1.15, 0.85), br=(0.8, 1.2), bl=(-1.2, -0.7)),
    "backlash": dict(m=(0.85, 1.2), cr=(0.8, 1.0), cl=(-0.6, -0.9)),
    "hysteresis": dict(m=(0.9, 1.15), mt=(0.3, 0.25), cr=(1.0, 0.8), cl=(-0.7, -1.0)),
}
NONLINEARITY_CHOICES = (*TRUTH, "none")
#: box of the dead-zone inverse used by the state-tracking scenario
THETA_N_BOUNDS = ([0.5, 0.0, 0.5, -0.3], [2.0, 0.3, 2.0, 0.0])


def _positive(value: float, name: str) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and positive, got {value}")
    return value


def reference(timepts: np.ndarray, amplitude: float, gain: float) -> np.ndarray:
    """Reference ``r`` (heading, roll) whose model output ``y_m`` peaks near ``amplitude``.

    ``gain`` is ``1/W_m(0)`` (``a^2`` in continuous time, ``1 - p`` in discrete time).

    Examples
    --------
    >>> reference(np.array([0.0, 10.0]), 0.08, 0.25).round(4)
    array([[ 0.    , -0.0096],
           [ 0.    ,  0.0079]])
    """
    t = np.asarray(timepts, dtype=float)
    shape = np.vstack([0.6 * np.sin(0.4 * t) + 0.4 * np.sin(0.23 * t + 1.0),
                       0.6 * np.sin(0.3 * t) + 0.4 * np.sin(0.53 * t + 2.0)])
    onset = (1.0 - np.exp(-t / ONSET)) ** 2     # no command step at t = 0
    return gain * amplitude * onset * shape


def _kind(nonlinearity: str | None) -> str | None:
    if nonlinearity in (None, "none"):
        return None
    if nonlinearity not in NONLINEARITY_CHOICES:
        raise AdaptctlError(f"nonlinearity must be one of {list(NONLINEARITY_CHOICES)}, got "
                            f"{nonlinearity!r}")
    return nonlinearity


def designs_for(nonlinearity: str | None) -> tuple[str, ...]:
    """The designs compared for a nonlinearity (``none``: ``adaptive``, ``fixed_nominal``)."""
    return NONLINEARITY_DESIGNS[None] if _kind(nonlinearity) is None else DESIGNS


def truth_parameters(kind: str, width: float = WIDTH) -> dict[str, list[float]]:
    """The scenario's true actuator parameters of a family for the width ``W`` (per channel).

    The keyword arguments of the family's factory, in its order: :data:`TRUTH` with the break
    points and crossings times ``W``.

    Examples
    --------
    >>> truth_parameters("backlash", 0.25)
    {'m': [0.85, 1.2], 'cr': [0.2, 0.25], 'cl': [-0.15, -0.225]}
    """
    fam = family(_kind(kind))
    table = TRUTH[fam.name]
    return {p.name: [v * width if p.role == BREAK else v for v in table[p.name]]
            for p in fam.parameters}


def true_nonlinearity(kind: str, width: float = WIDTH, truth: dict | None = None,
                      dt: float | None = None):
    """``(block, theta)``: the true actuator system and its parameters ``theta*`` (M, p).

    Examples
    --------
    >>> blk, th = true_nonlinearity("deadzone")
    >>> th.round(3).tolist()
    [[0.8, 0.032, 1.15, -0.069], [1.2, 0.072, 0.85, -0.03]]
    """
    fam = family(kind)
    keys = fam.parameter_names
    params = truth_parameters(kind, _positive(width, "width"))
    if truth:
        unknown = sorted(set(truth) - set(keys))
        if unknown:
            raise AdaptctlError(f"unknown {kind} parameters {unknown}; known: {list(keys)}")
        params.update({k: list(np.broadcast_to(np.asarray(v, float), (2,)))
                       for k, v in truth.items()})
    theta = fam.theta(params)        # each channel's model validates its parameters
    return fam.system(**params, dt=dt or 0, name="actuator"), theta


def true_plant(model_error: float = MODEL_ERROR, seed: int = 0, dt: float | None = None):
    """The true 747: the nominal model perturbed by :func:`adaptctl.plants.perturbed_plant`."""
    T = perturbed_plant(aircraft_lateral(outputs=("phi", "psi")), model_error, seed=seed,
                        fixed_states=("phi", "psi"), name="aircraft_true")
    return control.c2d(T, dt, method="zoh", name="aircraft_true") if dt else T


def build_designs(nonlinearity: str | None = "deadzone", dt: float | None = None,
                  width: float = WIDTH, method: str = "ldu",
                  gains: dict | None = None) -> dict[str, MRACDesign]:
    """The designs of the scenario, built from the nominal model only."""
    kind = _kind(nonlinearity)
    nominal = aircraft_lateral(outputs=("phi", "psi"), dt=dt)
    common = dict(method=method, output_order="auto", signal_scale=SIGNAL_SCALE, gains=gains)
    if kind is None:
        return {"adaptive": design_mrac(nominal, **common),
                "fixed_nominal": design_mrac(nominal, adaptive=False, **common)}
    nom = None   # the form is known, the values are not: the identity inverse
    return {
        "adaptive_inverse": design_mrac(nominal, nonlinearity=kind, nominal_inverse=nom,
                                        **common),
        "no_inverse": design_mrac(nominal, **common),
        "fixed_nominal": design_mrac(nominal, nonlinearity=kind, nominal_inverse=nom,
                                     adaptive=False, **common),
    }


def simulation_problem(t_final: float | None = None, design: str = "adaptive_inverse",
                       deadzone: float | None = None, dt: float | None = None, *,
                       nonlinearity: str = "deadzone", model_error: float = MODEL_ERROR,
                       seed: int = 0, width: float | None = None, truth: dict | None = None,
                       method: str = "ldu", gains: dict | None = None,
                       amplitude: float | None = None,
                       frequency_scale: float = 1.0) -> dict[str, Any]:
    """Arguments of ``control.input_output_response`` for one closed loop of the scenario.

    Parameters
    ----------
    t_final : float, optional
        Horizon (default 80 s).
    design : str
        One of :func:`designs_for` ``(nonlinearity)``.
    deadzone : float, optional
        Alias of ``width``.
    dt : float, optional
        Sampling time: the discrete-time scenario (see ``aircraft-mrac-discrete``).
    nonlinearity, model_error, seed, width, truth
        See the module docstring.
    method : {"ldu", "sdu"}
    gains : dict, optional
        Overrides of the design gains (:func:`adaptctl.mrac.design_mrac`).
    amplitude : float, optional
        Peak of the desired outputs (default 0.08 rad continuous, 0.06 rad discrete).
    frequency_scale : float, default 1
        Multiplies every frequency of the reference (and the onset rate).

    Returns
    -------
    dict
        ``sys``, ``timepts``, ``inputs`` (``r`` then the zero input disturbance ``w``), ``X0``,
        for continuous time ``solve_ivp_kwargs`` (fixed-step RK4), and ``design`` (the
        :class:`adaptctl.mrac.MRACDesign`), ``plant`` (the true plant), ``theta_true``.

    Examples
    --------
    >>> prob = simulation_problem(t_final=1.0, design="fixed_nominal")
    >>> prob["sys"].input_labels, prob["inputs"].shape
    (['r[0]', 'r[1]', 'w[0]', 'w[1]'], (4, 21))
    """
    kind = _kind(nonlinearity)
    if design not in designs_for(kind):
        raise AdaptctlError(f"design must be one of {designs_for(kind)}, got {design!r}")
    w = WIDTH if width is None and deadzone is None else (width if width is not None
                                                         else deadzone)
    w = _positive(w, "nonlinearity width")
    t_final = _positive(T_FINAL if t_final is None else t_final, "t_final")
    des = build_designs(kind, dt, w, method, gains)[design]
    plant = true_plant(model_error, seed, dt)
    blk, theta = (None, None) if kind is None else true_nonlinearity(kind, w, truth, dt)
    loop = des.closed_loop(plant, blk, name=f"aircraft_{design}")
    step = dt if dt else OUTPUT_DT
    timepts = np.arange(0.0, t_final + step / 2, step)
    gain = 1.0 / float(np.real(des.reference_model(1.0 if dt else 0.0)[0, 0]))
    amp = AMPLITUDE[bool(dt)] if amplitude is None else _positive(amplitude, "amplitude")
    r = reference(_positive(frequency_scale, "frequency_scale") * timepts, amp, gain)
    prob = {"sys": loop, "timepts": timepts, "inputs": np.vstack([r, np.zeros_like(r)]),
            "X0": initial_state(loop), "design": des, "plant": plant, "theta_true": theta}
    if not dt:
        prob["solve_ivp_kwargs"] = rk4_options(STEP)
    return prob


def _solve(prob: dict[str, Any]) -> control.TimeResponseData:
    kwargs = {"solve_ivp_kwargs": prob["solve_ivp_kwargs"]} if "solve_ivp_kwargs" in prob else {}
    return fast_simulate(prob["sys"], prob["timepts"], prob["inputs"], prob["X0"], **kwargs)


def simulate(t_final: float | None = None, design: str = "adaptive_inverse",
             deadzone: float | None = None, dt: float | None = None,
             **options: Any) -> control.TimeResponseData:
    """Simulate one design (the loop of :func:`simulation_problem`,
    :func:`adaptctl.analysis.simulate`).

    Raises
    ------
    adaptctl.analysis.errors.SimulationDivergedError
        If the simulation fails or diverges (NaN/inf), naming the loop and the time.
    """
    return _solve(simulation_problem(t_final, design, deadzone, dt, **options))


def metrics(resp: control.TimeResponseData) -> dict[str, Any]:
    """``rms_error``, ``rms_error_final`` (last 20 %), ``max_abs_v``, ``bounded``."""
    e = signal_rows(resp, "e")
    v = signal_rows(resp, "v")
    k = int(np.floor(0.8 * (resp.time.size - 1)))
    sq = np.sum(e**2, axis=0)
    y = signal_rows(resp, "y")
    finite = bool(np.all(np.isfinite(resp.states)) and np.all(np.isfinite(resp.outputs)))
    return {
        "rms_error": float(np.sqrt(np.mean(sq))),
        "rms_error_final": float(np.sqrt(np.mean(sq[k:]))),
        "max_abs_v": float(np.abs(v).max()),
        "bounded": finite and float(np.abs(v).max()) < V_BOUND
        and float(np.abs(y).max()) < Y_BOUND,
    }


def _parameter_metrics(prob: dict[str, Any], resp: control.TimeResponseData) -> dict[str, Any]:
    """``truth``, ``estimates_final`` and ``controller_parameter_error`` of one design."""
    des: MRACDesign = prob["design"]
    theta = prob["theta_true"]
    out: dict[str, Any] = {"truth": None if theta is None else theta.ravel().tolist()}
    if des.nonlinearity is not None and des.adaptive:
        out["estimates_final"] = signal_rows(resp, "thetaN")[:, -1].tolist()
    elif des.nonlinearity is not None:
        out["estimates_final"] = np.asarray(des.initial["inverse"]).ravel().tolist()
    else:
        out["estimates_final"] = None
    true = des.true_parameters(prob["plant"], theta)
    star = np.concatenate(true.Theta)
    st = true.structure
    keep = np.ones(star.size, dtype=bool)
    if st.inverse:
        keep[st.theta_n_index()] = False
    if des.adaptive:
        est = des.estimates(resp.states, resp.state_labels)
        start, end = est[:, 0], est[:, -1]
    else:
        start = end = np.concatenate(des.initial["matching"].Theta)
    norm = float(np.linalg.norm(star[keep]))
    out["controller_parameter_error"] = {
        "start": float(np.linalg.norm((start - star)[keep]) / norm),
        "end": float(np.linalg.norm((end - star)[keep]) / norm)}
    return out


def run_designs(name: str, t_final: float | None, dt: float | None, *,
                nonlinearity: str = "deadzone", model_error: float = MODEL_ERROR,
                seed: int = 0, width: float | None = None, deadzone: float | None = None,
                truth: dict | str | None = None, method: str = "ldu",
                gains: dict | None = None) -> ScenarioResult:
    """Run the designs of an aircraft scenario and collect metrics, summary and plots."""
    if isinstance(truth, str):
        try:
            truth = json.loads(truth)
        except json.JSONDecodeError as exc:
            raise AdaptctlError(f"--truth must be a JSON object, got {truth!r}: {exc}") from exc
    kind = _kind(nonlinearity)
    designs = designs_for(kind)
    opts = dict(nonlinearity=nonlinearity, model_error=model_error, seed=seed,
                width=width if width is not None else deadzone, truth=truth, method=method,
                gains=gains)
    responses, per = {}, {}
    for d in designs:
        prob = simulation_problem(t_final, d, None, dt, **opts)
        resp = _solve(prob)
        responses[d] = resp
        per[d] = {**metrics(resp), **_parameter_metrics(prob, resp)}
    first = prob["design"]
    payload = {"scenario": name, "nonlinearity": kind or "none",
               "model_error": float(model_error), "seed": int(seed), "method": method,
               "outputs": list(first.output_names), "designs": per}
    best = designs[0]
    ratios = {f"{d}_over_{best}": per[d]["rms_error_final"]
              / max(per[best]["rms_error_final"], 1e-300) for d in designs[1:]}
    payload["ratios"] = ratios
    tf = responses[best].time[-1]
    lines = [f"{name}: 747 lateral designed from the nominal model, true plant with model "
             f"error {model_error:g} (seed {seed}), actuator {kind or 'linear'}, "
             f"y = [{', '.join(first.output_names)}], horizon {tf:g} s"
             + (f", dt = {dt} s" if dt else "")]
    lines.append(f"{'design':18s} {'rms_error':>11s} {'rms_final':>11s} {'max|v|':>8s} "
                 f"{'Theta err start->end':>22s} bounded")
    for d, m in per.items():
        ce = m["controller_parameter_error"]
        lines.append(f"{d:18s} {m['rms_error']:11.3e} {m['rms_error_final']:11.3e} "
                     f"{m['max_abs_v']:8.3f} {ce['start']:10.3f} -> {ce['end']:7.3f} "
                     f"{m['bounded']}")
    if kind is not None:
        lines.append("inverse parameters  truth: " + " ".join(
            f"{v:.3f}" for v in per[best]["truth"]))
        lines.append("                 estimate: " + " ".join(
            f"{v:.3f}" for v in per[best]["estimates_final"]))
    for k, v in ratios.items():
        lines.append(f"final-window RMS ratio {k} = {v:.1f}")

    def plot(outdir: Path) -> list[Path]:
        return _plot(responses, Path(outdir), name.replace("-", "_"))

    return ScenarioResult(metrics=payload, summary="\n".join(lines), plot=plot)


def run(t_final: float | None = None, **options: Any) -> ScenarioResult:
    """Run the designs of ``aircraft-mrac`` (options: see :func:`run_designs`).

    Examples
    --------
    >>> SCENARIO.name, SCENARIO.run is run
    ('aircraft-mrac', True)
    """
    return run_designs("aircraft-mrac", t_final, None, **options)


def _plot(responses: dict[str, control.TimeResponseData], outdir: Path,
          stem: str) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    names = ("psi", "phi")
    surfaces = ("rudder", "aileron")
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    first = next(iter(responses.values()))
    for i, ax in enumerate(axes):
        ax.plot(first.time, signal_rows(first, "y_m")[i], "k:", label="y_m (reference model)")
        for d, res in responses.items():
            ax.plot(res.time, signal_rows(res, "y")[i], label=d)
        ax.set_ylabel(f"{names[i]} [rad]")
        ax.grid(True)
    axes[0].legend(fontsize=7)
    axes[0].set_title("Outputs vs reference")
    axes[1].set_xlabel("t [s]")
    for key, sig, title, label in (("errors", "e", "Tracking errors", "e_{} [rad]"),
                                   ("controls", "v", "Surface commands v", "v_{} [rad]")):
        ylabels = [label.format(names[i] if sig == "e" else surfaces[i]) for i in range(2)]
        paths.append(channel_panels(responses, sig, title, ylabels,
                                    outdir / f"{stem}_{key}.png"))
    paths.insert(0, outdir / f"{stem}_outputs.png")
    fig.tight_layout()
    fig.savefig(paths[0], dpi=100)
    plt.close(fig)
    if "adaptive_inverse" in responses:
        res = responses["adaptive_inverse"]
        th = signal_rows(res, "thetaN")
        p = th.shape[0] // 2
        fig3, axes3 = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        for i, ax in enumerate(axes3):
            for j in range(p):
                ax.plot(res.time, th[p * i + j], label=f"theta_N[{j}]")
            ax.set_ylabel(f"{surfaces[i]} estimates")
            ax.grid(True)
        axes3[0].legend(fontsize=7, ncol=4)
        axes3[0].set_title("Adaptive inverse parameter estimates")
        axes3[1].set_xlabel("t [s]")
        paths.append(outdir / f"{stem}_estimates.png")
        fig3.tight_layout()
        fig3.savefig(paths[-1], dpi=100)
        plt.close(fig3)
    return paths


_width = positive_float_up_to(0.3, "dead-zone width (rad)")
_error = positive_float_up_to(0.99, "model error")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--deadzone WIDTH``: dead-zone half-width (rad) on rudder and aileron."""
    parser.add_argument("--deadzone", type=_width, default=0.05, metavar="WIDTH",
                        help="dead-zone half-width b_r = -b_l in rad (default 0.05)")


def _model_error(text: str) -> float:
    value = float(text)
    if not (np.isfinite(value) and 0 <= value < 1):
        raise argparse.ArgumentTypeError(f"model error must be in [0, 1), got {text}")
    return value


def add_mrac_arguments(parser: argparse.ArgumentParser) -> None:
    """``--model-error``, ``--nonlinearity``, ``--width``, ``--truth``, ``--seed``,
    ``--method``."""
    parser.add_argument("--model-error", type=_model_error, default=MODEL_ERROR, metavar="E",
                        help=f"relative error of the true plant (default {MODEL_ERROR})")
    parser.add_argument("--nonlinearity", choices=NONLINEARITY_CHOICES, default="deadzone",
                        help="true actuator nonlinearity (default deadzone)")
    parser.add_argument("--width", "--deadzone", dest="width", type=_width, default=WIDTH,
                        metavar="W", help=f"nonlinearity half-width scale in rad (default "
                        f"{WIDTH})")
    parser.add_argument("--truth", default=None, metavar="JSON",
                        help="override true actuator parameters, e.g. '{\"mr\": [0.7, 1.3]}'")
    parser.add_argument("--seed", type=seed_arg, default=0, help="seed of the model error")
    parser.add_argument("--method", choices=("ldu", "sdu"), default="ldu",
                        help="decomposition of K_p (default ldu)")


SCENARIO = Scenario(
    name="aircraft-mrac",
    summary="747 lateral MRAC from a nominal model: LDU adaptive control with adaptive "
            "actuator inverses on a perturbed plant",
    run=run,
    add_arguments=add_mrac_arguments,
    report_options={"t_final": 80.0},
    papers="Tao & Burkholder (2011): eqs. (5)-(15), (16)-(27), (54)-(93)",
    order=20,
)
