"""Fuzz campaign over the public functions of ``analysis``, ``adaptctl.analysis.dae``, ``blocks``,
``mrac`` and ``plants``.

Each case is one bad input (one parametrized item, counted by the ``fuzz`` marker, see
``tests/conftest.py``): it must end in a documented :class:`~adaptctl.analysis.errors.AdaptctlError`
subclass whose message names the condition or the offending value, never another exception
type, never a result.  The cases are built from a table of hostile values (NaN, inf, ``None``,
complex, strings, ragged, wrong shapes, out-of-range numbers) applied to each numeric
argument of each function.  The string parser of ``adaptctl.analysis.dae`` is fuzzed elsewhere.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable

import control
import numpy as np
import pytest

import adaptctl.mrac
import adaptctl.plants
from adaptctl.analysis import errors
from adaptctl.cli import CLIError

#: The documented error classes: those of :mod:`adaptctl.analysis.errors` and the CLI's usage error.
DOCUMENTED = {getattr(errors, name) for name in errors.__all__} | {CLIError}

NAN, INF = math.nan, math.inf

#: Hostile replacements of a numeric argument: (id, value, pattern the message must contain).
HOSTILE = [
    ("nan", NAN, r"nan|finite"),
    ("inf", INF, r"inf|finite"),
    ("-inf", -INF, r"inf|finite"),
    ("none", None, r"None|null|number|numeric"),
    ("complex", 1.0 + 2.0j, r"complex|real"),
    ("string", "abc", r"abc|numer|number"),
    ("ragged", [[1.0, 2.0], [3.0]], r"ragged|shape|length|entries"),
]


def refused(call: Callable[[], object], match: str) -> None:
    """``call()`` must raise a documented AdaptctlError whose message matches ``match``."""
    with pytest.raises(errors.AdaptctlError) as info:
        call()
    exc = info.value
    assert type(exc) in DOCUMENTED, f"undocumented {type(exc).__name__}: {exc}"
    assert re.search(match, str(exc), re.IGNORECASE), f"{str(exc)!r} lacks {match!r}"


def _with_engine_env(engine: str, call: Callable[[], object]) -> object:
    """``call()`` with ``$ADAPTCTL_ENGINE`` set to ``engine`` (restored afterwards)."""
    old = os.environ.get("ADAPTCTL_ENGINE")
    os.environ["ADAPTCTL_ENGINE"] = engine
    try:
        return call()
    finally:
        if old is None:
            del os.environ["ADAPTCTL_ENGINE"]
        else:
            os.environ["ADAPTCTL_ENGINE"] = old


def _as_matrix(value, shape):
    """A hostile value shaped like the argument it replaces (one bad entry)."""
    if isinstance(value, str | bool) or value is None or isinstance(value, list):
        if isinstance(value, str) or isinstance(value, list):
            return value
        arr = np.zeros(shape, dtype=object)
        arr.flat[0] = value
        return arr.tolist()
    arr = np.zeros(shape, dtype=complex if isinstance(value, complex) else float)
    arr.flat[0] = value
    return arr


def _cases(category: str, name: str, build: Callable, args: dict, extra=(), optional=()):
    """One case per (argument, hostile value), plus the ``extra`` (id, call, match) cases.

    ``build(**kwargs)`` is the call; ``args`` maps each numeric argument to the shape of a
    valid value (``()`` for a scalar), whose hostile replacement is tried with the others valid
    (the valid values come from ``build``'s defaults).  For the ``optional`` arguments
    ``None`` means "the default" and is not a bad value.
    """
    out = []
    for arg, shape in args.items():
        for hid, value, match in HOSTILE:
            if hid == "none" and arg in optional:
                continue
            bad = _as_matrix(value, shape) if shape != () else value
            pattern = match if shape else f"{arg}|{match}"
            out.append(pytest.param(
                (lambda bad=bad, arg=arg: build(**{arg: bad})), pattern,
                id=f"{name}-{arg}-{hid}", marks=pytest.mark.fuzz(category)))
    for cid, call, match in extra:
        out.append(pytest.param(call, match, id=f"{name}-{cid}",
                                marks=pytest.mark.fuzz(category)))
    return out


def _plant():
    from adaptctl.plants import aircraft_lateral
    return aircraft_lateral()


def _ss(A=None, B=None, C=None, D=None, dt=0):
    """A 2-state plant with replaceable matrices, built without python-control's checks."""
    A = np.array([[-1.0, 0.0], [0.0, -2.0]]) if A is None else A
    B = np.eye(2) if B is None else B
    C = np.array([[1.0, 1.0], [1.0, 2.0]]) if C is None else C
    D = np.zeros((2, 2)) if D is None else D
    sys = control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
    sys.A, sys.B, sys.C, sys.D = A, B, C, D   # hostile data as a caller's own object holds it
    sys.dt = dt
    return sys


# --------------------------------------------------------------------------------------------
# analysis


def _interactor_cases():
    from adaptctl.analysis.interactor import high_frequency_gain, interactor, relative_degrees

    def inter(A=None, B=None, C=None, a=None, dt=0):
        return interactor(_ss(A, B, C, dt=dt), a=a)

    def reldeg(A=None, B=None, C=None):
        return relative_degrees(_ss(A, B, C))

    def hfg(A=None, B=None, C=None, a=None):
        return high_frequency_gain(_ss(A, B, C), a=a)

    extra = [
        ("not-a-system", lambda: interactor("plant"), r"StateSpace|TransferFunction"),
        ("non-square", lambda: interactor(control.ss(-np.eye(2), np.eye(2), [[1.0, 0.0]], 0)),
         r"square"),
        ("improper", lambda: interactor(control.ss(-np.eye(2), np.eye(2), np.eye(2), np.eye(2))),
         r"strictly proper"),
        ("rank-deficient-B", lambda: interactor(control.ss(
            [[-1.0, -1, 2, -1], [-1, 1, 1, -2], [-2, -1, 2, 0], [1, -1, -1, 1]],
            [[1.0, -1], [-1, 1], [0, 0], [-1, 1]], [[0.0, 1, 1, 1], [-1, 1, -1, 0]], 0)),
         r"rank deficient.*rank B = 1"),
        ("rank-deficient-C", lambda: interactor(_ss(C=np.array([[1.0, 1.0], [2.0, 2.0]]))),
         r"rank deficient"),
        ("a-zero", lambda: inter(a=0.0), r"a_i must be positive.*0\.0"),
        ("a-negative", lambda: inter(a=[1.0, -2.0]), r"-2\.0"),
        ("a-long", lambda: inter(a=[1.0, 2.0, 3.0]), r"one value per output row"),
        ("a-discrete-unstable", lambda: inter(a=1.5, dt=0.1), r"\|root\| < 1.*1\.5"),
        ("dt-negative", lambda: inter(dt=-0.1), r"dt.*-0\.1"),
        ("dt-nan", lambda: inter(dt=NAN), r"dt.*nan"),
        ("dt-string", lambda: inter(dt="fast"), r"dt.*fast"),
        ("static-gain", lambda: interactor(control.ss([], [], [], np.zeros((2, 2)))),
         r"no states"),
        ("unreachable-row", lambda: relative_degrees(
            control.ss(np.diag([-1.0, -2]), [[1.0], [0]], [[0, 1.0]], 0)), r"not reachable"),
        ("too-many-states", lambda: interactor(_ss(A=np.zeros((1001, 1001)),
                                                   B=np.zeros((1001, 2)),
                                                   C=np.zeros((2, 1001)))),
         r"1001 states.*limit of 1000"),
        ("tf-nan", lambda: interactor(control.tf([1.0], [1.0, 1.0]) * NAN), r"finite|nan"),
    ]
    return (_cases("analysis", "interactor", inter, {"A": (2, 2), "B": (2, 2), "C": (2, 2),
                                                    "a": ()}, extra, optional={"a"})
            + _cases("analysis", "relative_degrees", reldeg, {"A": (2, 2), "C": (2, 2)})
            + _cases("analysis", "high_frequency_gain", hfg, {"B": (2, 2), "a": ()},
                     optional={"a"}))


def _certificate_cases():
    from adaptctl.analysis import hinf_bound, lyapunov_certificate

    def lyap(A=None, Q=None, dt=None):
        A = np.array([[-1.0, 1.0], [0.0, -2.0]]) if A is None else A
        return lyapunov_certificate(A, np.eye(2) if Q is None else Q, dt=dt)

    def hinf(A=None, B=None, C=None, D=None):
        return hinf_bound(_ss(A, B, C, D))

    extra = [
        ("unstable", lambda: lyap(A=np.diag([1.0, -1.0])), r"not Hurwitz.*1"),
        ("marginal", lambda: lyap(A=np.zeros((2, 2))), r"not Hurwitz"),
        ("not-schur", lambda: lyap(A=np.diag([1.5, 0.1]), dt=0.1), r"not Schur.*1\.5"),
        ("q-indefinite", lambda: lyap(Q=np.diag([1.0, -1.0])), r"semidefinite.*-1"),
        ("q-asymmetric", lambda: lyap(Q=np.array([[1.0, 1.0], [0.0, 1.0]])), r"symmetric"),
        ("q-shape", lambda: lyap(Q=np.eye(3)), r"shape"),
        ("q-zero", lambda: lyap(Q=np.zeros((2, 2))), r"nonzero"),
        ("a-nonsquare", lambda: lyap(A=np.ones((2, 3))), r"square.*\(2, 3\)"),
        ("a-empty", lambda: lyap(A=np.zeros((0, 0))), r"non-empty|empty"),
        ("solver", lambda: lyapunov_certificate(-np.eye(2), solver="NOPE"), r"NOPE"),
        ("unobservable", lambda: lyap(A=np.diag([-1.0, -2.0]), Q=np.diag([1.0, 0.0])),
         r"not positive definite.*singular Q"),
    ]
    hinf_extra = [
        ("unstable", lambda: hinf(A=np.diag([1.0, -1.0])), r"not Hurwitz"),
        ("zero-gain", lambda: hinf(B=np.zeros((2, 2))), r"zero transfer matrix"),
        ("no-states", lambda: hinf_bound(control.ss([], [], [], np.eye(2))), r"no states"),
        ("not-a-system", lambda: hinf_bound([[1.0]]), r"StateSpace"),
    ]
    return (_cases("analysis", "lyapunov_certificate", lyap, {"A": (2, 2), "Q": (2, 2)}, extra)
            + _cases("analysis", "hinf_bound", hinf, {"A": (2, 2), "C": (2, 2), "D": (2, 2)},
                     hinf_extra))


def _frequency_cases():
    from adaptctl.analysis import (
        linearize_loop,
        loop_margins,
        loop_transfer,
        singular_values,
        state_feedback_loop,
    )

    G = control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))

    def sv(A=None, omega=(0.1, 1.0)):
        return singular_values(_ss(A), omega)

    def sfl(K=None):
        return state_feedback_loop(G, -np.eye(2) if K is None else K)

    extra = [
        ("omega-negative", lambda: singular_values(G, [-1.0, 1.0]), r"omega.*-1"),
        ("omega-empty", lambda: singular_values(G, []), r"omega"),
        ("omega-nyquist", lambda: singular_values(control.c2d(G, 0.1), [100.0]),
         r"Nyquist"),
        ("not-a-system", lambda: singular_values("G"), r"StateSpace"),
        ("K-shape", lambda: sfl(K=np.ones((3, 2))), r"K must have shape"),
        ("at", lambda: loop_transfer(G, G, at="middle"), r"middle"),
        ("controller", lambda: loop_transfer(G, 3.0, at="input"), r"controller"),
        ("margins-nonsquare", lambda: loop_margins(control.ss(-1.0, [[1.0, 1.0]], 1.0, 0)),
         r"square"),
        ("margins-channel", lambda: loop_margins(G, channels=[5]), r"channel index 5"),
        ("linearize-not-io", lambda: linearize_loop("loop"), r"input/output system"),
        ("linearize-x0-length", lambda: linearize_loop(
            control.nlsys(lambda t, x, u, p: -x, None, states=2, inputs=1, outputs=2),
            x0=[0.0]), r"x0 must have 2 entries"),
        ("linearize-x0-nan", lambda: linearize_loop(
            control.nlsys(lambda t, x, u, p: -x, None, states=2, inputs=1, outputs=2),
            x0=[NAN, 0.0]), r"x0.*nan"),
    ]
    return (_cases("analysis", "singular_values", sv, {"A": (2, 2), "omega": (2,)}, extra)
            + _cases("analysis", "state_feedback_loop", sfl, {"K": (2, 2)}))


