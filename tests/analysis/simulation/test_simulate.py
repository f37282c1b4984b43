"""Compiled simulation of interconnections against control.input_output_response."""

import warnings

import control
import numpy as np
import pytest
import scipy.integrate
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl import blocks
from adaptctl.analysis import interactor
from adaptctl.analysis.errors import AlgebraicLoopError, SimulationDivergedError
from adaptctl.analysis.simulation import (
    AdaptiveIOSystem,
    check_response,
    compile_system,
    initial_state,
    rk4_options,
    simulate,
)
from adaptctl.plants import aircraft_lateral

TIGHT = dict(rtol=1e-9, atol=1e-12)
STATES = ["v", "p", "r", "phi", "psi"]


def relative_error(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def compare_with_python_control(sys, T, U, X0, tol=1e-6, params=None):
    """Fast path and input_output_response at TIGHT tolerances: states and outputs agree."""
    ref = control.input_output_response(sys, T, U, X0, params=params, solve_ivp_kwargs=TIGHT,
                                        return_states=True)
    fast = simulate(sys, T, U, X0, params=params, **TIGHT)
    assert relative_error(fast.states, ref.states) < tol
    assert relative_error(fast.outputs, ref.outputs) < tol
    return fast, ref


def full_state_plant(name="plant", dt=None):
    P = aircraft_lateral()
    sys = control.ss(P.A, P.B, np.eye(5), 0, inputs=["u[0]", "u[1]"], outputs=STATES,
                     states=STATES, name=name)
    return control.c2d(sys, dt) if dt else sys


def lqr_controller(dt=None, name="ctrl"):
    P = aircraft_lateral()
    K, _, _ = control.lqr(P.A, P.B, np.diag([1, 1, 1, 10, 10]), np.eye(2))
    D = np.hstack([-K, K[:, 3:5]])
    return control.ss([], [], [], D, inputs=STATES + ["r[0]", "r[1]"],
                      outputs=["ud[0]", "ud[1]"], name=name, dt=dt if dt else 0)


def user_deadzone(name="deadzone"):
    def out(t, x, u, p):
        return np.where(u >= p["br"], p["mr"] * (u - p["br"]),
                        np.where(u <= p["bl"], p["ml"] * (u - p["bl"]), 0.0))
    return control.nlsys(None, out, inputs=["v[0]", "v[1]"], outputs=["w[0]", "w[1]"],
                         name=name, params=dict(mr=1.1, br=0.05, ml=0.9, bl=-0.04))


def adaptive_inverse(name="inverse"):
    """Dead-zone inverse whose estimates are states driven by the demanded input."""
    def out(t, x, u, p):
        return np.where(u > 0, (u + x[1]) / x[0], np.where(u < 0, (u + x[3]) / x[2], 0.0))

    def upd(t, x, u, p):
        return p["gain"] * (np.array([1.1, 0.055, 0.9, 0.036]) - x) * (1 + u[0] ** 2)
    return control.nlsys(upd, out, inputs=["ud[0]", "ud[1]"], outputs=["v[0]", "v[1]"],
                         states=4, name=name, params=dict(gain=0.5))


def relaxed_backlash(name="backlash", inputs=("w[0]", "w[1]"), outputs=("u[0]", "u[1]")):
    """Backlash with memory as a real state: u' = (B(v, u) - u) / tau (play operator)."""
    def upd(t, x, u, p):
        target = np.minimum(np.maximum(x, p["m"] * (u - p["cr"])), p["m"] * (u - p["cl"]))
        return (target - x) / p["tau"]
    return control.nlsys(upd, lambda t, x, u, p: x, inputs=list(inputs), outputs=list(outputs),
                         states=len(inputs), name=name,
                         params=dict(m=1.0, cr=0.02, cl=-0.02, tau=0.05))


def aircraft_loop():
    return control.interconnect(
        [full_state_plant(), lqr_controller(), adaptive_inverse(), user_deadzone(),
         relaxed_backlash()],
        inplist=["r[0]", "r[1]"], outlist=["phi", "psi", "u[0]", "v[1]"], name="loop")


def reference(T):
    return np.vstack([0.1 * np.sin(0.5 * T), 0.05 * np.sign(np.sin(0.7 * T))])


X0_LOOP = np.r_[np.zeros(5), 1.0, 0.05, 1.0, 0.04, 0.0, 0.0]


def test_nonlinear_loop_with_memory_matches_input_output_response():
    loop = aircraft_loop()
    T = np.linspace(0, 6, 121)
    R = reference(T)
    fast, ref = compare_with_python_control(loop, T, R, X0_LOOP)
    assert fast.success and isinstance(fast, control.TimeResponseData)
    np.testing.assert_array_equal(fast.time, ref.time)
    np.testing.assert_allclose(fast.inputs, ref.inputs, rtol=1e-12, atol=1e-15)
    # the backlash state really moved through its memory (both sides of the play)
    u0 = fast.outputs[2]
    assert u0.max() > 0.01 and u0.min() < -0.01


def test_compiled_dynamics_equal_python_control_pointwise():
    loop = aircraft_loop()
    fast = compile_system(loop)
    assert fast.loops == []
    rng = np.random.default_rng(1)
    for _ in range(50):
        t, x, u = rng.uniform(0, 5), X0_LOOP + rng.normal(size=11), rng.normal(size=2)
        np.testing.assert_allclose(fast.dynamics(t, x, u), loop.dynamics(t, x, u),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fast.output(t, x, u), loop.output(t, x, u),
                                   rtol=1e-12, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 4), st.integers(1, 3), st.integers(0, 2 ** 31 - 1))
