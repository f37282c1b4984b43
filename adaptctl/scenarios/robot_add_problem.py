"""Set-up of the ``robot-add`` scenario: the simulation problem of one closed loop.

The five-bar robot of Abareghi (2015), Table 4-1, in closed loop with the ADD controller (4-36)
or the plain adaptive backstepping controller (4-38) (:func:`adaptctl.mrac.disturbance_decoupling.
robot_closed_loop`), the disturbance torque of :func:`disturbance_torque`, the time grid (holding
the disturbance window's edges) and the initial pose.  :func:`simulation_problem` gathers them;
:func:`compiled_loop` compiles a problem's loop once, on the engine
:func:`adaptctl.analysis.compile_system` chooses for it, and :func:`simulate` runs one problem.
The scenario itself (:mod:`adaptctl.scenarios.robot_add`) describes the choices.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis import CompiledSystem, compile_system
from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.mrac.disturbance_decoupling import THESIS_ROBOT_GAINS, robot_closed_loop
from adaptctl.mrac.disturbance_decoupling.evidence import reduced_linearization
from adaptctl.mrac.disturbance_decoupling.robot import GAMMA_RANGE, check_gamma
from adaptctl.plants.five_bar import (
    Q0_THESIS,
    QD_THESIS,
    THETA0_THESIS,
    FiveBarModel,
    FiveBarParameters,
    passive_angles,
    simulate_five_bar,
)

__all__ = ["T_FINAL", "DT", "WINDOW", "AMPLITUDE", "OMEGA", "DESIGNS", "DISTURBANCES",
           "CHANNELS", "GAMMA_RANGE", "STIFF_RATE", "SOLVE_IVP_KWARGS", "disturbance_torque",
           "sines_amplitude", "check_disturbance", "checked_initial_pose", "simulation_problem",
           "compiled_loop", "solve", "simulate"]

T_FINAL = 10.0
DT = 0.01
WINDOW = (2.0, 6.0)
AMPLITUDE = (1.0, 0.8, 0.3, 0.3)
OMEGA = (2 * np.pi, np.pi, 2 * np.pi, np.pi)
DESIGNS = ("add", "plain")
#: disturbance channels: the actuated joints (the thesis's) or all four joints
DISTURBANCES = ("active", "all")
CHANNELS = {"active": 2, "all": 4}
#: ADD's term z_2 / (4 gamma^2) makes its loop stiff for small gamma: a loop whose linearisation
#: at the set point has an eigenvalue beyond ``STIFF_RATE`` (1/s) is integrated by the implicit
#: Radau method, any other by RK45.  ``max_step`` keeps the solver from stepping over the onset
#: of the (sampled) disturbance from an exact equilibrium, where the error estimate is zero and
#: the step would grow unchecked.
STIFF_RATE = 2000.0
SOLVE_IVP_KWARGS = {"rtol": 1e-6, "atol": 1e-8, "max_step": 0.05}


def disturbance_torque(
    timepts: ArrayLike,
    amplitude: ArrayLike = AMPLITUDE,
    omega: ArrayLike = OMEGA,
    window: tuple[float, float] = WINDOW,
) -> np.ndarray:
    """Disturbance torques ``d1..dm`` (shape (m, N), ``m = len(amplitude)``), zero outside
    ``window``: ``d_k = A_k sin(omega_k (t - t_on))``.

    Examples
    --------
    >>> d = disturbance_torque([1.0, 2.25, 7.0])
    >>> np.round(d, 3)
    array([[0.   , 1.   , 0.   ],
           [0.   , 0.566, 0.   ],
           [0.   , 0.3  , 0.   ],
           [0.   , 0.212, 0.   ]])
    """
    t = np.asarray(timepts, dtype=float)
    amp = np.asarray(amplitude, dtype=float).reshape(-1, 1)
    om = np.asarray(omega, dtype=float).reshape(-1, 1)
    if amp.shape != om.shape or amp.size not in (2, 4):
        raise ValueError(f"amplitude and omega must both have length 2 (actuated joints) or 4 "
                         f"(all joints), got {amp.size} and {om.size}")
    start, stop = window
    if not stop > start:
        raise ValueError(f"window must satisfy start < stop, got {window}")
    on = (t >= start) & (t <= stop)
    return np.where(on, amp * np.sin(om * (t - start)), 0.0)


def sines_amplitude(options: dict[str, Any], m: int) -> tuple[float, ...]:
    """Channel amplitudes of the scenario's sines: ``options["amplitude"]`` or ``AMPLITUDE[:m]``.

    Examples
    --------
    >>> sines_amplitude({}, 2)
    (1.0, 0.8)
    """
    return tuple(float(a) for a in options.get("amplitude", AMPLITUDE[:m]))


def check_disturbance(disturbance: str) -> str:
    """``disturbance`` if it names one of ``DISTURBANCES``, else a :class:`ValueError`.

    Examples
    --------
    >>> check_disturbance("all")
    'all'
    """
    if disturbance not in DISTURBANCES:
        raise ValueError(f"disturbance must be one of {DISTURBANCES}, got {disturbance!r}")
    return disturbance


def _timepts(t_final: float, dt: float, window: tuple[float, float]) -> np.ndarray:
    """Uniform grid of step ``dt`` on ``[0, t_final]`` plus the window's edges inside it."""
    n = max(int(round(t_final / dt)), 1)
    grid = np.linspace(0.0, t_final, n + 1)
    edges = [e for e in window if 0.0 < e < t_final]
    return np.unique(np.concatenate([grid, edges]))


