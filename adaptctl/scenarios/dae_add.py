r"""``dae-add``: a Cartesian pendulum (index-3 DAE) taken from its equations to an ADD controller.

The plant is written as equations and handed to :func:`adaptctl.mrac.design_add`; nothing else is
derived by hand.  A point mass (unit mass) on a massless rod of length ``L = LENGTH`` moves in
the vertical plane; its position ``(px, py)`` and velocity ``(vx, vy)`` are the differential
variables, the rod force per unit length ``lam`` the algebraic variable::

    px' = vx,                  vx' = -lam px - u py - b vx + w
    py' = vy,                  vy' = -lam py + u px - b vy - g
    0   = px^2 + py^2 - L^2                                  (holonomic constraint)
    y   = px                                                 (horizontal position)

``u`` is a force perpendicular to the rod (per unit length; the motor torque at the pivot is
``L^2 u``), ``w`` a horizontal disturbance force on the mass, and the viscous friction ``b`` and
the gravitational acceleration ``g`` are the unknown parameters ``theta = (b, g)`` (true values
``THETA``, initial estimate ``THETA_HAT0``): the position constraint must be differentiated
three times to determine ``lam`` (differential index 3), and Algorithms 2 and 3 find the
hidden constraints ``px^2 + py^2 = L^2``, ``px vx + py vy = 0`` and the coordinates
``zeta = (px, vx)`` with ``zeta2' = v + theta^T phi + psi w``, ``phi = (-zeta2, zeta1 py / L^2)``
and ``psi = 1 - zeta1^2 / L^2`` (``py = -sqrt(L^2 - zeta1^2)``, the branch through the hanging
operating point).  The controller drives ``px`` to the set point ``REFERENCE`` (the mass starts
hanging at rest, ``px = 0``).

Runs (horizon ``t_final``, grid ``DT``; the index-reduced DAE with Baumgarte stabilisation,
rate ``BAUMGARTE``, integrated by :func:`adaptctl.analysis.simulation.simulate`):

* ``main``: from the hanging pose with ``THETA_HAT0``, under the disturbance ``w`` of
  :func:`burst` (a sine on ``WINDOW``).  It gives the convergence (``final_error`` ``|y - r|``
  at the end, ``rms_error_final`` over the last ``FINAL_WINDOW`` s, both after the
  disturbance is gone), the constraint drift (largest hidden-constraint residual
  ``max_constraint_drift``), and the dissipation inequality ``int |z|^2 <= gamma^2 int |d|^2 +
  V(0)`` with ``z = y - r``, ``d = w`` and the design's storage ``V``: ``dissipation_slack`` is
  the right side minus the left side at the end, ``dissipation_min_running_slack`` the
  smallest ``gamma^2 int_0^t |d|^2 + V(0) - V(t) - int_0^t |z|^2`` over ``t`` (both must be
  ``>= 0``; the running slack is 0 at ``t = 0`` by construction).  The adaptation gain
  ``ADAPTATION_GAIN`` is large on ``g`` so that the estimate of gravity, 8 % low at the start,
  is learnt within the horizon (the friction estimate need not converge: one output does not
  excite both parameter directions).  The same run on the standardized ODE
  (:meth:`adaptctl.mrac.ADDDesign.
  standardized_closed_loop`) gives ``max_output_difference_ode`` (largest ``|y_DAE - y_ODE|``).
* ``l2``: from zero storage (at rest at the set point, ``theta_hat(0) = theta``) under each
  signal of :func:`disturbance_family`: sines of ``0.5`` and ``3`` rad/s, a sine at the peak
  frequency of the linearised loop (when it is not 0 rad/s; a peak at 0 is the direction of
  the step), a logarithmic chirp over 0.1-20 rad/s, a step at 0.5 s,
  and seeded band-limited noise (white Gaussian noise, seed ``NOISE_SEED``, through a
  4th-order Butterworth low-pass at 5 rad/s), each scaled to amplitude (or RMS) ``D_AMPLITUDE``.
  ``l2_gain`` is the largest ``|z|_2 / |d|_2``, ``l2_gains`` every ratio; the theory guarantees
  ``l2_gain <= gamma``.  ``l2_gain_linearized`` is the certified H-infinity norm
  (:func:`adaptctl.analysis.hinf_bound`) of the standardized loop linearised at the set point with
  the estimate frozen at the truth.
"""

from __future__ import annotations

