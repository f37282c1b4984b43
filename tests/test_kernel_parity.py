"""Parity of every numba kernel with its block's Python law, on hostile draws.

One parametrised test, :func:`test_kernel_agrees_with_python_law`, runs every case of
:data:`CASES`. It draws points, evaluates the block's Python ``updfcn``/``outfcn`` (the
reference) and the kernel's ``update``/``output`` and in-place ``update_into``/``output_into``
(into a NaN-filled buffer with NaN-filled scratch), and asks for the same values: NaN for NaN,
the same infinities, the finite entries equal. The elementwise blocks (dead zone, backlash,
hysteresis, sources) get every entry hostile (NaN, +-inf, signed zeros, huge, tiny and
subnormal values, any float) and must agree bit for bit; the matrix laws get a valid
finite-scale point and that point with single entries NaN or +-inf, and agree to round-off.
The coverage test, :func:`test_every_kernel_has_a_parity_case`, reads every
``lazy_kernel(module, factory, ...)`` of the library's source and fails when a kernel is reached
by no case, so a new kernel cannot go untested.

Not ``slow``: the kernels are compiled once per machine (numba's ``cache=True``), so the cost
after the first run is the draws. Blocks are built through their public factories only and the
kernels reached through :func:`~adaptctl.analysis.simulation.kernels.kernel_of` (kernel modules
are an implementation detail and move).
"""

from __future__ import annotations

import ast
import functools
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given, note, settings
from hypothesis import strategies as st

from adaptctl import blocks
from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.analysis.simulation import initial_state
from adaptctl.analysis.simulation.kernels import KERNEL_ATTRIBUTE, kernel_of

#: every float a signal can carry: ordinary values, the IEEE specials and the extremes
SPECIAL = [0.0, -0.0, np.nan, np.inf, -np.inf, 1e300, -1e300, 1e-300, -1e-300, 5e-324]
HOSTILE = st.one_of(st.floats(-5.0, 5.0), st.sampled_from(SPECIAL),
                    st.floats(allow_nan=True, allow_infinity=True))
NONFINITE = [np.nan, np.inf, -np.inf]
EMPTY = np.zeros(0)


# ---------------------------------------------------------------------------- the blocks
# Small designs (two channels), shared by several cases and built once.

DZ = ([1.0, 2.5], [0.7, 1.2], [0.2, 0.0], [-0.1, -0.4])           # mr, ml, br, bl
BL = dict(m=[0.85, 1.2], cr=[0.04, 0.3], cl=[-0.03, -0.5])
HY = dict(m=[0.9, 1.15], mt=[0.3, 0.25], cr=[0.04, 0.3], cl=[-0.03, -0.5])
TAU = 0.02
THETA_N_BOX = ([0.5, 0.0, 0.5, -0.3], [2.0, 0.3, 2.0, 0.0])
DAE_POINT = np.array([0.3, -0.95, 0.0, 0.0])
BACKSTEPPING_THETA = np.array([-0.7, 1.2])


@functools.cache
def _aircraft(dt: float | None):
    """The 747 lateral model with outputs psi, phi (two channels) and its interactor."""
    from adaptctl.analysis import interactor
    from adaptctl.plants import aircraft_lateral
    P = aircraft_lateral(outputs=("psi", "phi"), dt=dt)
    return P, (interactor(P, a=-float(np.exp(-0.5 * dt))) if dt else interactor(P, a=0.5))