def test_random_linear_interconnections_compile_to_their_state_space(n, m, seed):
    """A feedback loop of random linear blocks with feedthrough: the closed-form loop."""
    rng = np.random.default_rng(seed)
    G = control.ss(rng.normal(size=(n, n)), rng.normal(size=(n, m)), rng.normal(size=(m, n)),
                   0.3 * rng.normal(size=(m, m)), inputs=[f"u[{i}]" for i in range(m)],
                   outputs=[f"y[{i}]" for i in range(m)], name="G")
    Kgain = control.ss([], [], [], 0.2 * rng.normal(size=(m, m)),
                       inputs=[f"e[{i}]" for i in range(m)],
                       outputs=[f"c[{i}]" for i in range(m)], name="K")
    sum_u = control.summing_junction(inputs=["r", "c"], outputs="u", dimension=m, name="sum_u")
    sum_e = control.summing_junction(inputs=["-y"], outputs="e", dimension=m, name="sum_e")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # a nonlinear monitor keeps python-control from linearising (it cannot: the loop of
        # feedthrough is algebraic for its fixed-point sweeps)
        monitor = control.nlsys(None, lambda t, x, u, p: np.tanh(u),
                                inputs=[f"y[{i}]" for i in range(m)],
                                outputs=[f"s[{i}]" for i in range(m)], name="monitor")
        loop = control.interconnect([G, Kgain, sum_u, sum_e, monitor],
                                    inplist=[f"r[{i}]" for i in range(m)],
                                    outlist=[f"y[{i}]" for i in range(m)], check_unused=False)
    # control.feedback solves the loop of feedthrough in closed form: u = r - K y
    closed = control.feedback(control.ss(G.A, G.B, G.C, G.D), control.ss([], [], [], Kgain.D))
    Acl, Bcl, Ccl, Dcl = (np.asarray(M) for M in control.ssdata(closed))
    fast = compile_system(loop)
    x, u = rng.normal(size=n), rng.normal(size=m)
    np.testing.assert_allclose(fast.dynamics(0.0, x, u), Acl @ x + Bcl @ u, rtol=1e-8,
                               atol=1e-8)
    np.testing.assert_allclose(fast.output(0.0, x, u), Ccl @ x + Dcl @ u, rtol=1e-8, atol=1e-8)


def test_library_blocks_in_a_nested_interconnection():
    """Nested interconnect of the library's dead-zone blocks; the inner loop is a subsystem."""
    channels = 2
    actuator = control.interconnect(
        [blocks.deadzone([1.2, 0.8], [1.0, 0.9], [0.05, 0.02], [-0.03, -0.06]),
         blocks.deadzone_inverse([1.1, 0.85], [0.95, 0.9], [0.04, 0.02], [-0.03, -0.05])],
        inplist=[f"ud[{i}]" for i in range(channels)],
        outlist=[f"u[{i}]" for i in range(channels)],
        inputs=[f"ud[{i}]" for i in range(channels)],
        outputs=[f"u[{i}]" for i in range(channels)], name="actuator")
    loop = control.interconnect(
        [full_state_plant(), lqr_controller(), actuator],
        inplist=["r[0]", "r[1]"], outlist=["phi", "psi", "u[0]"], name="nested")
    T = np.linspace(0, 5, 101)
    R = reference(T)
    compare_with_python_control(loop, T, R, [0.5, 0.0, 0.0, 0.02, 0.0])