import argparse
from functools import lru_cache
from pathlib import Path
from typing import Any

import control
import numpy as np
import scipy.signal
from scipy.integrate import cumulative_trapezoid, trapezoid

from adaptctl.analysis import hinf_bound, l2_gain
from adaptctl.analysis.dae import SemiExplicitDAE
from adaptctl.analysis.simulation import simulate
from adaptctl.argtypes import positive_float
from adaptctl.mrac import ADDDesign, design_add
from adaptctl.scenarios import Scenario, ScenarioResult

__all__ = ["SCENARIO", "pendulum_dae", "design", "burst", "disturbance_family", "run"]

LENGTH = 1.0
GRAVITY = 9.81
THETA = (0.4, GRAVITY)                 # (b, g)
THETA_HAT0 = (0.0, 9.0)
REFERENCE = 0.4
GAMMA = 0.1
GAINS = [[1.0, 2.0]]
ADAPTATION_GAIN = (20.0, 200.0)
T_FINAL = 10.0
DT = 0.01
WINDOW = (2.0, 6.0)
FINAL_WINDOW = 2.0
D_AMPLITUDE = 0.5
NOISE_SEED = 14
BAUMGARTE = 10.0
#: ``max_step`` keeps the solver from stepping over the onset of a disturbance from an exact
#: equilibrium (the zero-storage runs), where the error estimate is zero.
SOLVE_IVP_KWARGS = {"method": "RK45", "rtol": 1e-7, "atol": 1e-9, "max_step": 0.05}
OPERATING_POINT = {"px": REFERENCE, "py": -np.sqrt(LENGTH**2 - REFERENCE**2), "vx": 0.0,
                   "vy": 0.0}


def pendulum_dae(length: float = LENGTH) -> SemiExplicitDAE:
    """The scenario's plant, from its equations (see the module docstring).

    Examples
    --------
    >>> from adaptctl.analysis.dae import differential_index
    >>> dae = pendulum_dae()
    >>> dae.parameter_names, differential_index(dae)
    (('b', 'g'), 3)
    """
    length = float(length)
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"length must be finite and positive, got {length}")
    return SemiExplicitDAE.from_strings(
        x=["px", "py", "vx", "vy"], z=["lam"],
        xdot=["vx", "vy", "-lam*px - u*py - b*vx + w", "-lam*py + u*px - b*vy - g"],
        constraint=["px^2 + py^2 - L^2"], u=["u"], y=["px"], theta=["b", "g"], w=["w"],
        constants={"L": length}, name="pendulum", output_names=["px"])


@lru_cache(maxsize=8)
def design(gamma: float = GAMMA) -> ADDDesign:
    """:func:`adaptctl.mrac.design_add` for :func:`pendulum_dae` at the hanging set point.

    Examples
    --------
    >>> d = design()
    >>> d.index, d.standardized.relative_degrees
    (3, [2])
    """
    return design_add(pendulum_dae(), gamma=gamma, c=GAINS, adaptation_gain=ADAPTATION_GAIN,
                      point=OPERATING_POINT)