def _output_tracking(kind: str):
    from dataclasses import replace

    from adaptctl.mrac import (
        LeastSquares,
        Normalisation,
        ldu_adaptive_controller,
        sdu_adaptive_controller,
    )
    dt = 0.05 if kind.startswith("ldu-discrete") else None
    P, xi = _aircraft(dt)
    if kind == "sdu":
        return sdu_adaptive_controller(xi, P.nstates, [-1.0, 1.0], inverse=True,
                                       theta_n_bounds=THETA_N_BOX)
    if kind == "ldu-no-inverse":
        return ldu_adaptive_controller(xi, P.nstates, [-1.0, 1.0], inverse=False)
    if kind == "ldu":
        return ldu_adaptive_controller(xi, P.nstates, [-1.0, 1.0], inverse=True,
                                       theta_n_bounds=THETA_N_BOX)
    base = ldu_adaptive_controller(xi, P.nstates, [-1.0, 1.0], inverse=True,
                                   theta_n_bounds=THETA_N_BOX, d0=(0.04, 0.05))
    if kind == "ldu-discrete":
        return base
    nt = base.law.n_theta                      # the weighted per-row m_i^2 of design_mrac
    rng = np.random.default_rng(7)
    nz = Normalisation(constant=rng.uniform(1e-3, 1e-1, 2), zeta=rng.uniform(0.1, 10.0, nt),
                       chi=rng.uniform(0.6, 2, 2), eta=rng.uniform(0.6, 2, 1), per_row=True)
    if kind == "ldu-discrete-per-row":
        return ldu_adaptive_controller(xi, P.nstates, [-1.0, 1.0], inverse=True,
                                       theta_n_bounds=THETA_N_BOX, d0=(0.04, 0.05),
                                       normalisation=nz)
    return ldu_adaptive_controller(                         # "ldu-discrete-least-squares"
        xi, P.nstates, [-1.0, 1.0], inverse=True, theta_n_bounds=THETA_N_BOX, d0=(0.04, 0.05),
        normalisation=replace(nz, zeta=np.zeros(nt)),
        least_squares=LeastSquares(weight=[0.03, 0.04], rate=[0.02, 0.05], cap=1e3))


def _state_tracking(kind: str):
    import control

    from adaptctl.mrac.state_tracking import (
        state_tracking_adaptive_controller,
        state_tracking_known_controller,
    )
    P, _ = _aircraft(None)
    A, B, C = (np.asarray(m) for m in (P.A, P.B, P.C))
    K, _, _ = control.lqr(A, B, np.diag([0.1, 1, 1, 4, 4]), np.diag([10.0, 10.0]))
    Am = A - B @ K
    Bm = B @ -np.linalg.inv(C @ np.linalg.inv(Am) @ B)
    if kind == "known":
        return state_tracking_known_controller(
            A, B, Am, Bm, gamma=3.0,
            theta_n_bounds=([0.05, 0.0, 0.05, -1.0], [10.0, 1.0, 10.0, 0.0]))
    return state_tracking_adaptive_controller(
        Am, Bm, np.array([[1.0, 0.0], [0.4, 1.0]]), [1, -1], inverse=True,
        theta_n0=(1.0, 0.0, 0.0, 1.0), gamma_theta=[2.0, 0.5],
        theta_n_bounds=([0.05, -1.0, -1.0, -1.0], [10.0, 1.0, 1.0, 1.0]))


KF_N = 3                                   # states of the Kalman filter's plant


def _kalman():
    import control

    A = np.array([[0.9, 0.1, 0.0], [-0.05, 0.95, 0.1], [0.0, 0.0, 0.8]])
    B = np.array([[0.0, 0.1], [0.1, 0.0], [0.05, 0.05]])
    C = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]])
    G = control.ss(A, B, C, np.zeros((2, 2)), dt=0.1, name="plant")
    return blocks.kalman_filter(G, 1e-3 * np.eye(KF_N), np.diag([1e-2, 2e-2]), name="kf")


@functools.cache
def _robot():
    from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel, FiveBarParameters
    return FiveBarModel(), FiveBarParameters().theta, QD_THESIS[:2]


def _robot_block(kind: str):
    from adaptctl.mrac.disturbance_decoupling import (
        robot_add_controller,
        robot_closed_loop,
        robot_plain_controller,
    )
    model, theta, qd = _robot()
    if kind == "add":
        return robot_add_controller(model, qd)
    if kind == "plain":
        return robot_plain_controller(model, qd)
    return robot_closed_loop(model, theta, qd)


@functools.cache
def _backstepping():
    import sympy as sp

    from adaptctl.mrac.disturbance_decoupling import (
        LowerTriangularSystem,
        design_add_backstepping,
    )
    x1, x2, x3, x4 = sp.symbols("x1 x2 x3 x4")
    th1, th2, w1, w2 = sp.symbols("theta1 theta2 w1 w2")
    sys = LowerTriangularSystem(
        [[x1, x2], [x3, x4]],
        [[[x1, 0], [0, x1 * x3]], [[0, sp.sin(x1)], [x2 * x3, 0]]],
        [[[sp.Rational(1, 2), 0], [0, x2]], [[0, sp.Rational(3, 10)], [x4 / 5, 0]]],
        [th1, th2], [w1, w2])
    return design_add_backstepping(sys, 0.5, c=[[1.0, 1.5], [1.0, 1.5]], adaptation_gain=1.0)


