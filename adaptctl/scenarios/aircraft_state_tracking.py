"""``aircraft-state-tracking``: 747 state tracking with unknown ``(A, B)`` and dead-zones.

Tao & Burkholder (2011), eqs. (105)-(118): reference model ``x_m' = A_m x_m + B_m r``, controller
(111) (the structure (66) with ``Theta_0 = I - U``) and the laws
``Theta_i' = -sign(d*_i) Gamma_i ebar_i omega_i``, ``ebar = (B_m L_0)^T P e_x``,
``P A_m + A_m^T P = -Q`` (certified with :func:`analysis.lyapunov_certificate`), for
``K_p = K_2*^-1 = L_0 D* U`` with ``L_0`` known.  Designs: ``adaptive_inverse``
(:func:`mrac.state_tracking_adaptive_controller` with :func:`blocks.adaptive_deadzone_inverse`),
``no_inverse`` (the same adaptive controller, ``v = u_d``) and ``fixed_nominal`` (the nominal
matching gains, no adaptation, no inverse).

Choices: ``y = [psi, phi]``; the nominal model has 10 % less control effectiveness
(``B_nom = 0.9 B``); ``A_m = A + B_nom K_lqr^T`` from an LQR design on the nominal model
(``Q = diag(0.1, 1, 1, 4, 4)``, ``R = diag(100, 100)``, slow enough for realistic deflections)
and ``B_m = B_nom K_2`` with unit DC gain from ``r`` to ``y``.  Both are matchable by the real
aircraft (``A_m - A`` and ``B_m`` lie in the range of ``B``), and ``L_0`` of
``K_p = K_2*^-1`` is the same for the nominal and the real ``B`` (a scalar factor does not change
it).  The command shape, dead-zones, inverse initialisation and box are those of ``aircraft-mrac``;
the command amplitude is 0.02 rad because this reference model asks for about 0.28 rad of
surface already at that level (heading is tracked through the slow spiral/heading modes).
``P`` (``Q = I``) is badly scaled (eigenvalues 0.3 ... 7e3, from the slow modes of ``A_m``), so
the unnormalised gradient laws are stiff: gains ``Gamma = 2`` on the inverse parameters and
0.003 on the others keep the fixed-step RK4 (20 ms) integration stable.

Metrics as in ``aircraft-mrac`` but with ``e = e_x = x - x_m`` (``rms_error`` is the RMS of
``|e_x|``), plus the Lyapunov certificate (solver status, residual, smallest eigenvalue of P).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import control
import numpy as np

from adaptctl.scenarios import Scenario, ScenarioResult
from adaptctl.scenarios.aircraft_mrac import (
    OUTPUT_DT,
    STEP,
    THETA_N_BOUNDS,
    _plot,
    _positive,
    _signal,
    add_arguments,
    reference,
)
from analysis import initial_state, lyapunov_certificate, rk4_options
from analysis import simulate as fast_simulate
from blocks import adaptive_deadzone_inverse, deadzone
from mrac import (
    closed_loop,
    nominal_controller,
    state_reference_model,
    state_tracking_adaptive_controller,
    state_tracking_parameters,
)
from plants import aircraft_lateral

__all__ = ["SCENARIO", "DESIGNS", "SETTINGS", "reference_model", "simulation_problem",
           "simulate", "run"]

DESIGNS = ("adaptive_inverse", "no_inverse", "fixed_nominal")
T_FINAL = 80.0
SETTINGS = dict(amplitude=0.02, gamma_inverse=2.0, gamma=0.003, model_error=0.1,
                lqr_q=(0.1, 1.0, 1.0, 4.0, 4.0), lqr_r=100.0)


def reference_model(settings: dict[str, Any] | None = None) -> dict[str, Any]:
    """``A_m, B_m`` from the nominal model, the true and nominal parameters, ``P``.

    Examples
    --------
    >>> rm = reference_model()
    >>> bool(np.all(np.linalg.eigvals(rm["Am"]).real < 0)), rm["certificate"].status
    (True, 'optimal')
    """
    s = dict(SETTINGS if settings is None else settings)
    P = aircraft_lateral(outputs=("psi", "phi"))
    A, B, C = (np.asarray(m, dtype=float) for m in (P.A, P.B, P.C))
    me = float(s["model_error"])
    if not 0 <= me < 1:
        raise ValueError(f"model_error must be in [0, 1), got {me}")
    Bn = (1 - me) * B
    K, _, _ = control.lqr(A, Bn, np.diag(s["lqr_q"]), float(s["lqr_r"]) * np.eye(2))
    Am = A - Bn @ K
    K2n = -np.linalg.inv(C @ np.linalg.inv(Am) @ Bn)
    Bm = Bn @ K2n
    cert = lyapunov_certificate(Am, np.eye(5))
    return dict(plant=P, A=A, B=B, C=C, Am=Am, Bm=Bm, certificate=cert,
                nominal=state_tracking_parameters(
                    A, Bn, Am, Bm, theta_n=np.array([[1.0, 0.0, 1.0, 0.0]] * 2)),
                nominal0=state_tracking_parameters(A, Bn, Am, Bm))


def _loop(design: str, width: float, settings: dict[str, Any]):
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {DESIGNS}, got {design!r}")
    width = _positive(width, "deadzone width")
    rm = reference_model(settings)
    P, Am, Bm, C = rm["plant"], rm["Am"], rm["Bm"], rm["C"]
    nom, nom0 = rm["nominal"], rm["nominal0"]
    signs = np.sign(nom.d)
    nl = deadzone([1.0, 1.0], [1.0, 1.0], [width] * 2, [-width] * 2)
    g, gi = settings["gamma"], settings["gamma_inverse"]
    if design == "fixed_nominal":
        ctrl, inv = nominal_controller(nom.K1, nom.K2), None
    elif design == "no_inverse":
        ctrl = state_tracking_adaptive_controller(Am, Bm, nom0.L0, signs, inverse=False,
                                                  initial=nom0, gamma_theta=g,
                                                  name="no_inverse_controller")
        inv = None
    else:
        gains = [np.concatenate([np.full(4, gi), np.full(q - 4, g)])
                 for q in nom.structure.sizes]
        ctrl = state_tracking_adaptive_controller(Am, Bm, nom.L0, signs, initial=nom,
                                                  gamma_theta=gains,
                                                  theta_n_bounds=THETA_N_BOUNDS)
        inv = adaptive_deadzone_inverse(2)
    loop = closed_loop(P, ctrl, state_reference_model(Am, Bm, C), nonlinearity=nl,
                       inverse=inv, name=f"aircraft_state_{design}")
    return loop, rm


def simulation_problem(t_final: float | None = None, design: str = "adaptive_inverse",
                       deadzone: float = 0.05, **options: Any) -> dict[str, Any]:
    """Arguments of ``control.input_output_response`` for one closed loop.

    Examples
    --------
    >>> prob = simulation_problem(t_final=1.0, design="fixed_nominal")
    >>> prob["sys"].input_labels[:2], prob["inputs"].shape
    (['r[0]', 'r[1]'], (4, 21))
    """
    unknown = set(options) - set(SETTINGS)
    if unknown:
        raise ValueError(f"unknown options {sorted(unknown)}; known: {sorted(SETTINGS)}")
    settings = {**SETTINGS, **options}
    t_final = _positive(T_FINAL if t_final is None else t_final, "t_final")
    loop, _ = _loop(design, deadzone, settings)
    timepts = np.arange(0.0, t_final + OUTPUT_DT / 2, OUTPUT_DT)
    r = reference(timepts, settings["amplitude"], 1.0)
    return {"sys": loop, "timepts": timepts, "inputs": np.vstack([r, np.zeros_like(r)]),
            "X0": initial_state(loop), "solve_ivp_kwargs": rk4_options(STEP)}


def simulate(t_final: float | None = None, design: str = "adaptive_inverse",
             deadzone: float = 0.05, **options: Any) -> control.TimeResponseData:
    """Simulate one design with :func:`analysis.simulate` (the compiled equivalent of
    ``control.input_output_response``); a diverged simulation raises
    :class:`analysis.errors.SimulationDivergedError`."""
    prob = simulation_problem(t_final, design, deadzone, **options)
    return fast_simulate(prob["sys"], prob["timepts"], prob["inputs"], prob["X0"],
                         solve_ivp_kwargs=prob["solve_ivp_kwargs"])


def _metrics(resp: control.TimeResponseData) -> dict[str, Any]:
    ex = _signal(resp, "ex")
    v = _signal(resp, "v")
    y = _signal(resp, "y")
    k = int(np.floor(0.8 * (resp.time.size - 1)))
    sq = np.sum(ex**2, axis=0)
    finite = bool(np.all(np.isfinite(resp.states)) and np.all(np.isfinite(resp.outputs)))
    return {"rms_error": float(np.sqrt(np.mean(sq))),
            "rms_error_final": float(np.sqrt(np.mean(sq[k:]))),
            "max_abs_v": float(np.abs(v).max()),
            "bounded": finite and float(np.abs(v).max()) < 10 and float(np.abs(y).max()) < 10}


def run(t_final: float | None = None, deadzone: float = 0.05, **options: Any) -> ScenarioResult:
    """Run the three designs of ``aircraft-state-tracking``.

    Examples
    --------
    >>> SCENARIO.name, SCENARIO.run is run
    ('aircraft-state-tracking', True)
    """
    responses = {d: simulate(t_final, d, deadzone, **options) for d in DESIGNS}
    per = {d: _metrics(r) for d, r in responses.items()}
    cert = reference_model({**SETTINGS, **options})["certificate"]
    payload = {"scenario": "aircraft-state-tracking", "designs": per,
               "lyapunov": {"status": cert.status, "residual": float(cert.residual),
                            "min_eig_P": float(cert.min_eig)}}
    ratio = (per["no_inverse"]["rms_error_final"]
             / max(per["adaptive_inverse"]["rms_error_final"], 1e-300))
    lines = [f"aircraft-state-tracking: 747 lateral, dead-zone half-width {deadzone} rad, "
             f"horizon {responses['fixed_nominal'].time[-1]:g} s",
             f"Lyapunov certificate P A_m + A_m' P = -I: {cert.status}, residual "
             f"{cert.residual:.2e}, min eig P {cert.min_eig:.3g}",
             f"{'design':18s} {'rms |e_x|':>11s} {'rms_final':>11s} {'max|v|':>8s} bounded"]
    for d, m in per.items():
        lines.append(f"{d:18s} {m['rms_error']:11.3e} {m['rms_error_final']:11.3e} "
                     f"{m['max_abs_v']:8.3f} {m['bounded']}")
    lines.append(f"final-window RMS: no_inverse / adaptive_inverse = {ratio:.1f}")

    def plot(outdir: Path) -> list[Path]:
        return _plot(responses, Path(outdir), "aircraft_state_tracking")

    return ScenarioResult(metrics=payload, summary="\n".join(lines), plot=plot)


SCENARIO = Scenario(
    name="aircraft-state-tracking",
    summary="747 lateral state tracking, (A, B) unknown, adaptive dead-zone inverses",
    run=run,
    add_arguments=add_arguments,
    report_options={"t_final": 80.0},
    papers="Tao & Burkholder (2011): eqs. (95)-(118)",
    order=22,
)