def _gains_cases():
    from adaptctl.analysis import dissipation_margin, dissipation_rate, l2_gain, signal_energy

    t = np.linspace(0.0, 1.0, 5)

    def energy(timepts=None, x=None):
        return signal_energy(t if timepts is None else timepts, np.ones(5) if x is None else x)

    def gain(timepts=None, w=None, y=None):
        return l2_gain(t if timepts is None else timepts, np.ones(5) if w is None else w,
                       np.ones(5) if y is None else y)

    def rate(V=None, gamma=2.0):
        return dissipation_rate(t, np.zeros(5) if V is None else V, np.ones(5), np.ones(5),
                                gamma)

    extra = [
        ("timepts-decreasing", lambda: energy(timepts=t[::-1]), r"strictly increasing"),
        ("timepts-one", lambda: energy(timepts=[0.0], x=[1.0]), r"at least 2"),
        ("x-length", lambda: energy(x=np.ones(4)), r"5 samples"),
        ("x-transposed", lambda: energy(x=np.ones((5, 2))), r"transpose"),
        ("w-zero", lambda: gain(w=np.zeros(5)), r"positive energy"),
        ("gamma-zero", lambda: rate(gamma=0.0), r"gamma.*0"),
        ("gamma-negative", lambda: rate(gamma=-1.0), r"gamma.*-1"),
        ("V-vector", lambda: rate(V=np.zeros((2, 5))), r"scalar storage"),
        ("margin-gamma-nan", lambda: dissipation_margin(t, np.zeros(5), np.ones(5), np.ones(5),
                                                        NAN), r"gamma.*nan"),
    ]
    return (_cases("analysis", "signal_energy", energy, {"timepts": (5,), "x": (5,)}, extra)
            + _cases("analysis", "l2_gain", gain, {"w": (5,), "y": (5,)})
            + _cases("analysis", "dissipation_rate", rate, {"V": (5,), "gamma": ()}))