@functools.cache
def _dae_design():
    from adaptctl.analysis.dae import cartesian_pendulum
    from adaptctl.mrac.disturbance_decoupling import design_add
    return design_add(cartesian_pendulum(), gamma=0.2, point=DAE_POINT)


@functools.cache
def _standardization():
    from adaptctl.analysis.dae import cartesian_pendulum, standardize
    return standardize(cartesian_pendulum(), point=DAE_POINT)


def _five_bar():
    from adaptctl.plants.five_bar import five_bar_robot
    return five_bar_robot()


# ---------------------------------------------------------------------------- the draws

def _hostile_vector(data: st.DataObject, n: int, label: str) -> np.ndarray:
    return np.array(data.draw(st.lists(HOSTILE, min_size=n, max_size=n), label=label),
                    dtype=float)


#: a point with at most this many entries gets every single entry NaN, +inf and -inf in turn
SWEEP = 16


def _single_nonfinite(data: st.DataObject, t: float, x: np.ndarray, u: np.ndarray,
                      slots: list[tuple[str, int]]) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """``(t, x, u)`` and copies of it with ONE entry of ``slots`` NaN, +inf or -inf.

    A small block gets every slot with every value (a drift in one entry is then found by any
    draw, not by one draw in ``len(slots)``); a large one up to four slots drawn by hypothesis
    per draw.
    """
    if len(slots) <= SWEEP:
        hits = [(slot, v) for slot in slots for v in NONFINITE]
    else:
        hits = data.draw(st.lists(st.tuples(st.sampled_from(slots), st.sampled_from(NONFINITE)),
                                  max_size=4, unique_by=lambda hit: hit[0]),
                         label="single non-finite entries")
    out = [(t, x, u)]
    for (which, i), value in hits:
        xi, ui = x.copy(), u.copy()
        (xi if which == "x" else ui)[i] = value
        out.append((t, xi, ui))
    return out


def _elementwise(*, time: bool = False, sides: bool = False, lambdas: bool = False,
                 ties: bool = False) -> Callable:
    """Draws for a channel-wise block: every input and state entry hostile.

    A state entry is the designed initial state plus a hostile perturbation, or the hostile
    value itself (so tiny and subnormal states occur too). Entries with structural meaning are
    drawn from their range instead: the discrete backlash inverse's ``side[i]`` in {-1, 0, 1},
    the adaptive hysteresis inverse's ``lambda[i]`` in [0, 1]; ``ties`` copies ``ud[i]`` into
    the memory ``ud_mem[i]`` (the held branch of the backlash inverse). ``time``: a source,
    whose only argument is ``t``. Besides that point, the same point with each single entry
    (``t`` of a source, the other entries) NaN, +inf and -inf: the hostile strategy draws a
    given special value rarely, and a NaN drift must be found in every run.
    """
    def points(data: st.DataObject, sys: Any) -> list[tuple[float, np.ndarray, np.ndarray]]:
        n, m = sys.nstates, sys.ninputs
        t = data.draw(HOSTILE, label="t") if time else 0.0
        dx = _hostile_vector(data, n, "state perturbation")
        own = np.array(data.draw(st.lists(st.booleans(), min_size=n, max_size=n),
                                 label="state entry is the hostile value itself"), dtype=bool)
        x = np.where(own, dx, initial_state(sys) + dx) if n else EMPTY.copy()
        u = _hostile_vector(data, m, "input")
        structural = set()
        for i, label in enumerate(sys.state_labels):
            if sides and label.startswith("side["):
                x[i] = data.draw(st.sampled_from([-1.0, 0.0, 1.0]), label=label)
                structural.add(i)
            if lambdas and label.startswith("lambda["):
                x[i] = data.draw(st.one_of(st.sampled_from([0.0, 0.5, 1.0]),
                                           st.floats(0.0, 1.0)), label=label)
                structural.add(i)
            if ties and label.startswith("ud_mem[") and data.draw(st.booleans(),
                                                                   label=f"tie {label}"):
                x[i] = u[int(label[7:-1])]
        out = _single_nonfinite(data, t, x, u, [("x", i) for i in range(n) if i not in structural]
                                + [("u", j) for j in range(m)])
        if time:
            out += [(v, x, u) for v in NONFINITE]
        return out
    return points