def test_library_adaptive_inverse_with_estimates_as_states():
    """adaptctl.blocks.adaptive_deadzone_inverse fed by an estimate integrator (output = state)."""
    inv = blocks.adaptive_deadzone_inverse(2)
    names = blocks.adaptive_signal_names(2, 4)

    def law(t, x, u, p):
        ud, omega = u[:2], u[2:10].reshape(2, 4)
        return -p["gamma"] * (omega * ud[:, None]).reshape(-1)
    estimator = control.nlsys(law, None, inputs=names["ud"] + names["omegaN"],
                              outputs=names["thetaN"], states=8, name="law",
                              params=dict(gamma=0.2))
    dz = blocks.deadzone([1.2, 0.8], [1.0, 0.9], [0.05, 0.02], [-0.03, -0.06])
    loop = control.interconnect(
        [full_state_plant(), lqr_controller(), inv, dz, estimator],
        inplist=["r[0]", "r[1]"], outlist=["phi", "psi"] + names["thetaN"][:2], name="adaptive",
        check_unused=False)
    fast = compile_system(loop)
    assert fast.loops == []
    T = np.linspace(0, 4, 81)
    R = reference(T)
    X0 = [0, 0, 0, 0, 0] + [1.0, 0.05, 1.0, 0.03] * 2
    ref = control.input_output_response(loop, T, R, X0, solve_ivp_kwargs=TIGHT,
                                        return_states=True)
    res = simulate(fast, T, R, X0, **TIGHT)
    assert relative_error(res.states, ref.states) < 1e-6


def play_operator(v, m, cr, cl, u0):
    """Exact discrete backlash, written out independently."""
    u, out = u0, []
    for vk in v:
        u = min(max(u, m * (vk - cr)), m * (vk - cl))
        out.append(u)
    return np.array(out)


def discrete_backlash(dt, name="backlash"):
    def upd(t, x, u, p):
        return np.minimum(np.maximum(x, p["m"] * (u - p["cr"])), p["m"] * (u - p["cl"]))

    def out(t, x, u, p):
        return upd(t, x, u, p)
    return control.nlsys(upd, out, inputs=["v"], outputs=["u"], states=["ub"], dt=dt,
                         name=name, params=dict(m=1.5, cr=0.1, cl=-0.05))


def test_discrete_backlash_is_stepped_exactly():
    dt = 0.05
    bl = discrete_backlash(dt)
    T = np.arange(0, 10 + dt / 2, dt)
    v = np.sin(1.3 * T) + 0.3 * np.sin(4.1 * T)
    res = simulate(bl, T, v, [0.2])
    np.testing.assert_array_equal(res.outputs, play_operator(v, 1.5, 0.1, -0.05, 0.2))
    assert not np.allclose(res.outputs, 1.5 * v)        # memory really acted


def test_discrete_loop_matches_input_output_response():
    dt = 0.02
    plant = full_state_plant(dt=dt)
    ctrl = lqr_controller(dt=dt)
    integ = control.ss(np.eye(2), dt * np.eye(2), 0.05 * np.eye(2), 0, dt=dt,
                       inputs=["e[0]", "e[1]"], outputs=["ui[0]", "ui[1]"], name="integral")
    err = control.ss([], [], [], np.hstack([np.eye(2), -np.eye(2)]), dt=dt,
                     inputs=["r[0]", "r[1]", "phi", "psi"], outputs=["e[0]", "e[1]"], name="err")
    add = control.summing_junction(inputs=["ud", "ui"], outputs="vb", dimension=2, dt=dt,
                                   name="add")
    bl0 = discrete_backlash(dt, "bl0")
    bl0 = control.nlsys(bl0.updfcn, bl0.outfcn, inputs=["vb[0]"], outputs=["u[0]"], states=1,
                        dt=dt, name="bl0", params=bl0.params)
    sat = control.nlsys(None, lambda t, x, u, p: np.clip(u, -0.5, 0.5), inputs=["vb[1]"],
                        outputs=["u[1]"], dt=dt, name="sat")
    loop = control.interconnect([plant, ctrl, integ, err, add, bl0, sat],
                                inplist=["r[0]", "r[1]"], outlist=["phi", "psi", "u[0]"],
                                name="dloop")
    assert control.isdtime(loop, strict=True)
    T = np.arange(0, 8 + dt / 2, dt)
    R = reference(T)
    X0 = [0.3, 0.0, 0.0, 0.0, 0.0]
    ref = control.input_output_response(loop, T, R, X0, return_states=True)
    fast = simulate(loop, T, R, X0)
    assert relative_error(fast.states, ref.states) < 1e-9
    assert relative_error(fast.outputs, ref.outputs) < 1e-9
    with pytest.raises(ValueError, match="sampling time"):
        simulate(loop, np.arange(0, 1, 0.05), 0.0)