def _validation_cases():
    from adaptctl.analysis.validation import checked_dt, checked_scalar, checked_statespace

    return [
        pytest.param(lambda: checked_dt(-1.0), r"dt.*-1", id="checked_dt-negative",
                     marks=pytest.mark.fuzz("analysis")),
        pytest.param(lambda: checked_dt(INF), r"dt.*inf", id="checked_dt-inf",
                     marks=pytest.mark.fuzz("analysis")),
        pytest.param(lambda: checked_scalar(3.0, "x", upper=1.0), r"at most 1",
                     id="checked_scalar-upper", marks=pytest.mark.fuzz("analysis")),
        pytest.param(lambda: checked_statespace(object()), r"StateSpace",
                     id="checked_statespace-object", marks=pytest.mark.fuzz("analysis")),
    ]


def _simulation_and_signals_cases():
    from adaptctl.analysis import (
        check_response,
        compile_system,
        initial_state,
        monte_carlo,
        rk4_options,
        simulate,
    )
    from adaptctl.analysis.signals import common_timebase, is_discrete, sampling_time

    G = control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)), name="G")
    t = np.linspace(0.0, 1.0, 11)

    def sim(timepts=None, inputs=0.0, X0=None, step=None):
        return simulate(G, t if timepts is None else timepts, inputs, X0, step=step)

    extra = [
        ("timepts-decreasing", lambda: sim(timepts=t[::-1]), r"increasing|timepts"),
        ("inputs-shape", lambda: sim(inputs=np.ones((3, 11))), r"inputs|shape"),
        ("X0-length", lambda: sim(X0=[1.0, 2.0, 3.0]), r"X0|state|length|shape"),
        ("step-negative", lambda: sim(step=-0.1), r"step.*-0\.1"),
        ("engine", lambda: simulate(G, t, engine="warp"), r"warp"),
        ("not-a-system", lambda: simulate("G", t), r"system"),
        ("rk4-step-zero", lambda: rk4_options(0.0), r"step.*0"),
        ("rk4-step-nan", lambda: rk4_options(NAN), r"step.*nan"),
        ("compile-not-a-system", lambda: compile_system(3.0), r"system"),
        ("initial_state-not-a-system", lambda: initial_state("G"), r"system"),
        ("check_response-not-a-response", lambda: check_response([1.0, 2.0]), r"response"),
        ("monte_carlo-n_samples", lambda: monte_carlo(lambda p: G, [{}], t, n_samples=-1),
         r"n_samples.*-1"),
        ("monte_carlo-chunksize", lambda: monte_carlo(lambda p: G, [{}], t, chunksize=0),
         r"chunksize.*0"),
        ("sampling_time-negative", lambda: sampling_time(-1.0), r"-1"),
        ("sampling_time-nan", lambda: sampling_time(NAN), r"nan"),
        ("sampling_time-string", lambda: sampling_time("fast"), r"fast"),
        ("is_discrete-string", lambda: is_discrete("fast"), r"fast"),
        ("common_timebase-mixed", lambda: common_timebase(G, control.c2d(G, 0.1)),
         r"time bases differ"),
    ]
    out = []
    for cid, call, match in extra:
        out.append(pytest.param(call, match, id=f"simulation-{cid}",
                                marks=pytest.mark.fuzz("analysis")))
    out += _cases("analysis", "simulate", sim, {"timepts": (11,), "X0": (2,)},
                  optional={"X0"})
    return out