def _around_x0(rng: np.random.Generator, scale: float, sys: Any) -> tuple:
    return (initial_state(sys) + scale * rng.normal(size=sys.nstates),
            scale * rng.normal(size=sys.ninputs))


def _matrix(finite: Callable = _around_x0, scales: tuple = (0.0, 1e-3, 0.1, 1.0),
            hostile_states: Callable | None = None) -> Callable:
    """Draws for a matrix law: a valid finite point, and that point with ONE entry non-finite.

    ``finite(rng, scale, sys) -> (x, u)`` builds a valid state and input from a seed (default:
    the designed initial state plus ``scale`` times a standard normal, inputs likewise; scale 0
    is the initial state at zero input) -- metrics positive definite, poses and DAE states near
    their design points. Then single entries, of ``u`` or of ``x`` (those in
    ``hostile_states(sys)``, default all), are made NaN, +inf or -inf, each in its own copy of
    the point (:func:`_single_nonfinite`).

    Finite extremes (0, 1e300, 5e-324) are not put at arbitrary entries of a matrix law: there
    they reach singular points of the law (a zero coordinate of the DAE feedback) and sums
    whose cancellation leaves a round-off no tolerance derived from the output can bound; the
    elementwise blocks get them everywhere.
    """
    def points(data: st.DataObject, sys: Any) -> list[tuple[float, np.ndarray, np.ndarray]]:
        seed = data.draw(st.integers(0, 2**32 - 1), label="seed")
        scale = data.draw(st.sampled_from(scales), label="scale")
        x, u = (np.array(v, dtype=float) for v in finite(np.random.default_rng(seed), scale, sys))
        states = range(sys.nstates) if hostile_states is None else hostile_states(sys)
        return _single_nonfinite(data, 0.0, x, u, [("x", int(i)) for i in states]
                                 + [("u", j) for j in range(sys.ninputs)])
    return points


def _least_squares_metric(rng, scale, sys):
    """Around x0, with every learned metric ``G_i`` symmetric positive definite."""
    x, u = _around_x0(rng, scale, sys)
    law = sys.law
    if law.ls is not None:
        for i, q in enumerate(law.s.sizes):
            A = rng.normal(size=(q, q))
            x[law.plan.G_rows[i]:law.plan.G_rows[i] + q * q] = (A @ A.T + 0.1 * np.eye(q)).ravel()
    return x, u


def _not_the_metric(sys):
    law = sys.law
    metric = np.zeros(sys.nstates, dtype=bool)
    if law.ls is not None:
        for i, q in enumerate(law.s.sizes):
            metric[law.plan.G_rows[i]:law.plan.G_rows[i] + q * q] = True
    return np.flatnonzero(~metric)


def _kalman_prior(rng, scale, sys):
    """Estimate around x0 and a symmetric positive definite covariance ``P`` (column-major)."""
    L = rng.normal(size=(KF_N, KF_N))
    P = L @ L.T + 1e-3 * np.eye(KF_N)
    xh = initial_state(sys)[:KF_N] + scale * rng.normal(size=KF_N)
    return np.concatenate([xh, P.reshape(-1, order="F")]), scale * rng.normal(size=sys.ninputs)


def _robot_controller_point(rng, scale, sys):
    """Joint angles of the thesis's workspace, rates, estimates around theta0 (as the robot
    kernel tests draw them)."""
    na = sys.ninputs // 2
    u = np.concatenate([rng.uniform(-0.5, 2.5, na), rng.uniform(-3.0, 3.0, na)])
    return initial_state(sys) + rng.uniform(-3.0, 3.0, sys.nstates), u


def _robot_loop_point(rng, scale, sys):
    model = _robot()[0]
    na = model.n_active
    x = np.concatenate([rng.uniform(-0.5, 2.5, na), rng.uniform(-3.0, 3.0, na),
                        model.theta0 + rng.uniform(-3.0, 3.0, model.n_params)])
    return x, rng.uniform(-3.0, 3.0, sys.ninputs)


def _five_bar_point(rng, scale, sys):
    x = np.concatenate([rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5.0, 5.0, 2)])
    return x, rng.uniform(-20.0, 20.0, sys.ninputs)


def _uniform(width: float) -> Callable:
    def finite(rng, scale, sys):
        return (width * rng.uniform(-1.0, 1.0, sys.nstates),
                width * rng.uniform(-1.0, 1.0, sys.ninputs))
    return finite