def _grid(t_final: float) -> np.ndarray:
    t_final = float(t_final)
    if not (np.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be finite and positive, got {t_final}")
    return np.linspace(0.0, t_final, int(round(t_final / DT)) + 1)


def burst(timepts, amplitude: float = D_AMPLITUDE, omega: float = np.pi,
          window: tuple[float, float] = WINDOW) -> np.ndarray:
    """The main run's disturbance: ``amplitude sin(omega (t - t_on))`` on ``window``, else 0.

    Examples
    --------
    >>> np.round(burst([1.0, 2.5, 7.0]), 3)
    array([0. , 0.5, 0. ])
    """
    t = np.asarray(timepts, dtype=float)
    on = (t >= window[0]) & (t <= window[1])
    return np.where(on, amplitude * np.sin(omega * (t - window[0])), 0.0)


def disturbance_family(timepts, omega_peak: float | None = None) -> dict[str, np.ndarray]:
    """The zero-storage disturbances of the L2 evidence (see the module docstring).

    Examples
    --------
    >>> fam = disturbance_family(np.linspace(0.0, 4.0, 401), omega_peak=1.5)
    >>> sorted(fam), round(float(np.sqrt(np.mean(fam["noise"] ** 2))), 6)
    (['chirp', 'noise', 'sine_0.5', 'sine_3', 'sine_peak', 'step'], 0.5)
    """
    t = np.asarray(timepts, dtype=float)
    a = D_AMPLITUDE
    fam = {"sine_0.5": a * np.sin(0.5 * t), "sine_3": a * np.sin(3.0 * t)}
    if omega_peak is not None and np.isfinite(omega_peak) and omega_peak > 0:
        fam["sine_peak"] = a * np.sin(omega_peak * t)
    fam["chirp"] = a * scipy.signal.chirp(t, f0=0.1 / (2 * np.pi), t1=t[-1],
                                          f1=20.0 / (2 * np.pi), method="logarithmic",
                                          phi=-90.0)
    fam["step"] = np.where(t >= 0.5, a, 0.0)
    rng = np.random.default_rng(NOISE_SEED)
    white = rng.standard_normal(t.size)
    b, den = scipy.signal.butter(4, 5.0, fs=2 * np.pi / (t[1] - t[0]))
    noise = scipy.signal.lfilter(b, den, white)
    fam["noise"] = a * noise / np.sqrt(np.mean(noise**2))
    return fam


def _linearized(d: ADDDesign) -> tuple[control.StateSpace, Any]:
    """Standardized loop linearised at the set point, estimate frozen at the truth."""
    loop = d.standardized_closed_loop(THETA, theta_hat0=THETA)
    n = len(d.standardized.state_symbols)
    zeta0 = np.zeros(n)
    zeta0[0] = REFERENCE
    lin = control.linearize(loop, np.concatenate([zeta0, THETA]), [REFERENCE, 0.0])
    A, B, C = lin.A[:n, :n], lin.B[:n, 1:], lin.C[:1, :n]
    sys = control.ss(A, B, C, np.zeros((1, B.shape[1])))
    return sys, hinf_bound(sys)


def _consistent(d: ADDDesign, px: float) -> np.ndarray:
    return d.regularization.consistent_state([px, -LENGTH, 0.0, 0.0], fixed=["px", "vx"])


def _run_dae(d: ADDDesign, t, w, x0, theta_hat0):
    loop = d.closed_loop(THETA, theta_hat0=theta_hat0, alpha=BAUMGARTE)
    U = np.vstack([np.full_like(t, REFERENCE), w])
    return simulate(loop, t, U, X0=np.concatenate([x0, theta_hat0]), return_states=True,
                    solve_ivp_kwargs=dict(SOLVE_IVP_KWARGS))


def run(t_final: float = T_FINAL, gamma: float = GAMMA) -> ScenarioResult:
    """Design, the main run, the L2 family, and metrics and plots.

    Examples
    --------
    >>> SCENARIO.name, SCENARIO.run is run
    ('dae-add', True)
    """
    t = _grid(t_final)
    d = design(float(gamma))
    n = d.dae.n
    # main run: hanging start, wrong estimate, a disturbance burst
    x0 = _consistent(d, 0.0)
    w_main = burst(t)
    main = _run_dae(d, t, w_main, x0, np.array(THETA_HAT0))
    ode = simulate(d.standardized_closed_loop(THETA, theta_hat0=THETA_HAT0), t,
                   np.vstack([np.full_like(t, REFERENCE), w_main]),
                   X0=np.concatenate([d.coordinates(x0), THETA_HAT0]),
                   solve_ivp_kwargs=dict(SOLVE_IVP_KWARGS))
    e = main.outputs[0] - REFERENCE
    drift = max(float(np.abs(d.regularization.hidden_residual(x)).max())
                for x in main.states[:n].T)
    V = np.array([d.storage(s[:n], s[n:], THETA, REFERENCE) for s in main.states.T])
    int_z = cumulative_trapezoid(e**2, t, initial=0.0)
    int_d = cumulative_trapezoid(w_main**2, t, initial=0.0)
    running = d.gamma**2 * int_d + V[0] - V - int_z
    final = t >= t[-1] - min(FINAL_WINDOW, t[-1] / 2)
    # L2 family from zero storage
    lin, cert = _linearized(d)
    xs = _consistent(d, REFERENCE)
    gains, l2_runs = {}, {}
    for name, w in disturbance_family(t, cert.omega_peak).items():
        resp = _run_dae(d, t, w, xs, np.array(THETA))
        gains[name] = l2_gain(t, w, resp.outputs[0] - REFERENCE)
        l2_runs[name] = (w, resp.outputs[0] - REFERENCE)
    worst = max(gains, key=gains.get)
    metrics = {
        "scenario": "dae-add",
        "gamma": d.gamma,
        "index": d.index,
        "characteristic_numbers": list(d.standardization.characteristic_numbers),
        "reference": REFERENCE,
        "l2_gain": gains[worst],
        "l2_gain_worst_signal": worst,
        "l2_gains": gains,
        "l2_gain_linearized": float(cert.gamma),
        "omega_peak_linearized": float(cert.omega_peak),
        "dissipation": {
            "int_z2": float(int_z[-1]),
            "gamma2_int_d2": float(d.gamma**2 * int_d[-1]),
            "V0": float(V[0]),
            "slack": float(d.gamma**2 * int_d[-1] + V[0] - int_z[-1]),
            "min_running_slack": float(running.min()),
        },
        "final_error": float(abs(e[-1])),
        "rms_error_final": float(np.sqrt(trapezoid(e[final] ** 2, t[final])
                                         / (t[final][-1] - t[final][0]))),
        "max_abs_u": float(np.abs(main.outputs[1]).max()),
        "theta_hat_final": main.states[n:, -1].tolist(),
        "max_constraint_drift": drift,
        "max_output_difference_ode": float(np.abs(main.outputs[0] - ode.outputs[0]).max()),
    }
    lines = [
        f"dae-add: Cartesian pendulum (index {d.index}, rho = "
        f"{d.standardization.characteristic_numbers}), gamma = {d.gamma}, horizon {t[-1]:g} s",
        f"worst-case L2 gain {gains[worst]:.4g} ({worst}) "
        f"{'<=' if gains[worst] <= d.gamma else '>'} gamma = {d.gamma}; linearised "
        f"H-infinity norm {cert.gamma:.4g} at {cert.omega_peak:.3g} rad/s",
        "  " + ", ".join(f"{k} {v:.3g}" for k, v in gains.items()),
        f"dissipation: int z^2 = {int_z[-1]:.4g} <= gamma^2 int d^2 + V(0) = "
        f"{d.gamma**2 * int_d[-1] + V[0]:.4g} (slack {metrics['dissipation']['slack']:.3g}, "
        f"min running slack {running.min():.3g})",
        f"final |y - r| = {metrics['final_error']:.3g}, constraint drift {drift:.3g}, "
        f"|y_DAE - y_ODE| <= {metrics['max_output_difference_ode']:.3g}",
    ]

    def plot(outdir: Path) -> list[Path]:
        return _plot(Path(outdir), t, main, ode, w_main, l2_runs, gains, d.gamma)

    return ScenarioResult(metrics=metrics, summary="\n".join(lines), plot=plot)


def _plot(outdir, t, main, ode, w_main, l2_runs, gains, gamma) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    axes[0].plot(t, main.outputs[0], label="px, DAE loop")
    axes[0].plot(t, ode.outputs[0], "--", label="px, standardized ODE loop")
    axes[0].axhline(REFERENCE, color="k", lw=0.8, label="reference")
    axes[0].set_ylabel("px [m]")
    axes[0].legend()
    axes[1].plot(t, main.outputs[1])
    axes[1].set_ylabel("u [N/m]")
    axes[2].plot(t, w_main)
    axes[2].set_ylabel("w [N]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True)
    axes[0].set_title("dae-add: Cartesian pendulum under design_add")
    fig.tight_layout()
    paths.append(outdir / "dae_add_response.png")
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    names = list(gains)
    ax.bar(names, [gains[k] for k in names])
    ax.axhline(gamma, color="r", label=f"gamma = {gamma}")
    ax.set(ylabel="|z|_2 / |d|_2", title="L2 ratios from zero storage")
    ax.legend()
    ax.grid(True, axis="y")
    fig.tight_layout()
    paths.append(outdir / "dae_add_l2.png")
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)
    return paths


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--gamma G``: attenuation level of the design."""
    parser.add_argument("--gamma", type=positive_float, default=GAMMA, metavar="G",
                        help=f"attenuation level gamma > 0 (default {GAMMA:g})")


SCENARIO = Scenario(
    name="dae-add",
    summary="index-3 pendulum DAE taken by design_add from equations to an ADD controller",
    run=run,
    add_arguments=add_arguments,
    report_options={"t_final": 10.0},
    papers="Abareghi (2015): Section 2.1.2, Algorithms 1-3, eq. (2-46), eqs. (3-15)-(3-43), "
           "Definition 3.1",
    order=60,
)