def _interactor_methods_cases():
    from adaptctl.analysis.interactor import interactor

    xi = interactor(_plant())
    out = []
    for cid, call, match in [
        ("call-string", lambda: xi("s"), r"s|complex|number"),
        ("psi-other-plant", lambda: xi.psi(control.ss(-np.eye(3), np.ones((3, 3)),
                                                      np.ones((3, 3)), 0)), r"2 outputs"),
        ("row-index", lambda: xi.row_polynomials(7), r"row|7"),
        ("entry-precision", lambda: xi.entry_strings(precision=-1), r"precision|-1"),
    ]:
        out.append(pytest.param(call, match, id=f"Interactor-{cid}",
                                marks=pytest.mark.fuzz("analysis")))
    return out


# --------------------------------------------------------------------------------------------
# analysis.dae (the text parser is fuzzed with hostile strings elsewhere)


def _dae_cases():
    from adaptctl.analysis.dae import (
        cartesian_pendulum,
        differential_index,
        regularize,
        standardize,
    )

    dae = cartesian_pendulum()
    reg = regularize(dae)
    out = []

    def add(cid, call, match, xfail=None):
        marks = [pytest.mark.fuzz("adaptctl.analysis.dae")]
        if xfail:
            marks.append(pytest.mark.xfail(strict=True, reason=xfail))
        out.append(pytest.param(call, match, id=f"dae-{cid}", marks=marks))

    n = len(dae.x)
    add("index-not-a-dae", lambda: differential_index("x' = -x"), r"SemiExplicitDAE")
    add("regularize-not-a-dae", lambda: regularize(42), r"SemiExplicitDAE")
    add("standardize-not-a-dae", lambda: standardize([1, 2]), r"SemiExplicitDAE|Regulariz")
    for hid, value, match in HOSTILE:
        bad = np.zeros(n, dtype=object)
        bad[0] = value
        x = value if hid in ("string", "ragged") else bad.tolist()
        add(f"hidden_residual-{hid}", lambda x=x: reg.hidden_residual(x), match)
        add(f"consistent_state-{hid}", lambda x=x: reg.consistent_state(x), match)
    add("hidden_residual-length", lambda: reg.hidden_residual(np.zeros(n + 1)),
        r"length|shape|entries")
    return out


# --------------------------------------------------------------------------------------------
# blocks


def _blocks_cases():
    from adaptctl import blocks
    from adaptctl.blocks import (
        Backlash,
        DeadZone,
        Hysteresis,
        deadzone,
        kalman_filter,
        pulse,
        sine,
        source,
    )
    from adaptctl.blocks.deadzone import deadzone_inverse_regressor

    t = np.linspace(0.0, 1.0, 5)
    out = []

    def dz(mr=1.0, ml=1.0, br=0.1, bl=-0.1):
        return DeadZone(mr, ml, br, bl)

    def bl_(m=1.0, cr=0.1, cl=-0.1):
        return Backlash(m, cr, cl)

    def hy(m=1.0, mt=0.5, cr=0.1, cl=-0.1):
        return Hysteresis(m, mt, cr, cl)

    def dz_sys(mr=1.0, ml=1.0, br=0.1, bl=-0.1):
        return deadzone(mr, ml, br, bl)

    def step_(amplitude=1.0, t0=0.0, offset=0.0):
        return blocks.step(t, amplitude, t0, offset)

    def dz_call(v=0.5):
        return DeadZone(1.0, 1.0, 0.1, -0.1)(v)

    def dz_inv(ud=0.5, theta=(1.0, 0.1, 1.0, -0.1)):
        return deadzone_inverse_regressor(ud, theta)

    def hy_step(v=0.5, q=0.0):
        return Hysteresis(1.0, 0.5, 0.1, -0.1).step(v, q)

    def bl_step(v=0.5, x=0.0):
        return Backlash(1.0, 0.1, -0.1).step(v, x)

    scalar = {"mr": (), "ml": (), "br": (), "bl": ()}
    out += _cases("blocks", "DeadZone", dz, scalar, [
        ("slope-zero", lambda: dz(mr=0.0), r"mr.*0"),
        ("br-negative", lambda: dz(br=-0.1), r"br.*-0\.1"),
        ("bl-positive", lambda: dz(bl=0.1), r"bl.*0\.1"),
        ("vector", lambda: dz(mr=[1.0, 2.0]), r"mr.*must be a scalar"),
        ("lengths", lambda: dz_sys(mr=[1.0, 2.0], br=[0.1, 0.2, 0.3]), r"inconsistent lengths"),
    ])
    out += _cases("blocks", "Backlash", bl_, {"m": (), "cr": (), "cl": ()}, [
        ("m-negative", lambda: bl_(m=-1.0), r"m.*-1"),
    ])
    out += _cases("blocks", "Hysteresis", hy, {"m": (), "mt": (), "cr": (), "cl": ()})
    out += _cases("blocks", "deadzone", dz_sys, {"mr": (), "br": ()}, [
        ("dt-negative", lambda: deadzone(1.0, 1.0, 0.1, -0.1, dt=-1.0), r"dt.*-1"),
    ])
    out += _cases("blocks", "step", step_, {"amplitude": (), "t0": ()}, [
        ("timepts-nan", lambda: blocks.step([0.0, NAN]), r"timepts|finite|nan"),
    ])
    out += _cases("blocks", "DeadZone.__call__", dz_call,
                  {"v": ()} if False else {}, [
                      ("v-complex", lambda: dz_call(1.0 + 2.0j), r"complex"),
                      ("v-string", lambda: dz_call("abc"), r"abc"),
                      ("v-none", lambda: dz_call(None), r"None"),
                      ("v-bool", lambda: dz_call(True), r"True|real"),
                  ])
    out += _cases("blocks", "deadzone_inverse_regressor", dz_inv, {}, [
        ("theta-complex", lambda: dz_inv(theta=[1j, 0, 1, 0]), r"complex"),
        ("ud-string", lambda: dz_inv(ud="x"), r"'x'"),
    ])
    out += _cases("blocks", "Hysteresis.step", hy_step, {}, [
        ("v-complex", lambda: hy_step(v=2j), r"complex"),
        ("q-string", lambda: hy_step(q="q"), r"'q'"),
    ])
    out += _cases("blocks", "Backlash.step", bl_step, {}, [
        ("v-complex", lambda: bl_step(v=2j), r"complex"),
        ("x-none", lambda: bl_step(x=None), r"None"),
    ])
    Gd = control.ss(0.5 * np.eye(2), np.eye(2), np.eye(2), 0, dt=0.1)
    out += _cases("blocks", "kalman_filter",
                  lambda Q=None, R=None: kalman_filter(Gd, np.eye(2) if Q is None else Q,
                                                       np.eye(2) if R is None else R),
                  {"Q": (2, 2), "R": (2, 2)}, [
                      ("continuous", lambda: kalman_filter(
                          control.ss(-np.eye(2), np.eye(2), np.eye(2), 0), np.eye(2),
                          np.eye(2)), r"discrete"),
                      ("R-singular", lambda: kalman_filter(Gd, np.eye(2), np.zeros((2, 2))),
                       r"R"),
                  ])
    out += _cases("blocks", "sine", lambda amplitude=1.0, frequency=1.0:
                  sine(t, amplitude=amplitude, frequency=frequency),
                  {"amplitude": (), "frequency": ()})
    out += _cases("blocks", "pulse", lambda amplitude=1.0: pulse(t, amplitude=amplitude),
                  {}, [])
    out += _cases("blocks", "source", lambda: None, {}, [
        ("fn-length", lambda: source(lambda t: [t, t], outputs=3), r"2 values but 3 outputs"),
    ])
    return out