def _near_dae_point(rng, scale, sys):
    return DAE_POINT + 0.2 * rng.uniform(-1.0, 1.0, 4), rng.uniform(-1.0, 1.0, sys.ninputs)


def _dae_controller_point(rng, scale, sys):
    u = np.concatenate([DAE_POINT + 0.2 * rng.uniform(-1.0, 1.0, 4),
                        [0.3 + 0.1 * rng.uniform(-1.0, 1.0)]])
    return rng.uniform(-1.0, 1.0, sys.nstates), u


def _standardized_law_point(rng, scale, sys):
    a, b, r = rng.uniform(-1.0, 1.0, 3)
    return rng.uniform(-1.0, 1.0, sys.nstates), np.array([0.3 + 0.3 * a, 0.3 * b, 0.3 + 0.1 * r])


def _consistent_x(rng, scale, sys):
    x = _standardization().regularization.consistent_state(
        DAE_POINT + 0.2 * rng.uniform(-1.0, 1.0, 4))
    return x, rng.uniform(-1.0, 1.0, sys.ninputs)


def _near_zeta_point(rng, scale, sys):
    s = _standardization().transform(DAE_POINT) + 0.3 * rng.uniform(-1.0, 1.0, 2)
    return s, rng.uniform(-1.0, 1.0, sys.ninputs)


# ---------------------------------------------------------------------------- the cases

@dataclass(frozen=True)
class Case:
    """One kernel-bearing block: how to build it and draw its points, how to compare.

    ``point(data, sys)`` returns the points ``(t, x, u)`` of one hypothesis draw. ``exact``: an
    elementwise block (channel-wise scalar law), whose kernel must give bit-identical values.
    ``documented``: the :mod:`adaptctl.analysis.errors` the Python law documents for a point
    outside its domain (that draw is skipped; the kernel signals such a point with NaN); any
    other exception fails. ``xfail``: a disagreement found and not yet resolved (strict).
    """

    build: Callable[[], Any]
    point: Callable
    exact: bool
    documented: tuple[type[Exception], ...] = ()
    xfail: str | None = None


def _step(t):
    return np.array([1.5 * (t >= 0.5), 0.25 - 2.0 * (t >= 1.0)])


def _pulse(t):
    return np.array([-0.5 + 2.0 * ((t >= 1.0) & (np.mod(t - 1.0, 3.0) < 1.0))])


def _sine(t):
    return np.array([0.5 + 2.0 * np.sin(3.0 * t + 0.25), np.cos(t)])


#: One case per kernel. A disagreement found and not yet resolved is a strict ``xfail`` naming
#: the drift (a fixed case then fails here until its mark goes); none is open today.
CASES: dict[str, Case] = {
    # dead zone (static): the actuator, its fixed and its adaptive inverse
    "deadzone": Case(lambda: blocks.deadzone(*DZ), _elementwise(), exact=True),
    "deadzone_inverse": Case(lambda: blocks.deadzone_inverse(*DZ), _elementwise(),
                             exact=True),
    "adaptive_deadzone_inverse": Case(
        lambda: blocks.adaptive_deadzone_inverse(2, m_min=0.05), _elementwise(), exact=True),
    # user-function sources: step, pulse and sine written as numba compiles them
    "source-step": Case(lambda: blocks.source(_step, 2), _elementwise(time=True),
                        exact=True),
    "source-pulse": Case(lambda: blocks.source(_pulse, ["d"], dt=0.1),
                         _elementwise(time=True), exact=True),
    "source-sine": Case(lambda: blocks.source(_sine, ["r[0]", "r[1]"]),
                        _elementwise(time=True), exact=True),
}
for _dt, _domain in ((0, "continuous"), (0.05, "discrete")):
    _time = dict(dt=_dt, tau=TAU)
    CASES |= {
        f"backlash-{_domain}": Case(
            functools.partial(blocks.backlash, **BL, u0=[0.1, -0.2], **_time), _elementwise(),
            exact=True),
        f"backlash_inverse-{_domain}": Case(
            functools.partial(blocks.backlash_inverse, **BL, **_time),
            _elementwise(sides=True, ties=True), exact=True),
        f"adaptive_backlash_inverse-{_domain}": Case(
            functools.partial(blocks.adaptive_backlash_inverse, 2, m_min=0.05, **_time),
            _elementwise(sides=True, ties=True), exact=True),
        f"hysteresis-{_domain}": Case(
            functools.partial(blocks.hysteresis, **HY, **_time), _elementwise(), exact=True),
        f"hysteresis_inverse-{_domain}": Case(
            functools.partial(blocks.hysteresis_inverse, **HY, **_time), _elementwise(),
            exact=True),
        f"adaptive_hysteresis_inverse-{_domain}": Case(
            functools.partial(blocks.adaptive_hysteresis_inverse, 2, m_min=0.05, **_time),
            _elementwise(lambdas=True), exact=True),
    }
