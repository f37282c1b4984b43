"""``aircraft-mrac``: 747 lateral MRAC with adaptive dead-zone inverses on rudder and aileron.

The central result of Tao & Burkholder (2011), Section III (eqs. (54)-(93)): an adaptive
dead-zone inverse plus an adaptive state-feedback controller, built on the LDU decomposition of
the high-frequency gain ``K_p``, for a MIMO plant whose ``A, B, C`` and dead-zone parameters are
unknown to the controller.  Three designs share the plant, the dead-zones and the reference:

* ``adaptive_inverse``: :func:`mrac.ldu_adaptive_controller` driving
  :func:`blocks.adaptive_deadzone_inverse` (full compensation);
* ``no_inverse``: the same adaptive LDU controller for ``v = u_d`` (no inverse);
* ``fixed_nominal``: the nominal matching gains ``K_1*, K_2*`` of eq. (57), no adaptation, no
  inverse.

Choices (and why)
-----------------
* Outputs ``y = [psi, phi]``: rudder is paired with yaw and aileron with roll.  With this order
  ``K_p = C A B`` has ``d*_1 = -0.151``, ``d*_2 = 0.238`` and ``|U_12| = 0.17``; the order
  ``[phi, psi]`` gives ``d*_1 = 0.041`` (rudder barely rolls the aircraft) and ``U_12 = 5.6``,
  i.e. a badly conditioned LDU and a very slow first row.  Signs ``sign(d*) = (-1, +1)`` are given
  to the controller (the paper's assumption); nothing else about ``A, B, C`` is.
* Reference model ``W_m = diag(1/(s + 0.5)^2)`` (the modified interactor with ``a = 0.5``) and
  commands of at most 0.08 rad (4.6 deg) in heading and roll: two sinusoids per axis with
  periods of 12-27 s, zero mean, switched on smoothly (``(1 - exp(-t/3))^2``), so each
  surface changes sign every few seconds and the estimator sees both branches of each
  dead-zone.  ``r = a^2 y_desired`` because ``W_m(0) =
  1/a^2``.  The faster ``1/(s + 1)^2`` with 0.2-0.4 rad commands asks for about 1.8 rad of surface;
  this choice keeps ``max_abs_v`` at 0.29-0.42 rad (the inverse adds up to the dead-zone
  width), about the 747's +-0.4 rad.
* Dead-zones ``m_r = m_l = 1``, ``b_r = -b_l = WIDTH`` (``--deadzone``, default 0.05 rad) on both
  surfaces; the inverse starts as the identity (``theta_N = [1, 0, 1, 0]``) inside the box
  ``0.5 <= m <= 2``, ``0 <= m b_r <= 0.3``, ``-0.3 <= m b_l <= 0``.
* Initial controller estimates: the LDU parameters of a nominal model whose control matrix is
  ``(1 - model_error) B`` (default ``model_error = 0.1``: 10 % less control effectiveness than
  the real aircraft); ``fixed_nominal`` uses the same nominal model.
* Adaptation gains ``Gamma = 1000`` on the inverse parameters, 1 on all other parameters and on
  ``theta_L``, ``d``; fast estimator filters ``h_i = 1/(s + 5)^2`` (``f_i`` of degree 2 >= the
  row degrees of ``xi_m``).  With the default ``h_i = 1/d_i`` the filtered regressor of a
  dead-zone branch lingers for seconds after a sign change of ``u_d`` and the estimates of the
  two break points leak into each other.
* Integration: fixed-step RK4 (``h = 0.02`` s, :class:`analysis.FixedStepRK4`).  When the
  break-point estimates exceed the true ones the inverse acts like a relay and the loop can slide
  along ``u_d = 0``; an adaptive step-size solver then stalls.

Metrics (per design): ``rms_error = sqrt(mean_t |e(t)|^2)`` over the run (rad),
``rms_error_final`` over the last 20 % of it, ``max_abs_v`` (largest surface command, rad),
``bounded`` (every signal finite, ``|v| < 10`` rad and ``|y| < 10`` rad throughout).  A diverged
simulation (NaN/inf) raises ``ValueError``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import control
import numpy as np

from adaptctl.argtypes import positive_float_up_to
from adaptctl.scenarios import Scenario, ScenarioResult
from analysis import initial_state, interactor, rk4_options
from analysis import simulate as fast_simulate
from blocks import adaptive_deadzone_inverse, deadzone
from mrac import (
    closed_loop,
    ldu_adaptive_controller,
    ldu_parameters,
    nominal_controller,
)
from plants import aircraft_lateral

__all__ = ["SCENARIO", "DESIGNS", "simulation_problem", "simulate", "run", "metrics",
           "add_arguments", "reference", "design_settings"]

DESIGNS = ("adaptive_inverse", "no_inverse", "fixed_nominal")
T_FINAL = 80.0
OUTPUT_DT = 0.05
STEP = 0.02
ONSET = 3.0      # s, time constant of the smooth command onset
V_BOUND = 10.0   # rad: far beyond any surface, a clear sign of instability
Y_BOUND = 10.0   # rad

#: Tunable settings of the continuous-time scenario (see the module docstring).
CONTINUOUS = dict(a=0.5, amplitude=0.08, gamma_inverse=1000.0, gamma=1.0, filter_pole=5.0,
                  model_error=0.1)
#: Tunable settings of the discrete-time scenario (``d0`` in units of K_p: 1/s^2 * s^2).
DISCRETE = dict(pole=0.5, amplitude=0.06, gamma_inverse=30.0, gamma=1.0, model_error=0.1,
                d0=(0.037, 0.05))
THETA_N_BOUNDS = ([0.5, 0.0, 0.5, -0.3], [2.0, 0.3, 2.0, 0.0])
OUTPUTS = ("psi", "phi")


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


def design_settings(dt: float | None = None, **overrides: Any) -> dict[str, Any]:
    """Settings of the scenario (continuous, or discrete for ``dt``), with overrides checked."""
    base = dict(DISCRETE if dt else CONTINUOUS)
    unknown = set(overrides) - set(base)
    if unknown:
        raise ValueError(f"unknown options {sorted(unknown)}; known: {sorted(base)}")
    base.update(overrides)
    return base


def _loop(design: str, width: float, dt: float | None, settings: dict[str, Any]):
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {DESIGNS}, got {design!r}")
    width = _positive(width, "deadzone width")
    if width > 0.3:
        raise ValueError(
            f"deadzone width must be at most 0.3 rad (the projection box), got {width}"
        )
    P = aircraft_lateral(outputs=OUTPUTS, dt=dt)
    if dt:
        xi = interactor(P, a=-float(np.exp(-settings["pole"] * dt)))
    else:
        xi = interactor(P, a=settings["a"])
    model_error = float(settings["model_error"])
    if not 0 <= model_error < 1:
        raise ValueError(f"model_error must be in [0, 1), got {model_error}")
    nominal = control.ss(P.A, (1 - model_error) * np.asarray(P.B), P.C, P.D, dt=P.dt)
    # the signs of d*_i are the designer's knowledge: taken from the nominal model
    signs = np.sign(ldu_parameters(nominal, xi).d)
    kw = {}
    if dt:
        kw = dict(d0=settings["d0"])
        filters = None
    else:
        f = np.polymul([1.0, settings["filter_pole"]], [1.0, settings["filter_pole"]])
        filters = [f, f]
    nl = deadzone([1.0, 1.0], [1.0, 1.0], [width] * 2, [-width] * 2, dt=dt or 0)
    g, gi = settings["gamma"], settings["gamma_inverse"]
    if design == "fixed_nominal":
        par = ldu_parameters(nominal, xi)
        ctrl = nominal_controller(par.K1, par.K2, dt=dt)
        inv = None
    elif design == "no_inverse":
        par = ldu_parameters(nominal, xi)
        ctrl = ldu_adaptive_controller(xi, P.nstates, signs, inverse=False, initial=par,
                                       gamma_theta=g, gamma_L=g, gamma_d=g, filters=filters,
                                       name="no_inverse_controller", **kw)
        inv = None
    else:
        par = ldu_parameters(nominal, xi, theta_n=np.array([[1.0, 0.0, 1.0, 0.0]] * 2))
        gains = [np.concatenate([np.full(4, gi), np.full(q - 4, g)])
                 for q in par.structure.sizes]
        ctrl = ldu_adaptive_controller(xi, P.nstates, signs, initial=par, gamma_theta=gains,
                                       gamma_L=g, gamma_d=g, theta_n_bounds=THETA_N_BOUNDS,
                                       filters=filters, name="ldu_controller", **kw)
        inv = adaptive_deadzone_inverse(2, dt=dt or 0)
    loop = closed_loop(P, ctrl, xi.reference_model(), nonlinearity=nl, inverse=inv,
                       name=f"aircraft_{design}")
    gain = (1.0 - float(np.exp(-settings["pole"] * dt))) if dt else settings["a"] ** 2
    return loop, gain


def simulation_problem(t_final: float | None = None, design: str = "adaptive_inverse",
                       deadzone: float = 0.05, dt: float | None = None,
                       **options: Any) -> dict[str, Any]:
    """Arguments of ``control.input_output_response`` for one closed loop of the scenario.

    Parameters
    ----------
    t_final : float, optional
        Horizon (default 80 s).
    design : {"adaptive_inverse", "no_inverse", "fixed_nominal"}
    deadzone : float, default 0.05
        Dead-zone half-width ``b_r = -b_l`` (rad) on both surfaces.
    dt : float, optional
        Sampling time: the discrete-time scenario (see ``aircraft-mrac-discrete``).
    **options
        Overrides of the settings (``a``, ``amplitude``, ``gamma_inverse``, ``gamma``,
        ``filter_pole``, ``model_error``; discrete: ``pole``, ``d0`` ...).

    Returns
    -------
    dict
        ``sys``, ``timepts``, ``inputs`` (``r`` then the zero input disturbance ``w``), ``X0``,
        and for continuous time ``solve_ivp_kwargs`` (fixed-step RK4).

    Examples
    --------
    >>> prob = simulation_problem(t_final=1.0, design="fixed_nominal")
    >>> prob["sys"].input_labels, prob["inputs"].shape
    (['r[0]', 'r[1]', 'w[0]', 'w[1]'], (4, 21))
    """
    settings = design_settings(dt, **options)
    t_final = _positive(T_FINAL if t_final is None else t_final, "t_final")
    loop, gain = _loop(design, deadzone, dt, settings)
    step = dt if dt else OUTPUT_DT
    timepts = np.arange(0.0, t_final + step / 2, step)
    r = reference(timepts, settings["amplitude"], gain)
    prob = {"sys": loop, "timepts": timepts, "inputs": np.vstack([r, np.zeros_like(r)]),
            "X0": initial_state(loop)}
    if not dt:
        prob["solve_ivp_kwargs"] = rk4_options(STEP)
    return prob


def simulate(t_final: float | None = None, design: str = "adaptive_inverse",
             deadzone: float = 0.05, dt: float | None = None,
             **options: Any) -> control.TimeResponseData:
    """Simulate one design.

    The loop of :func:`simulation_problem` is integrated by :func:`analysis.simulate` (the same
    solver settings as ``control.input_output_response``, with the block diagram compiled once;
    the tests check both give the same response).

    Raises
    ------
    analysis.errors.SimulationDivergedError
        If the simulation fails or diverges (NaN/inf), naming the loop and the time.
    """
    prob = simulation_problem(t_final, design, deadzone, dt, **options)
    kwargs = {"solve_ivp_kwargs": prob["solve_ivp_kwargs"]} if "solve_ivp_kwargs" in prob else {}
    return fast_simulate(prob["sys"], prob["timepts"], prob["inputs"], prob["X0"], **kwargs)


def _signal(resp: control.TimeResponseData, name: str) -> np.ndarray:
    labels = resp.output_labels
    return resp.outputs[[i for i, lab in enumerate(labels) if lab.startswith(name + "[")]]


def metrics(resp: control.TimeResponseData) -> dict[str, Any]:
    """``rms_error``, ``rms_error_final`` (last 20 %), ``max_abs_v``, ``bounded``."""
    e = _signal(resp, "e")
    v = _signal(resp, "v")
    k = int(np.floor(0.8 * (resp.time.size - 1)))
    sq = np.sum(e**2, axis=0)
    y = _signal(resp, "y")
    finite = bool(np.all(np.isfinite(resp.states)) and np.all(np.isfinite(resp.outputs)))
    return {
        "rms_error": float(np.sqrt(np.mean(sq))),
        "rms_error_final": float(np.sqrt(np.mean(sq[k:]))),
        "max_abs_v": float(np.abs(v).max()),
        "bounded": finite and float(np.abs(v).max()) < V_BOUND
        and float(np.abs(y).max()) < Y_BOUND,
    }


def run_designs(name: str, t_final: float | None, deadzone: float, dt: float | None,
                designs: tuple[str, ...] = DESIGNS, **options: Any) -> ScenarioResult:
    """Run the designs of an aircraft scenario and collect metrics, summary and plots."""
    responses = {d: simulate(t_final, d, deadzone, dt, **options) for d in designs}
    per = {d: metrics(r) for d, r in responses.items()}
    payload = {"scenario": name, "designs": per}
    ratio = None
    if "adaptive_inverse" in per and "no_inverse" in per:
        ratio = (per["no_inverse"]["rms_error_final"]
                 / max(per["adaptive_inverse"]["rms_error_final"], 1e-300))
    tf = responses[designs[0]].time[-1]
    lines = [f"{name}: 747 lateral, y = [psi, phi], dead-zone half-width {deadzone} rad, "
             f"horizon {tf:g} s" + (f", dt = {dt} s" if dt else "")]
    lines.append(f"{'design':18s} {'rms_error':>11s} {'rms_final':>11s} {'max|v|':>8s} bounded")
    for d, m in per.items():
        lines.append(f"{d:18s} {m['rms_error']:11.3e} {m['rms_error_final']:11.3e} "
                     f"{m['max_abs_v']:8.3f} {m['bounded']}")
    if ratio is not None:
        lines.append(f"final-window RMS: no_inverse / adaptive_inverse = {ratio:.1f}")

    def plot(outdir: Path) -> list[Path]:
        return _plot(responses, Path(outdir), name.replace("-", "_"))

    return ScenarioResult(metrics=payload, summary="\n".join(lines), plot=plot)


def run(t_final: float | None = None, deadzone: float = 0.05, **options: Any) -> ScenarioResult:
    """Run the three designs of ``aircraft-mrac``.

    Examples
    --------
    >>> SCENARIO.name, SCENARIO.run is run
    ('aircraft-mrac', True)
    """
    return run_designs("aircraft-mrac", t_final, deadzone, None, **options)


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
        ax.plot(first.time, _signal(first, "y_m")[i], "k:", label="y_m (reference model)")
        for d, res in responses.items():
            ax.plot(res.time, _signal(res, "y")[i], label=d)
        ax.set_ylabel(f"{names[i]} [rad]")
        ax.grid(True)
    axes[0].legend(fontsize=7)
    axes[0].set_title("Outputs vs reference")
    axes[1].set_xlabel("t [s]")
    for key, sig, title, label in (("errors", "e", "Tracking errors", "e_{} [rad]"),
                                   ("controls", "v", "Surface commands v", "v_{} [rad]")):
        fig2, axes2 = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        for i, ax in enumerate(axes2):
            for d, res in responses.items():
                ax.plot(res.time, _signal(res, sig)[i], label=d)
            ax.set_ylabel(label.format(names[i] if sig == "e" else surfaces[i]))
            ax.grid(True)
        axes2[0].legend(fontsize=7)
        axes2[0].set_title(title)
        axes2[1].set_xlabel("t [s]")
        paths.append(outdir / f"{stem}_{key}.png")
        fig2.tight_layout()
        fig2.savefig(paths[-1], dpi=100)
        plt.close(fig2)
    paths.insert(0, outdir / f"{stem}_outputs.png")
    fig.tight_layout()
    fig.savefig(paths[0], dpi=100)
    plt.close(fig)
    if "adaptive_inverse" in responses:
        res = responses["adaptive_inverse"]
        th = _signal(res, "thetaN")
        fig3, axes3 = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        labels = ("m_r", "m_r b_r", "m_l", "m_l b_l")
        for i, ax in enumerate(axes3):
            for j in range(4):
                ax.plot(res.time, th[4 * i + j], label=labels[j])
            ax.set_ylabel(f"{surfaces[i]} estimates")
            ax.grid(True)
        axes3[0].legend(fontsize=7, ncol=4)
        axes3[0].set_title("Adaptive dead-zone inverse parameter estimates")
        axes3[1].set_xlabel("t [s]")
        paths.append(outdir / f"{stem}_estimates.png")
        fig3.tight_layout()
        fig3.savefig(paths[-1], dpi=100)
        plt.close(fig3)
    return paths


_width = positive_float_up_to(0.3, "dead-zone width (rad)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--deadzone WIDTH``: dead-zone half-width (rad) on rudder and aileron."""
    parser.add_argument("--deadzone", type=_width, default=0.05, metavar="WIDTH",
                        help="dead-zone half-width b_r = -b_l in rad (default 0.05)")


SCENARIO = Scenario(
    name="aircraft-mrac",
    summary="747 lateral MRAC: LDU adaptive control with adaptive dead-zone inverses",
    run=run,
    add_arguments=add_arguments,
    report_options={"t_final": 80.0},
    papers="Tao & Burkholder (2011): eqs. (5)-(15), (16)-(27), (54)-(93)",
    order=20,
)