# --------------------------------------------------------------------------------------------
# mrac


def _mrac_cases():
    from adaptctl.mrac import (
        ldu,
        ldu_parameters,
        matching_closed_loop,
        output_tracking_gains,
        sdu,
        sdu_parameters,
        state_reference_model,
        state_tracking_matching,
        state_tracking_parameters,
    )

    P = _plant()
    n = P.nstates
    K1, K2 = output_tracking_gains(P)
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    B = np.array([[0.0], [1.0]])
    Am = np.array([[0.0, 1.0], [-4.0, -4.0]])
    Bm = np.array([[0.0], [4.0]])
    out = []

    def mcl(K1_=None, K2_=None):
        return matching_closed_loop(P, K1 if K1_ is None else K1_, K2 if K2_ is None else K2_)

    def stm(A_=None, B_=None, Am_=None, Bm_=None):
        return state_tracking_matching(A if A_ is None else A_, B if B_ is None else B_,
                                       Am if Am_ is None else Am_, Bm if Bm_ is None else Bm_)

    def ldu_(K=None):
        return ldu(np.array([[2.0, 1.0], [1.0, 3.0]]) if K is None else K)

    out += _cases("mrac", "matching_closed_loop", mcl, {"K1_": (n, 2), "K2_": (2, 2)}, [
        ("K1-shape", lambda: mcl(K1_=np.ones((3, 2))), r"K1.*shape.*\(5, 2\)"),
        ("K2-shape", lambda: mcl(K2_=np.ones((3, 3))), r"K2.*shape"),
        ("K1-transposed", lambda: mcl(K1_=K1.T), r"K1.*shape"),
        ("plant", lambda: matching_closed_loop("P", K1, K2), r"StateSpace"),
    ])
    out += _cases("mrac", "state_tracking_matching", stm,
                  {"A_": (2, 2), "B_": (2, 1), "Am_": (2, 2), "Bm_": (2, 1)}, [
                      ("A-nonsquare", lambda: stm(A_=np.ones((2, 3))), r"A.*shape|square"),
                      ("B-rows", lambda: stm(B_=np.ones((3, 1))), r"B.*shape|rows"),
                      ("Bm-cols", lambda: stm(Bm_=np.ones((2, 2))), r"Bm.*shape|columns"),
                      ("unmatchable", lambda: stm(Am_=np.array([[-1.0, 0.0], [0.0, -1.0]])),
                       r"match"),
                  ])
    out += _cases("mrac", "ldu", ldu_, {"K": (2, 2)}, [
        ("zero-minor", lambda: ldu_(K=np.array([[0.0, 1.0], [1.0, 0.0]])), r"Delta_1"),
        ("nonsquare", lambda: ldu_(K=np.ones((2, 3))), r"square"),
    ])
    out += _cases("mrac", "sdu", lambda K=None, gammas=None: sdu(
        np.array([[2.0, 1.0], [1.0, 3.0]]) if K is None else K, gammas),
        {"K": (2, 2), "gammas": ()}, [], optional={"gammas"})
    out += _cases("mrac", "ldu_parameters",
                  lambda theta_n=None: ldu_parameters(P, theta_n=theta_n), {"theta_n": (2, 4)},
                  [("plant-nonsquare", lambda: ldu_parameters(
                      control.ss(-np.eye(2), np.eye(2), [[1.0, 0.0]], 0)), r"square"),
                   ("plant-nan", lambda: ldu_parameters(_ss(A=np.diag([NAN, -1.0]))),
                    r"nan|finite"),
                   ("theta_n-shape", lambda: ldu_parameters(P, theta_n=np.ones((3, 4))),
                    r"theta_n.*shape")])
    out += _cases("mrac", "sdu_parameters",
                  lambda theta_n=None: sdu_parameters(P, theta_n=theta_n), {"theta_n": (2, 4)})
    out += _cases("mrac", "state_tracking_parameters",
                  lambda theta_n=None: state_tracking_parameters(A, B, Am, Bm, theta_n=theta_n),
                  {"theta_n": (1, 4)})
    out += _cases("mrac", "state_reference_model",
                  lambda Am_=None, Bm_=None: state_reference_model(
                      Am if Am_ is None else Am_, Bm if Bm_ is None else Bm_),
                  {"Am_": (2, 2), "Bm_": (2, 1)})
    out += _cases("mrac", "output_tracking_gains", lambda A_=None: output_tracking_gains(
        _ss(A=A_)), {"A_": (2, 2)}, [
        ("nonminimum-phase", lambda: output_tracking_gains(
            adaptctl.plants.aircraft_lateral(outputs=("p", "r"))), r"not minimum phase"),
    ])
    out += _mrac_more_cases()
    return out