def checked_initial_pose(initial_pose: ArrayLike | None) -> np.ndarray:
    """The active angles ``(q1, q2)`` (rad) to start from: ``initial_pose`` checked to be a
    regular pose, or the thesis's ``Q0_THESIS`` for None.

    Examples
    --------
    >>> checked_initial_pose(None).tolist()
    [0.0, 0.0]
    """
    if initial_pose is None:
        return Q0_THESIS[:2].copy()
    qa = np.asarray(initial_pose, dtype=float).reshape(-1)
    if qa.shape != (2,) or not np.all(np.isfinite(qa)):
        raise ValueError(f"initial_pose must be two finite active angles (rad), got {qa}")
    try:
        passive_angles(qa)
    except SingularConfigurationError as exc:
        raise SingularConfigurationError(f"initial_pose {np.rad2deg(qa).tolist()} deg is not a "
                                         f"regular pose: {exc}") from None
    return qa


def simulation_problem(
    t_final: float | None = None,
    design: str = "add",
    gamma: float = THESIS_ROBOT_GAINS["gamma"],
    at_set_point: bool = False,
    *,
    disturbance: str = "active",
    initial_pose: ArrayLike | None = None,
    **options: Any,
) -> dict[str, Any]:
    """Arguments of :func:`adaptctl.plants.five_bar.simulate_five_bar` for one closed loop of the
    scenario.

    Parameters
    ----------
    t_final : float, optional
        Horizon in seconds (default ``T_FINAL``).
    design : {"add", "plain"}
    gamma : float
        Attenuation level of the ADD controller, in ``GAMMA_RANGE``
        (:func:`adaptctl.mrac.disturbance_decoupling.robot.check_gamma`).
    at_set_point : bool
        Start at rest at the set point with ``Theta^(0) = Theta`` (zero storage: the L2-gain
        runs) instead of the initial pose with the thesis's estimate.
    disturbance : {"active", "all"}
        Disturbance channels (see :mod:`adaptctl.scenarios.robot_add`); the ADD law is derived
        for them.
    initial_pose : array_like, optional
        Active angles ``(q1, q2)`` in rad to start from (default the thesis's ``Q0_THESIS``).
    **options
        ``amplitude``, ``omega``, ``window`` of :func:`disturbance_torque` (``amplitude`` and
        ``omega`` default to the first ``m`` entries of ``AMPLITUDE``, ``OMEGA``); ``dt`` (grid
        step, default ``DT``).

    Returns
    -------
    dict
        ``sys``, ``timepts``, ``inputs``, ``X0``, ``solve_ivp_kwargs``.

    Examples
    --------
    >>> prob = simulation_problem(t_final=1.0)
    >>> prob["sys"].nstates, prob["inputs"].shape, prob["X0"].shape
    (14, (2, 101), (14,))
    """
    t_final = T_FINAL if t_final is None else float(t_final)
    if not (np.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be finite and positive, got {t_final}")
    gamma = check_gamma(gamma)
    disturbance = check_disturbance(disturbance)
    dt = float(options.pop("dt", DT))
    if not (np.isfinite(dt) and 0 < dt <= t_final):
        raise ValueError(f"dt must be in (0, t_final], got {dt}")
    unknown = set(options) - {"amplitude", "omega", "window"}
    if unknown:
        raise ValueError(f"unknown options {sorted(unknown)}")
    m = CHANNELS[disturbance]
    options.setdefault("amplitude", AMPLITUDE[:m])
    options.setdefault("omega", OMEGA[:m])
    if np.size(options["amplitude"]) != m:
        raise ValueError(f"amplitude must have length {m} for disturbance={disturbance!r}, got "
                         f"{np.size(options['amplitude'])}")
    window = tuple(options.get("window", WINDOW))
    model = FiveBarModel()
    theta = FiveBarParameters().theta
    qd = QD_THESIS[:2]
    if design not in DESIGNS:
        raise ValueError(f"design must be 'add' or 'plain', got {design!r}")
    sys = robot_closed_loop(model, theta, qd, design=design, gamma=gamma,
                            name=f"robot_{design}", disturbance=disturbance)
    timepts = _timepts(t_final, dt, window)
    inputs = disturbance_torque(timepts, **options)
    at_rest = np.concatenate([qd, [0.0, 0.0], theta])
    if at_set_point:
        X0 = at_rest
    else:
        X0 = np.concatenate([checked_initial_pose(initial_pose), [0.0, 0.0], THETA0_THESIS])
    rate = float(np.abs(np.linalg.eigvals(reduced_linearization(sys, at_rest).A)).max())
    method = "Radau" if rate > STIFF_RATE else "RK45"
    return {"sys": sys, "timepts": timepts, "inputs": inputs, "X0": X0,
            "solve_ivp_kwargs": {"method": method, **SOLVE_IVP_KWARGS}}


def compiled_loop(prob: dict[str, Any], reused: bool = False) -> CompiledSystem:
    """The problem's loop compiled once (kept in ``prob["compiled"]``), on the library's
    default engine.

    :func:`adaptctl.analysis.compile_system` with ``engine=None`` chooses the engine as
    :func:`adaptctl.analysis.simulate` does.  ``reused`` (the scenario simulates loops of this
    structure again and again, and they share one compiled module) counts as a long run for
    ``auto``; otherwise the problem's one run (its ``timepts`` and ``solve_ivp_kwargs``) is
    weighed.

    Examples
    --------
    >>> prob = simulation_problem(t_final=0.1, design="plain")
    >>> compiled_loop(prob) is compiled_loop(prob)
    True
    """
    if "compiled" not in prob:
        if reused:
            prob["compiled"] = compile_system(prob["sys"], engine=None)
        else:
            prob["compiled"] = compile_system(prob["sys"], engine=None,
                                              timepts=prob["timepts"],
                                              solve_ivp_kwargs=prob["solve_ivp_kwargs"])
    return prob["compiled"]


def solve(prob: dict[str, Any], inputs: np.ndarray | None = None) -> control.TimeResponseData:
    """Run the problem (with ``inputs`` in place of its own, if given) on its compiled loop.

    Examples
    --------
    >>> prob = simulation_problem(t_final=0.1, design="plain")
    >>> solve(prob, np.zeros_like(prob["inputs"])).outputs.shape
    (10, 11)
    """
    return simulate_five_bar(compiled_loop(prob), prob["timepts"],
                             prob["inputs"] if inputs is None else inputs, prob["X0"],
                             states=(0, 1), return_states=True,
                             solve_ivp_kwargs=prob["solve_ivp_kwargs"])


def simulate(t_final: float | None = None, design: str = "add",
             gamma: float = THESIS_ROBOT_GAINS["gamma"], at_set_point: bool = False,
             **options: Any) -> control.TimeResponseData:
    """Simulate one closed loop of the scenario (see :func:`simulation_problem`).

    Outputs ``q1..q4, dq1, dq2, tau1, tau2, z1_1, z1_2``; a singular pose raises
    :class:`~adaptctl.analysis.errors.SingularConfigurationError` (:func:`adaptctl.plants.five_bar.
    simulate_five_bar`).

    Examples
    --------
    >>> res = simulate(t_final=0.2, design="plain")
    >>> res.outputs.shape
    (10, 21)
    """
    return solve(simulation_problem(t_final, design, gamma, at_set_point, **options))