def test_feedthrough_free_output_breaks_a_structural_loop():
    """Output ``x`` (lambda not reading u) makes a ring of nonlinear blocks acyclic."""
    a = control.nlsys(lambda t, x, u, p: -x + np.tanh(u), lambda t, x, u, p: x,
                      inputs=["ya"], outputs=["xa"], states=1, name="a")
    b = control.nlsys(None, lambda t, x, u, p: np.sin(u[0]) + 0.5 * u[1],
                      inputs=["xa", "r"], outputs=["ya"], name="b")
    loop = control.interconnect([a, b], inplist=["r"], outlist=["ya"], name="ring")
    fast = compile_system(loop)
    assert fast.loops == []
    T = np.linspace(0, 5, 51)
    ref = control.input_output_response(loop, T, np.cos(T), [0.4], solve_ivp_kwargs=TIGHT)
    res = simulate(loop, T, np.cos(T), [0.4], **TIGHT)
    assert relative_error(res.outputs, ref.outputs) < 1e-6


def test_structural_loop_is_settled_by_fixed_point_sweeps():
    """Outputs that read u without depending on it: a structural loop that settles."""
    a = control.nlsys(lambda t, x, u, p: -x + u, lambda t, x, u, p: x + 0.0 * u,
                      inputs=["yb"], outputs=["ya"], states=1, name="a")
    b = control.nlsys(None, lambda t, x, u, p: np.tanh(u[0]) + u[1],
                      inputs=["ya", "r"], outputs=["yb"], name="b")
    loop = control.interconnect([a, b], inplist=["r"], outlist=["yb"], name="ring")
    fast = compile_system(loop)
    assert fast.loops == [["a", "b"]]
    T = np.linspace(0, 3, 31)
    ref = control.input_output_response(loop, T, np.sin(T), [0.2], solve_ivp_kwargs=TIGHT)
    res = simulate(fast, T, np.sin(T), [0.2], **TIGHT)
    assert relative_error(res.outputs, ref.outputs) < 1e-6


def test_controller_and_adaptive_inverse_loop_settles():
    """MRAC-like: the controller's eps output needs the regressor the inverse computes from ud.

    Block-level loop ``controller -> inverse -> controller``; signal-level chain
    ``theta (state) -> ud -> omega -> eps`` of depth three, which needs several passes.
    """
    def ctrl_out(t, x, u, p):
        ud = -1.5 * u[0] + u[1]                 # from the plant output and the reference
        eps = ud - x @ u[2:4]                   # estimation error with the regressor omega
        return np.r_[ud, x, eps]
    def ctrl_upd(t, x, u, p):                   # gradient law on eps
        return -0.5 * u[2:4] * ctrl_out(t, x, u, p)[3]
    ctrl = control.nlsys(ctrl_upd, ctrl_out, inputs=["y", "r", "om[0]", "om[1]"],
                         outputs=["ud", "th[0]", "th[1]", "eps"], states=2, name="ctrl")
    inv = control.nlsys(None, lambda t, x, u, p: np.r_[(u[0] + u[2]) / u[1],
                                                       np.tanh(u[0]), -u[0] ** 2],
                        inputs=["ud", "th[0]", "th[1]"], outputs=["v", "om[0]", "om[1]"],
                        name="inv")
    plant = control.ss([[-1.0]], [[1.0]], [[1.0]], 0, inputs="v", outputs="y", name="P")
    loop = control.interconnect([plant, ctrl, inv], inplist=["r"], outlist=["y", "eps"],
                                name="mrac_like")
    fast = compile_system(loop)
    assert fast.loops == [["ctrl", "inv"]]
    T = np.linspace(0, 3, 31)
    X0 = [0.1, 1.0, 0.2]

    def fused(t, state):                        # the same loop written out by hand
        xp, th = state[0], state[1:]
        ud = -1.5 * xp + np.interp(t, T, np.sin(T))      # the inputs are interpolated
        om = np.array([np.tanh(ud), -ud ** 2])
        eps = ud - th @ om
        return np.r_[-xp + (ud + th[1]) / th[0], -0.5 * om * eps]
    ref = scipy.integrate.solve_ivp(fused, (0, 3), X0, t_eval=T, **TIGHT)
    res = simulate(fast, T, np.sin(T), X0, **TIGHT)
    assert relative_error(res.states, ref.y) < 1e-6
    ud = -1.5 * ref.y[0] + np.sin(T)
    eps = ud - ref.y[1] * np.tanh(ud) + ref.y[2] * ud ** 2
    assert relative_error(res.outputs[1], eps) < 1e-6
    # python-control's n + 1 Jacobi sweeps are too few for this chain
    with pytest.raises(RuntimeError, match="algebraic loop"), np.errstate(invalid="ignore"):
        control.input_output_response(loop, T, np.sin(T), X0)