def _mrac_more_cases():
    from adaptctl.analysis.interactor import interactor
    from adaptctl.mrac import (
        box_project,
        box_projection,
        design_add_backstepping,
        kp_conditioning,
        ldu_adaptive_controller,
        leading_minors,
        nominal_controller,
        sdu_adaptive_controller,
        simple_case_controller,
        simple_case_plant,
        state_tracking_adaptive_controller,
        unstable_zeros,
    )
    from adaptctl.mrac.closed_loop import closed_loop, simulate_loop

    P = _plant()
    xi = interactor(P)
    Am = np.array([[0.0, 1.0], [-4.0, -4.0]])
    Bm = np.array([[0.0], [4.0]])
    cases = [
        ("nominal-K1-nan", lambda: nominal_controller(np.full((5, 2), NAN), np.eye(2)),
         r"K1.*nan|finite"),
        ("nominal-K2-shape", lambda: nominal_controller(np.ones((5, 2)), np.ones((3, 3))),
         r"K2.*shape"),
        ("ldu-signs-zero", lambda: ldu_adaptive_controller(xi, 5, [1.0, 0.0]), r"signs.*0"),
        ("ldu-signs-length", lambda: ldu_adaptive_controller(xi, 5, [1.0]), r"signs"),
        ("ldu-n_states", lambda: ldu_adaptive_controller(xi, -5, [1.0, 1.0]), r"n_states|-5"),
        ("ldu-gamma_L-nan", lambda: ldu_adaptive_controller(xi, 5, [1.0, 1.0], gamma_L=NAN),
         r"gamma_L|nan"),
        ("sdu-gamma_P-negative", lambda: sdu_adaptive_controller(xi, 5, [1.0, 1.0],
                                                                 gamma_P=-1.0),
         r"gamma_P|-1"),
        ("state-adaptive-signs", lambda: state_tracking_adaptive_controller(
            Am, Bm, np.eye(1), [2.0]), r"signs|2"),
        ("simple-case-kind", lambda: simple_case_controller(xi, [1.0, 1.0], kind="XYZ"),
         r"XYZ"),
        ("simple-case-Kp-nan", lambda: simple_case_plant(xi, np.full((2, 2), NAN)),
         r"Kp|nan|finite"),
        ("box-inverted", lambda: box_project([0.0], [1.0], [-1.0]), r"lower|upper|bound"),
        ("box-projection-nan", lambda: box_projection([NAN], [0.0], [-1.0], [1.0]),
         r"theta|nan|finite"),
        ("leading-minors-string", lambda: leading_minors("K"), r"K"),
        ("kp-conditioning-gammas", lambda: kp_conditioning(np.eye(2), [1.0, -1.0]),
         r"gamma"),
        ("unstable-zeros-string", lambda: unstable_zeros("P"), r"StateSpace|plant"),
        ("closed-loop-model", lambda: closed_loop(P, nominal_controller(
            *adaptctl.mrac.output_tracking_gains(P)), "Wm"), r"reference_model|system"),
        ("simulate-loop-timepts", lambda: simulate_loop(closed_loop(
            P, nominal_controller(*adaptctl.mrac.output_tracking_gains(P)),
            xi.reference_model()), [1.0, 0.0], np.zeros((2, 2))), r"timepts|increasing"),
        ("backstepping-system", lambda: design_add_backstepping("system", 1.0),
         r"LowerTriangularSystem|system"),
    ]
    return [pytest.param(call, match, id=f"mrac-{cid}", marks=pytest.mark.fuzz("mrac"))
            for cid, call, match in cases]


# --------------------------------------------------------------------------------------------
# plants


def _plants_cases():
    from adaptctl.plants import FiveBarParameters, aircraft_lateral, five_bar_robot

    out = []
    out += _cases("plants", "aircraft_lateral", lambda dt=None: aircraft_lateral(dt=dt),
                  {"dt": ()}, optional={"dt"}, extra=[
                      ("dt-negative", lambda: aircraft_lateral(dt=-0.1), r"dt.*-0\.1"),
                      ("outputs-unknown", lambda: aircraft_lateral(outputs=("phi", "zz")),
                       r"zz"),
                      ("outputs-empty", lambda: aircraft_lateral(outputs=()), r"empty|output"),
                  ])
    out += [pytest.param(lambda: five_bar_robot(branch=3), r"branch.*3", id="five_bar-branch",
                         marks=pytest.mark.fuzz("plants")),
            pytest.param(lambda: FiveBarParameters(m=(1.0, 1.0, NAN, 1.0)), r"nan|finite",
                         id="five_bar-params-nan", marks=pytest.mark.fuzz("plants"))]
    from adaptctl.plants.five_bar import constraint, inertia_matrix, passive_angles

    for cid, call, match in [
        ("constraint-nan", lambda: constraint([NAN, 0.0, 0.0, 0.0]), r"q|nan|finite"),
        ("constraint-length", lambda: constraint([0.0, 0.0]), r"q|4|length|shape"),
        ("inertia-complex", lambda: inertia_matrix([1j, 0.0, 0.0, 0.0]), r"complex|q"),
        ("passive-string", lambda: passive_angles("q"), r"q"),
    ]:
        out.append(pytest.param(call, match, id=f"five_bar-{cid}",
                                marks=pytest.mark.fuzz("plants")))
    return out