CASES |= {
    "kalman_filter": Case(_kalman, _matrix(_kalman_prior, hostile_states=lambda s: range(KF_N)),
                          exact=False),
    **{f"output_tracking-{kind}": Case(
        functools.partial(_output_tracking, kind),
        _matrix(_least_squares_metric, hostile_states=_not_the_metric), exact=False)
       for kind in ("ldu", "ldu-no-inverse", "sdu", "ldu-discrete", "ldu-discrete-per-row",
                    "ldu-discrete-least-squares")},
    **{f"state_tracking-{kind}": Case(functools.partial(_state_tracking, kind),
                                      _matrix(scales=(0.0, 1e-3, 0.1, 1.0, 10.0)), exact=False)
       for kind in ("known", "adaptive")},
    **{f"robot-{kind}": Case(functools.partial(_robot_block, kind),
                             _matrix(_robot_controller_point, scales=(1.0,)), exact=False,
                             documented=(SingularConfigurationError,))
       for kind in ("add", "plain")},
    "robot-closed_loop": Case(functools.partial(_robot_block, "loop"),
                              _matrix(_robot_loop_point, scales=(1.0,)), exact=False,
                              documented=(SingularConfigurationError,)),
    "five_bar": Case(_five_bar, _matrix(_five_bar_point, scales=(1.0,)), exact=False,
                     documented=(SingularConfigurationError,)),
    "backstepping-plant": Case(lambda: _backstepping().system.plant(BACKSTEPPING_THETA),
                               _matrix(_uniform(2.0), scales=(1.0,)), exact=False),
    "backstepping-controller": Case(lambda: _backstepping().controller,
                                    _matrix(_uniform(2.0), scales=(1.0,)), exact=False),
    "backstepping-closed_loop": Case(lambda: _backstepping().closed_loop(BACKSTEPPING_THETA),
                                     _matrix(_uniform(2.0), scales=(1.0,)), exact=False),
    "dae-reduced_plant": Case(
        lambda: _dae_design().regularization.to_iosystem(
            theta=[0.5], stabilization="baumgarte", alpha=10.0, include_states=True),
        _matrix(_near_dae_point, scales=(1.0,)), exact=False),
    "dae-add_controller": Case(lambda: _dae_design().controller,
                               _matrix(_dae_controller_point, scales=(1.0,)), exact=False),
    "dae-standardized_law": Case(
        lambda: _dae_design().standardized_closed_loop([0.5], theta_hat0=[0.1]).syslist[1],
        _matrix(_standardized_law_point, scales=(1.0,)), exact=False),
    "dae-standard_x": Case(lambda: _standardization().to_iosystem(theta=[0.5], coordinates="x"),
                           _matrix(_consistent_x, scales=(1.0,)), exact=False),
    "dae-standard_zeta": Case(lambda: _standardization().to_iosystem(theta=[0.5]),
                              _matrix(_near_zeta_point, scales=(1.0,)), exact=False),
}


@functools.cache
def system(case: str) -> Any:
    return CASES[case].build()


@functools.cache
def kernel(case: str) -> Any:
    k = kernel_of(system(case))
    assert k is not None, f"{case}: the block has no kernel"
    return k


# ---------------------------------------------------------------------------- agreement

def _exact_agree(got: np.ndarray, want: np.ndarray, what: str) -> None:
    """Elementwise blocks: bit-identical values (NaN for NaN, the same infinities)."""
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=f"{what}: NaN where")
    np.testing.assert_array_equal(got, want, err_msg=what)