def test_true_algebraic_loop_raises_like_python_control():
    b = control.nlsys(None, lambda t, x, u, p: np.tanh(u[1] - 0.5 * u[0]),
                      inputs=["y", "r"], outputs=["y"], name="b")
    plant = control.ss([[-1.0]], [[1.0]], [[1.0]], 0, inputs="y", outputs="z", name="P")
    loop = control.interconnect([b, plant], inplist=["r"], outlist=["z"], name="alg")
    T = np.linspace(0, 1, 11)
    with pytest.raises(RuntimeError, match="algebraic loop"):
        control.input_output_response(loop, T, 1.0)
    with pytest.raises(AlgebraicLoopError, match=r"algebraic loop.*\['b'\]"):
        simulate(loop, T, 1.0)


def test_linear_algebraic_loop_is_solved_exactly_or_refused():
    plant = control.ss([[-2.0]], [[1.0]], [[1.0]], [[0.5]], inputs="u", outputs="y", name="P")
    fb = control.summing_junction(inputs=["r", "-y"], outputs="u", name="fb")
    monitor = control.nlsys(None, lambda t, x, u, p: np.tanh(u), inputs="y", outputs="s",
                            name="monitor")
    loop = control.interconnect([plant, fb, monitor], inplist=["r"], outlist=["y"],
                                name="lin", check_unused=False)
    # u = r - (x + 0.5 u)  =>  u = (r - x) / 1.5
    fast = compile_system(loop)
    x, r = 0.7, 1.3
    u = (r - x) / 1.5
    np.testing.assert_allclose(fast.dynamics(0, [x], [r]), [-2 * x + u], rtol=1e-14)
    np.testing.assert_allclose(fast.output(0, [x], [r]), [x + 0.5 * u], rtol=1e-14)
    singular = control.ss([[-2.0]], [[1.0]], [[1.0]], [[-1.0]], inputs="u", outputs="y",
                          name="P")
    with pytest.raises(AlgebraicLoopError, match="ill-posed"):
        compile_system(control.interconnect([singular, fb, monitor], inplist=["r"],
                                            outlist=["y"], check_unused=False))


def test_parameters_resolve_like_python_control():
    loop = aircraft_loop()
    T = np.linspace(0, 3, 31)
    R = reference(T)
    params = dict(gain=2.0, tau=0.1, mr=1.3)
    fast, ref = compare_with_python_control(loop, T, R, X0_LOOP, params=params)
    base = simulate(loop, T, R, X0_LOOP, **TIGHT)
    assert relative_error(base.states, ref.states) > 1e-3        # the parameters mattered
    assert fast.params == params


def test_solver_settings_and_failures_are_those_of_solve_ivp():
    blowup = control.nlsys(lambda t, x, u, p: x ** 2, None, inputs=0, states=["x"],
                           outputs=["x"], name="blowup")
    T = np.linspace(0, 2, 21)
    with pytest.raises(RuntimeError, match="solve_ivp failed"):
        simulate(blowup, T, [], [1.0])
    res = simulate(blowup, T, [], [1.0], ignore_errors=True)
    assert not res.success and "solve_ivp failed" in res.message
    assert res.time[-1] < 1.0 + 1e-6
    ref = control.input_output_response(blowup, T, np.zeros((0, 21)), [1.0],
                                        ignore_errors=True)
    assert ref.time.size == res.time.size
    # a terminal event stops the run, like the underlying solver
    def big(t, x):
        return x[0] - 5.0
    big.terminal = True
    stopped = simulate(blowup, T, [], [1.0], events=big, method="LSODA")
    assert stopped.success and stopped.time[-1] < 0.85