def _new_api_cases():
    """Public functions added after the first campaign: the design entry points, the
    closed loops of their designs, ``perturbed_plant``, the budget and engine arguments of
    ``simulate`` and ``compile_system``."""
    from adaptctl.analysis import compile_system, simulate
    from adaptctl.analysis.dae import cartesian_pendulum
    from adaptctl.mrac import design_add, design_mrac, design_state_tracking
    from adaptctl.plants import aircraft_lateral, perturbed_plant

    P = aircraft_lateral()
    Pst = aircraft_lateral(outputs=("p", "r"))
    G = control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)), name="G")
    t = np.linspace(0.0, 1.0, 11)
    mrac_design = design_mrac(P, nonlinearity="deadzone", signal_scale=0.08)
    st_design = design_state_tracking(Pst)
    dae = cartesian_pendulum()

    def nan_like(sys):
        """``sys`` with a NaN in A, held as a caller's own object holds it."""
        bad = control.ss(sys)
        A = np.array(bad.A)
        A[0, 0] = NAN
        bad.A = A
        return bad

    cases = [
        ("design_mrac-not-a-system", lambda: design_mrac("P"), r"StateSpace|system"),
        ("design_mrac-nan", lambda: design_mrac(_ss(A=np.diag([NAN, -1.0]))), r"nan|finite"),
        ("design_mrac-method", lambda: design_mrac(P, method="qr"), r"method.*qr"),
        ("design_mrac-nonlinearity", lambda: design_mrac(P, nonlinearity="relay"),
         r"nonlinearity.*relay"),
        ("design_mrac-a-zero", lambda: design_mrac(P, a=0.0), r"a.*0"),
        ("design_mrac-a-nan", lambda: design_mrac(P, a=NAN), r"a.*nan|finite"),
        ("design_mrac-a-string", lambda: design_mrac(P, a="fast"), r"fast|number"),
        ("design_mrac-output_order", lambda: design_mrac(P, output_order="sideways"),
         r"output_order.*sideways"),
        ("design_mrac-output_order-index", lambda: design_mrac(P, output_order=[0, 7]),
         r"output_order|7"),
        ("design_mrac-signal_scale-negative", lambda: design_mrac(P, signal_scale=-1.0),
         r"signal_scale.*-1"),
        ("design_mrac-signal_scale-inf", lambda: design_mrac(P, signal_scale=INF),
         r"signal_scale.*inf"),
        ("design_mrac-gains-unknown", lambda: design_mrac(P, gains={"zz": 1.0}), r"zz"),
        ("design_mrac-gains-Gamma-scalar", lambda: design_mrac(P, gains={"Gamma": NAN}),
         r"Gamma.*one gain vector per row"),
        ("design_mrac-gains-Gamma-negative", lambda: design_mrac(
            P, gains={"Gamma": [-1.0, 1.0]}), r"Gamma.*positive"),
        ("design_mrac-bounds-unknown", lambda: design_mrac(P, bounds={"zz": 1.0}), r"zz"),
        ("design_mrac-nonsquare", lambda: design_mrac(
            control.ss(-np.eye(2), np.eye(2), [[1.0, 0.0]], 0)), r"square"),
        ("design_mrac-nominal_inverse", lambda: design_mrac(
            P, nonlinearity="deadzone", nominal_inverse=[NAN]), r"nominal_inverse|nan|finite"),
        ("MRACDesign.closed_loop-not-a-system", lambda: mrac_design.closed_loop("P"),
         r"StateSpace|system|plant"),
        ("MRACDesign.closed_loop-other-plant", lambda: mrac_design.closed_loop(G),
         r"states|inputs|outputs|shape|plant"),
        ("MRACDesign.closed_loop-nan", lambda: mrac_design.closed_loop(nan_like(P)),
         r"nan|finite"),
        ("MRACDesign.closed_loop-block", lambda: mrac_design.closed_loop(P, "deadzone"),
         r"nonlinearity_block|system"),
        ("design_state_tracking-not-a-system", lambda: design_state_tracking(3.0),
         r"StateSpace|system"),
        ("design_state_tracking-nan", lambda: design_state_tracking(
            nan_like(Pst)), r"nan|finite"),
        ("design_state_tracking-nonlinearity", lambda: design_state_tracking(
            Pst, nonlinearity="relay"), r"nonlinearity.*relay"),
        ("design_state_tracking-reference-shape", lambda: design_state_tracking(
            Pst, reference=(np.eye(3), np.ones((3, 2)))), r"shape|Am|A_m"),
        ("design_state_tracking-reference-nan", lambda: design_state_tracking(
            Pst, reference=(np.full((5, 5), NAN), np.ones((5, 2)))), r"nan|finite"),
        ("design_state_tracking-gains-unknown", lambda: design_state_tracking(
            Pst, gains={"zz": 1.0}), r"zz"),
        ("design_state_tracking-signal_scale", lambda: design_state_tracking(
            Pst, signal_scale=-2.0), r"signal_scale.*-2"),
        ("StateTrackingDesign.closed_loop-not-a-system", lambda: st_design.closed_loop("P"),
         r"StateSpace|system|plant"),
        ("StateTrackingDesign.closed_loop-tolerance", lambda: st_design.closed_loop(
            Pst, unmatched_tolerance=NAN), r"unmatched_tolerance|nan|finite"),
        ("design_add-not-a-dae", lambda: design_add("x' = -x", gamma=0.1), r"SemiExplicitDAE"),
        ("design_add-gamma-zero", lambda: design_add(dae, gamma=0.0), r"gamma.*0"),
        ("design_add-gamma-negative", lambda: design_add(dae, gamma=-1.0), r"gamma.*-1"),
        ("design_add-gamma-nan", lambda: design_add(dae, gamma=NAN), r"gamma.*nan"),
        ("design_add-gamma-string", lambda: design_add(dae, gamma="small"), r"gamma.*small"),
        ("design_add-c-negative", lambda: design_add(dae, gamma=0.1, c=-1.0), r"c.*-1"),
        ("design_add-c-nan", lambda: design_add(dae, gamma=0.1, c=NAN), r"c.*nan"),
        ("design_add-c-string", lambda: design_add(dae, gamma=0.1, c="big"), r"c.*big"),
        ("design_add-c-ragged", lambda: design_add(dae, gamma=0.1, c=[[1.0], [1.0, 2.0, 3.0]]),
         r"c must be a scalar or per-subsystem"),
        ("design_add-adaptation_gain", lambda: design_add(dae, gamma=0.1,
                                                          adaptation_gain=-1.0),
         r"adaptation_gain.*-1"),
        ("perturbed_plant-not-a-system", lambda: perturbed_plant("P", 0.1), r"StateSpace"),
        ("perturbed_plant-error-negative", lambda: perturbed_plant(P, -0.1),
         r"model_error.*-0\.1"),
        ("perturbed_plant-error-one", lambda: perturbed_plant(P, 1.0), r"model_error.*1"),
        ("perturbed_plant-error-nan", lambda: perturbed_plant(P, NAN), r"model_error.*nan"),
        ("perturbed_plant-error-string", lambda: perturbed_plant(P, "big"),
         r"model_error.*big"),
        ("perturbed_plant-seed", lambda: perturbed_plant(P, 0.1, seed=-1), r"seed.*-1"),
        ("perturbed_plant-seed-string", lambda: perturbed_plant(P, 0.1, seed="s"),
         r"seed.*'s'"),
        ("perturbed_plant-fixed-unknown", lambda: perturbed_plant(P, 0.1, fixed_states=["zz"]),
         r"zz"),
        ("perturbed_plant-discrete", lambda: perturbed_plant(aircraft_lateral(dt=0.1), 0.1),
         r"continuous|dt"),
        ("simulate-engine-number", lambda: simulate(G, t, engine=3), r"engine.*3"),
        ("simulate-max_steps-zero", lambda: simulate(G, t, max_steps=0), r"max_steps.*0"),
        ("simulate-max_steps-negative", lambda: simulate(G, t, max_steps=-5),
         r"max_steps.*-5"),
        ("simulate-max_steps-fraction", lambda: simulate(G, t, max_steps=2.5),
         r"max_steps.*2\.5"),
        ("simulate-max_steps-nan", lambda: simulate(G, t, max_steps=NAN), r"max_steps.*nan"),
        ("simulate-max_steps-string", lambda: simulate(G, t, max_steps="many"),
         r"max_steps.*many"),
        ("simulate-timeout-zero", lambda: simulate(G, t, timeout=0.0), r"timeout.*0"),
        ("simulate-timeout-nan", lambda: simulate(G, t, timeout=NAN), r"timeout.*nan"),
        ("simulate-timeout-inf", lambda: simulate(G, t, timeout=INF), r"timeout.*inf"),
        ("simulate-timeout-string", lambda: simulate(G, t, timeout="1s"), r"timeout.*1s"),
        ("simulate-divergence_bound-negative", lambda: simulate(G, t, divergence_bound=-1.0),
         r"divergence_bound.*-1"),
        ("simulate-divergence_bound-nan", lambda: simulate(G, t, divergence_bound=NAN),
         r"divergence_bound.*nan"),
        ("simulate-divergence_bound-complex", lambda: simulate(G, t, divergence_bound=1j),
         r"divergence_bound.*1j"),
        ("compile_system-engine", lambda: compile_system(G, engine="warp"), r"engine.*warp"),
        ("compile_system-engine-env", lambda: _with_engine_env(
            "warp", lambda: compile_system(G, engine=None)), r"engine.*warp"),
        ("compile_system-params", lambda: compile_system(G, params=[1.0]), r"params.*list"),
        ("compile_system-not-a-system", lambda: compile_system("G", engine="numba"),
         r"system"),
    ]
    def category(cid: str) -> str:
        if cid.startswith("perturbed_plant"):
            return "plants"
        return "analysis" if cid.startswith(("simulate", "compile_system")) else "mrac"

    return [pytest.param(call, match, id=cid, marks=pytest.mark.fuzz(category(cid)))
            for cid, call, match in cases]