def _matrix_agree(got: np.ndarray, want: np.ndarray, what: str, infinite: bool) -> None:
    """Matrix laws: the same NaN and +-inf positions, finite entries to round-off.

    The kernels sum products in loops, numpy in BLAS and vectorised reductions: the order
    differs, so the finite entries agree only to a few ulps of the largest term. The rounding
    error of a sum of products is below ``n eps sum |a_i| |b_i|``; the largest finite output
    (at least 1) stands for that magnitude, and ``1e-9`` relative to it leaves room for sums of
    hundreds of terms and for the conditioning of the small solves (the bound the laws' own
    kernel tests use). When the draw holds an infinite entry, intermediate infinities meet in
    ``inf - inf`` or ``0 * inf`` in an order that depends on the summation: one side may give
    NaN where the other gives +-inf. Only then, and only for these non-elementwise laws, "both
    non-finite" is agreement; a finite value against a non-finite one is always a
    disagreement, and without an infinite entry NaN and each infinity must sit where Python
    has them.
    """
    if infinite:
        np.testing.assert_array_equal(~np.isfinite(got), ~np.isfinite(want),
                                      err_msg=f"{what}: non-finite where")
    else:
        np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=f"{what}: NaN where")
        np.testing.assert_array_equal(np.isposinf(got), np.isposinf(want),
                                      err_msg=f"{what}: +inf where")
        np.testing.assert_array_equal(np.isneginf(got), np.isneginf(want),
                                      err_msg=f"{what}: -inf where")
    finite = np.isfinite(want)
    scale = max(1.0, float(np.max(np.abs(want[finite]), initial=0.0)))
    np.testing.assert_allclose(got[finite], want[finite], rtol=1e-9, atol=1e-9 * scale,
                               err_msg=what)


def _agree(case: Case, got: Any, want: Any, what: str, infinite: bool) -> None:
    got = np.asarray(got, dtype=float)
    want = np.asarray(want, dtype=float)
    assert got.shape == want.shape, f"{what}: shape {got.shape} != Python's {want.shape}"
    if case.exact:
        _exact_agree(got, want, what)
    else:
        _matrix_agree(got, want, what, infinite)


def _python(case: Case, fn: Callable, *args: Any) -> np.ndarray | None:
    """The Python law at a point; None where it raises an error it documents."""
    try:
        with np.errstate(all="ignore"):
            return np.asarray(fn(*args), dtype=float)
    except case.documented:
        return None


def _check(case: str, t: float, x: np.ndarray, u: np.ndarray) -> bool:
    """Kernel against Python at one point; False if the point is outside the law's domain."""
    spec, sys, k = CASES[case], system(case), kernel(case)
    infinite = bool(np.isinf(t) or np.any(np.isinf(x)) or np.any(np.isinf(u)))
    checks = []
    if k.output is not None:
        checks.append(("output", sys.outfcn, k.output, k.output_into))
    if sys.nstates:
        checks.append(("update", sys.updfcn, k.update, k.update_into))
    for name, python, compiled, into in checks:
        want = _python(spec, python, t, x, u, {})
        if want is None:
            return False
        _agree(spec, compiled(t, x, u, k.params), want, f"{case}: kernel {name}", infinite)
        if into is not None:
            out = np.full(want.size, np.nan)
            into(t, x, u, k.params, out, np.full(k.work_size, np.nan))
            _agree(spec, out, want, f"{case}: kernel {name}_into", infinite)
    return True


def _params() -> list:
    return [pytest.param(name, marks=pytest.mark.xfail(strict=True, reason=case.xfail))
            if case.xfail else name for name, case in CASES.items()]


@pytest.mark.parametrize("case", _params())
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_kernel_agrees_with_python_law(case, data):
    checked = 0
    for t, x, u in CASES[case].point(data, system(case)):
        x, u = np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(u, dtype=float)
        try:
            checked += _check(case, t, x, u)
        except Exception:
            note(f"at t={t!r}\n   x={x.tolist()!r}\n   u={u.tolist()!r}")
            raise
    assume(checked)                   # a draw wholly outside the law's domain does not count


# ---------------------------------------------------------------------------- coverage

LIBRARY = ("adaptctl.blocks", "adaptctl.mrac", "adaptctl.plants", "adaptctl.analysis")