def test_response_metadata_and_argument_forms():
    loop = aircraft_loop()
    T = np.linspace(0, 1, 11)
    res = simulate(loop, T, [0.1, 0.0], [np.zeros(5), [1.0, 0.05, 1.0, 0.04]],
                   return_states=True)
    assert res.output_labels == loop.output_labels and res.state_labels == loop.state_labels
    assert res.input_labels == loop.input_labels
    t, y, x = res
    assert y.shape == (4, 11) and x.shape == (11, 11)
    np.testing.assert_allclose(res.inputs[0], 0.1)
    siso = control.ss([[-1.0]], [[1.0]], [[2.0]], 0, name="siso")
    out = simulate(siso, T, np.ones(11), 0.0)
    assert out.outputs.shape == (11,)
    np.testing.assert_allclose(out.outputs, 2 * (1 - np.exp(-T)), rtol=1e-2, atol=1e-3)
    tf = simulate(control.tf([1.0], [1.0, 1.0]), T, 1.0, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(tf.outputs, 1 - np.exp(-T), atol=1e-8)
    coarse = simulate(loop, T, 0.0, X0_LOOP, evaluation_times=T[::2], return_x=True)
    ref = control.input_output_response(loop, T, 0.0, X0_LOOP, evaluation_times=T[::2])
    np.testing.assert_array_equal(coarse.time, ref.time)
    assert len(coarse) == 3 and coarse.outputs.shape == ref.outputs.shape
    static = control.nlsys(None, lambda t, x, u, p: u ** 2, inputs=1, outputs=1, name="sq")
    np.testing.assert_allclose(simulate(static, T, T).outputs, T ** 2)


@pytest.mark.parametrize("kwargs, match", [
    (dict(timepts=[0.0]), "timepts"),
    (dict(timepts=[0.0, 1.0, 0.5]), "timepts"),
    (dict(inputs=np.zeros((3, 11))), "inputs must have shape"),
    (dict(inputs=[np.zeros((2, 5))]), "inconsistent shape"),
    (dict(X0=np.zeros(12)), "X0 has 12 entries"),
    (dict(X0=np.full(11, np.nan)), "non-finite"),
    (dict(params=[1, 2]), "params must be a mapping"),
])
def test_bad_arguments_raise_value_error(kwargs, match):
    args = dict(timepts=np.linspace(0, 1, 11), inputs=0.0, X0=X0_LOOP)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        simulate(aircraft_loop(), args.pop("timepts"), **args)


def test_non_system_is_refused():
    with pytest.raises(ValueError, match="input/output system"):
        compile_system(np.eye(2))
    with pytest.raises(ValueError, match="bound by compile_system"):
        simulate(compile_system(aircraft_loop()), np.linspace(0, 1, 3), 0.0, params={"a": 1})


@pytest.mark.parametrize("scenario, t_final", [("aircraft_mrac", 2.0),
                                               ("aircraft_mrac_discrete", 20.0)])
def test_scenario_closed_loops_match_input_output_response(scenario, t_final):
    """The library's MRAC loop (LDU controller, adaptive dead-zone inverse, dead-zone)."""
    import importlib
    module = importlib.import_module(f"adaptctl.scenarios.{scenario}")
    prob = module.simulation_problem(t_final=t_final)
    kwargs = {"solve_ivp_kwargs": prob.get("solve_ivp_kwargs")}
    ref = control.input_output_response(prob["sys"], prob["timepts"], prob["inputs"],
                                        prob["X0"], return_states=True, **kwargs)
    fast = simulate(prob["sys"], prob["timepts"], prob["inputs"], prob["X0"], **kwargs)
    assert compile_system(prob["sys"]).loops == [["ldu_controller",
                                                  "adaptive_deadzone_inverse"]]
    assert relative_error(fast.states, ref.states) < 1e-9
    assert relative_error(fast.outputs, ref.outputs) < 1e-9


def test_robot_plant_and_controller_blocks_match_the_fused_loop():
    """Five-bar robot + ADD controller composed with interconnect vs the fused closed loop."""
    from adaptctl.mrac.disturbance_decoupling import robot_add_controller
    from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel, five_bar_robot
    from adaptctl.scenarios import robot_add

    prob = robot_add.simulation_problem(t_final=0.3)
    plant = five_bar_robot()
    loop = control.interconnect(
        [plant, robot_add_controller(FiveBarModel(), QD_THESIS[:2])],
        inplist=list(prob["sys"].input_labels), outlist=list(plant.output_labels),
        name="robot")
    args = (prob["timepts"], prob["inputs"], prob["X0"])
    fast = simulate(loop, *args, solve_ivp_kwargs=prob["solve_ivp_kwargs"])
    fused = control.input_output_response(prob["sys"], *args, return_states=True,
                                          solve_ivp_kwargs=prob["solve_ivp_kwargs"])
    assert relative_error(fast.states, fused.states) < 1e-9


def test_library_backlash_blocks_keep_their_memory_exact():
    """adaptctl.blocks.backlash (memory as a real state) and its inverse in the 747 loop."""
    m, cr, cl = [1.0, 1.1], [0.02, 0.03], [-0.02, -0.01]
    loop = control.interconnect(
        [full_state_plant(), lqr_controller(), blocks.backlash_inverse(m, cr, cl),
         blocks.backlash(m, cr, cl)],
        inplist=["r[0]", "r[1]"], outlist=["phi", "psi", "u[0]", "u[1]"], name="bl_loop")
    T = np.linspace(0, 1.5, 31)
    R = reference(T)
    compare_with_python_control(loop, T, R, [0.5, 0.0, 0.0, 0.02, 0.0])
    # discrete backlash is the exact play operator
    v = np.sin(np.linspace(0, 6, 121)) * np.linspace(0.2, 1.0, 121)
    T_d = np.arange(121) * 0.05
    out = simulate(blocks.backlash(1.5, 0.1, -0.05, dt=0.05), T_d, v, [0.2])
    np.testing.assert_allclose(out.outputs, play_operator(v, 1.5, 0.1, -0.05, 0.2),
                               rtol=1e-14, atol=1e-15)


# --------------------------------------------------------------------------------------------
# The keywords of the one entry point: step, engine, the default X0, the divergence check
# --------------------------------------------------------------------------------------------

def square_root(x0=1.05):
    """``x' = -1`` from ``x0``, output ``sqrt(x)``: NaN once ``x < 0``, the solver unaware."""
    return AdaptiveIOSystem(lambda t, x, u, p: -np.ones(1), lambda t, x, u, p: np.sqrt(x),
                            x0=[x0], inputs=0, states=["x"], outputs=["y"], name="sqrt")


def blowup():
    return control.nlsys(lambda t, x, u, p: x ** 2, None, inputs=0, states=["x"],
                         outputs=["x"], name="blowup")


def test_step_selects_the_fixed_step_solver():
    loop = aircraft_loop()
    T = np.linspace(0, 2, 21)
    R = reference(T)
    a = simulate(loop, T, R, X0_LOOP, step=0.01)
    b = simulate(loop, T, R, X0_LOOP, solve_ivp_kwargs=rk4_options(0.01))
    np.testing.assert_array_equal(a.states, b.states)
    ref = control.input_output_response(loop, T, R, X0_LOOP, solve_ivp_kwargs=rk4_options(0.01))
    assert relative_error(a.states, ref.states) < 1e-12
    coarse = simulate(loop, T, R, X0_LOOP, step=0.1)
    assert relative_error(coarse.states, a.states) > 1e-9          # the step mattered


def test_step_is_refused_in_discrete_time_and_next_to_a_method():
    sys = control.ss(0.5, 1, 1, 0, dt=0.1, name="disc")
    T = np.arange(5) * 0.1
    with pytest.raises(ValueError, match=r"step=0.01.*'disc' is discrete \(dt=0.1\)"):
        simulate(sys, T, 1.0, step=0.01)
    with pytest.raises(ValueError, match="step must be a positive"):
        simulate(aircraft_loop(), T, reference(T), X0_LOOP, step=-1.0)
    with pytest.raises(ValueError, match="method='LSODA' as well"):
        simulate(aircraft_loop(), T, reference(T), X0_LOOP, step=0.01, method="LSODA")


@pytest.mark.parametrize("discrete", [False, True])
def test_python_control_engine_is_input_output_response(discrete):
    T = np.arange(41) * 0.05
    R = reference(T)
    loop, X0 = aircraft_loop(), X0_LOOP
    if discrete:
        loop = control.nlsys(lambda t, x, u, p: 0.9 * x + np.tanh(u[0] - u[1]),
                             lambda t, x, u, p: x ** 2, inputs=2, states=1, outputs=1,
                             dt=0.05, name="disc")
        X0 = [0.5]
    got = simulate(loop, T, R, X0, engine="python-control", **TIGHT)
    ref = control.input_output_response(loop, T, R, X0, solve_ivp_kwargs=TIGHT)
    np.testing.assert_array_equal(got.states, ref.states)
    np.testing.assert_array_equal(got.outputs, ref.outputs)
    fast = simulate(loop, T, R, X0, **TIGHT)
    assert relative_error(fast.states, got.states) < 1e-6


def test_engine_is_validated():
    T = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="engine must be one of.*'magic'"):
        simulate(aircraft_loop(), T, reference(T), X0_LOOP, engine="magic")
    with pytest.raises(ValueError, match="CompiledSystem"):
        simulate(compile_system(aircraft_loop()), T, reference(T), X0_LOOP,
                 engine="python-control")