CASES = (
    _interactor_cases() + _certificate_cases() + _frequency_cases() + _gains_cases()
    + _validation_cases() + _simulation_and_signals_cases() + _interactor_methods_cases()
    + _dae_cases() + _blocks_cases() + _mrac_cases() + _plants_cases() + _new_api_cases())


@pytest.mark.parametrize(("call", "match"), CASES)
def test_bad_input_is_refused_with_a_named_error(call, match):
    refused(call, match)


# --------------------------------------------------------------------------------------------
# generated inputs (hypothesis; not counted as cases by the fuzz marker)

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_json_values = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=True, allow_infinity=True)
    | st.integers(-10**30, 10**30) | st.text(max_size=3) | st.complex_numbers(max_magnitude=9),
    lambda inner: st.lists(inner, max_size=3), max_leaves=12)


@settings(max_examples=80, deadline=None)
@given(_json_values)
def test_checked_array_accepts_finite_real_arrays_or_names_the_problem(value):
    from adaptctl.analysis.validation import checked_array

    try:
        out = checked_array(value, "A")
    except errors.AdaptctlError as exc:
        assert type(exc) in DOCUMENTED and str(exc).startswith("A ")
    else:
        assert out.dtype == float and out.size > 0 and np.all(np.isfinite(out))


@settings(max_examples=30, deadline=None)
@given(A=_json_values, dt=_json_values)
def test_generated_plants_reach_the_interactor_or_a_named_error(A, dt):
    from adaptctl.analysis.interactor import interactor

    try:
        interactor(_ss(A=A, dt=dt))
    except errors.AdaptctlError as exc:
        assert type(exc) in DOCUMENTED