def _library_files():
    """``(path, module name)`` of every source file of the library packages."""
    for package in LIBRARY:
        root = Path(importlib.import_module(package).__file__).parent
        for path in sorted(root.rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            yield path, ".".join([package, *parts])


def _argument(call: ast.Call, index: int, keyword: str) -> ast.expr | None:
    if any(isinstance(a, ast.Starred) for a in call.args[:index + 1]):
        return None
    if index < len(call.args):
        return call.args[index]
    return next((kw.value for kw in call.keywords if kw.arg == keyword), None)


def _called_name(call: ast.Call) -> str | None:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None


class _KernelNames:
    """The string values ``lazy_kernel``'s module and factory arguments take in one file.

    An argument is a literal; ``__name__`` (the file's module); a module-level string
    constant; or a parameter of the enclosing function, resolved through that function's calls
    in the same file. Anything else is reported, never skipped.
    """

    def __init__(self, path: Path, module: str) -> None:
        self.path, self.module = path, module
        self.tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        self.parents = {child: node for node in ast.walk(self.tree)
                        for child in ast.iter_child_nodes(node)}
        self.constants: dict[str, str] = {}
        for node in self.tree.body:
            targets = node.targets if isinstance(node, ast.Assign) else \
                [node.target] if isinstance(node, ast.AnnAssign) else []
            value = getattr(node, "value", None)
            if isinstance(value, ast.Constant) and isinstance(value.value, str):
                self.constants |= {t.id: value.value for t in targets if isinstance(t, ast.Name)}

    def pairs(self) -> set[tuple[str, str]]:
        out = set()
        for call in ast.walk(self.tree):
            if isinstance(call, ast.Call) and _called_name(call) == "lazy_kernel":
                modules = self.strings(_argument(call, 0, "module"), call)
                factories = self.strings(_argument(call, 1, "factory"), call)
                out |= {(m, f) for m in modules for f in factories}
        return out

    def strings(self, node: ast.expr | None, where: ast.AST) -> set[str]:
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            return {node.value}
        if isinstance(node, ast.Name) and node.id == "__name__":
            return {self.module}
        if isinstance(node, ast.Name):
            function = self.enclosing(where)
            if function is not None and node.id in self.parameters(function):
                return self.through_calls(function, node.id)
            if node.id in self.constants:
                return {self.constants[node.id]}
        line = getattr(where, "lineno", "?")
        raise AssertionError(f"{self.path}:{line}: cannot resolve the lazy_kernel argument "
                             f"{ast.unparse(node) if node else '<missing>'}; extend the "
                             "coverage test's resolver")

    def enclosing(self, node: ast.AST) -> ast.FunctionDef | None:
        while node in self.parents:
            node = self.parents[node]
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                return node
        return None

    @staticmethod
    def parameters(function: ast.FunctionDef) -> list[str]:
        return [a.arg for a in (*function.args.posonlyargs, *function.args.args)]

    def through_calls(self, function: ast.FunctionDef, name: str) -> set[str]:
        index = self.parameters(function).index(name)
        calls = [c for c in ast.walk(self.tree)
                 if isinstance(c, ast.Call) and _called_name(c) == function.name]
        assert calls, f"{self.path}: {function.name}'s {name} is never passed in this file"
        return set().union(*(self.strings(_argument(c, index, name), c) for c in calls))


def declared_kernels() -> set[tuple[str, str]]:
    """Every ``(module, factory)`` a ``lazy_kernel(...)`` of the library names."""
    return set().union(*(_KernelNames(path, module).pairs()
                         for path, module in _library_files()))


def kernel_source(sys: Any) -> tuple[str, str] | None:
    """``(module, factory)`` of the lazy kernel factory a block carries.

    Read from the factory's ``module`` and ``factory`` attributes; a wrapper around the lazy
    factory (the once-only cache of a source) is looked through, by ``__wrapped__`` or its
    closure.
    """
    stack, seen = [getattr(sys, KERNEL_ATTRIBUTE, None)], set()
    while stack:
        f = stack.pop()
        if f is None or id(f) in seen:
            continue
        seen.add(id(f))
        if isinstance(getattr(f, "module", None), str) and isinstance(
                getattr(f, "factory", None), str):
            return f.module, f.factory
        stack.append(getattr(f, "__wrapped__", None))
        stack += [c.cell_contents for c in getattr(f, "__closure__", None) or ()
                  if callable(c.cell_contents)]
    return None


def test_every_kernel_has_a_parity_case():
    declared = declared_kernels()
    assert declared, "no lazy_kernel(...) found in the library: is the resolver looking?"
    reached = {case: kernel_source(system(case)) for case in CASES}
    unnamed = sorted(case for case, source in reached.items() if source is None)
    assert not unnamed, f"cases whose kernel factory names no (module, factory): {unnamed}"
    missing = declared - set(reached.values())
    assert not missing, f"kernels without a parity case in CASES: {sorted(missing)}"