def test_default_initial_state_is_that_of_the_parts():
    """A library closed loop starts at the parts' x0 (LDU estimates, adaptive inverse)."""
    from adaptctl.mrac import closed_loop, ldu_adaptive_controller

    P = aircraft_lateral(outputs=("psi", "phi"))
    xi = interactor(P, a=0.5)
    ctrl = ldu_adaptive_controller(xi, 5, [1.0, 1.0])
    loop = closed_loop(P, ctrl, xi.reference_model(),
                       nonlinearity=blocks.deadzone([1.0] * 2, [1.0] * 2, [0.05] * 2,
                                                    [-0.05] * 2),
                       inverse=blocks.adaptive_deadzone_inverse(2))
    x0 = initial_state(loop)
    assert np.any(x0 != 0)
    T = np.linspace(0, 0.5, 6)
    U = np.vstack([0.02 * np.ones((2, T.size)), np.zeros((2, T.size))])
    default = simulate(loop, T, U, step=0.01)
    np.testing.assert_array_equal(default.states[:, 0], x0)
    np.testing.assert_array_equal(default.states, simulate(loop, T, U, x0, step=0.01).states)
    zero = simulate(loop, T, U, 0.0, step=0.01)
    assert not np.array_equal(zero.states[:, 0], x0)


@pytest.mark.parametrize("engine", ["compiled", "python-control"])
def test_nan_in_the_response_raises_with_the_system_and_the_time(engine):
    T = np.linspace(0, 2, 21)
    with pytest.raises(SimulationDivergedError,
                       match=r"simulation of 'sqrt' diverged: NaN/inf .* from t = 1.1$"):
        simulate(square_root(), T, engine=engine)
    resp = simulate(square_root(), T, engine=engine, ignore_errors=True)
    assert resp.success and np.isnan(resp.y[0, -1]) and resp.time.size == T.size
    with pytest.raises(SimulationDivergedError, match="from t = 1.1"):
        check_response(resp)


@pytest.mark.parametrize("engine", ["compiled", "python-control"])
def test_solver_failure_raises_with_the_system_and_the_time(engine):
    T = np.linspace(0, 2, 21)
    with pytest.raises(SimulationDivergedError,
                       match=r"simulation of 'blowup' failed at t = 0\.9\d*: "):
        simulate(blowup(), T, [], [1.0], engine=engine)
    with pytest.raises(SimulationDivergedError,
                       match=r"'blowup' failed at t = .*state became NaN/inf"):
        simulate(blowup(), T, [], [1.0], engine=engine, step=0.01)
    resp = simulate(blowup(), T, [], [1.0], engine=engine, ignore_errors=True)
    assert not resp.success and resp.time[-1] < 1.0


def test_an_early_end_is_a_divergence():
    resp = control.TimeResponseData([0.0, 0.5, 1.0], [0.0, 0.1, 0.2], issiso=True,
                                    sysname="short")
    check_response(resp, t_final=1.0)
    with pytest.raises(SimulationDivergedError,
                       match=r"'short' stopped early at t = 1, before t = 2"):
        check_response(resp, t_final=2.0)
    with pytest.raises(SimulationDivergedError, match="'renamed'"):
        check_response(resp, "renamed", t_final=2.0)
