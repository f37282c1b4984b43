"""Wall time of control.input_output_response vs analysis.simulate vs a hand-fused model.

Each closed loop is simulated three ways with the same solve_ivp settings (RK45, the
python-control defaults, t_eval = timepts):

* ``control.input_output_response`` on the python-control interconnection;
* ``adaptctl.analysis.simulate`` (the compiled interconnection);
* a hand-fused single right-hand-side function of the same model, written out here (plus
  its outputs at the time points, vectorised, so that both produce the same response).

By default the numba engine is measured (:func:`engine_case`): per scenario loop the lines
``speedup <loop> X`` (input_output_response / ``simulate(engine="numba")`` at the scenario's
own solver settings) and ``vs_hand <loop> X`` (engine / hand-written numba model,
``benchmarks/hand_numba.py``, ``benchmarks/hand_robot.py``), and last ``speedup X``, the
minimum over the loops; compile times are printed apart. robot-add runs at the scenario's
``gamma = 0.1`` (RK45) and, as ``robot-add-stiff``, at ``gamma = 0.01`` of its sweep (Radau).
Both figures are wall-time ratios; the same ratios in CPU time of the calling thread (which
other processes on a busy machine do not inflate) are printed beside.
``--python-path`` prints the Python engine's analysis below instead:
the times and ratios per loop (first a 747 + dead-zone loop of cheap blocks for reference),
the last line ``speedup <X>`` the smaller python-control / fast-path ratio.
Run: ``PYTHONPATH=. python benchmarks/simulate.py [--python-path]``.

Two further lines per loop say what bounds that ratio. The calls of each block function per
right-hand side, python-control / fast path: python-control evaluates every output once per
sweep, and sweeps until the signals repeat; the fast path evaluates each needed output once
(the controller-inverse group of aircraft-mrac as often as its triangular coupling needs to
settle) and a joint block's law once. When the blocks' own functions dominate, the speedup
tends to the ratio of those calls, whatever the fast path's overhead. And ``solve_ivp``'s own
work (the fast path's solver time outside the right-hand side): python-control's time divided
by it is the speedup a right-hand side of zero cost would reach.
"""

from __future__ import annotations

import os
import time

import control
import numpy as np
import scipy.integrate

from adaptctl.analysis import compile_system, simulate
from adaptctl.plants import aircraft_lateral

REPEATS = 3
#: Seconds of repeated runs of a fast contestant within one round of :func:`engine_case`.
ROUND_S = 0.2


def best_time(fn, repeats=REPEATS):
    best, out = np.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def interpolator(T, U):
    """python-control's input interpolation (linear, clipped), as a hand-written model has."""
    def ufun(t):
        idx = np.clip(np.searchsorted(T, t, side="left"), 1, len(T) - 1)
        a = (t - T[idx - 1]) / (T[idx] - T[idx - 1])
        return U[:, idx - 1] * (1.0 - a) + U[:, idx] * a
    return ufun


# ---------------------------------------------------------------------------------------------
# Representative loop: 747 lateral dynamics, LQR tracking controller, dead-zone actuator
# ---------------------------------------------------------------------------------------------

DZ = dict(mr=1.1, br=0.02, ml=0.9, bl=-0.03)


def deadzone_characteristic(v, mr, br, ml, bl):
    return np.where(v >= br, mr * (v - br), np.where(v <= bl, ml * (v - bl), 0.0))


def aircraft_deadzone_problem(t_final=60.0):
    P = aircraft_lateral()
    states = list(P.state_labels)
    plant = control.ss(P.A, P.B, np.eye(5), 0, inputs=["u[0]", "u[1]"], outputs=states,
                       states=states, name="aircraft")
    K, _, _ = control.lqr(P.A, P.B, np.diag([1, 1, 1, 10, 10]), np.eye(2))
    ctrl = control.ss([], [], [], np.hstack([-K, K[:, 3:5]]), inputs=states + ["r[0]", "r[1]"],
                      outputs=["v[0]", "v[1]"], name="controller")
    dz = control.nlsys(None, lambda t, x, u, p: deadzone_characteristic(u, **p),
                       inputs=["v[0]", "v[1]"], outputs=["u[0]", "u[1]"], params=dict(DZ),
                       name="deadzone")
    loop = control.interconnect([plant, ctrl, dz], inplist=["r[0]", "r[1]"],
                                outlist=["phi", "psi", "u[0]", "u[1]"], name="aircraft_deadzone")
    T = np.linspace(0, t_final, int(20 * t_final) + 1)
    R = np.vstack([0.2 * np.sign(np.sin(0.3 * T)), 0.1 * np.sin(0.15 * T)])
    problem = {"sys": loop, "timepts": T, "inputs": R, "X0": [1.0, 0, 0, 0.05, 0]}

    A, B, Kx, Kr = P.A, P.B, -K, K[:, 3:5]

    def hand_fused():
        ufun = interpolator(T, R)

        def rhs(t, x):
            u = deadzone_characteristic(Kx @ x + Kr @ ufun(t), **DZ)
            return A @ x + B @ u

        def outputs(t, x):                     # vectorised over the time points
            u = deadzone_characteristic(Kx @ x + Kr @ R, **DZ)
            return np.vstack([x[3], x[4], u])
        return rhs, outputs
    return "aircraft + dead-zone (representative)", problem, hand_fused


# ---------------------------------------------------------------------------------------------
# robot-add: five-bar robot with the ADD controller (4-36)
# ---------------------------------------------------------------------------------------------

def robot_add_problem(t_final=3.0):
    """The scenario's problem, its loop composed from the plant and controller blocks.

    ``simulation_problem()`` returns the loop already fused by hand into one
    ``NonlinearIOSystem`` (``adaptctl.mrac.disturbance_decoupling.robot_closed_loop``); it is the
    hand-fused baseline here. The python-control composition of the same model is
    ``interconnect(five_bar_robot(), robot_add_controller(...))``, with the same states.
    """
    from adaptctl.mrac.disturbance_decoupling import robot_add_controller
    from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel, five_bar_robot
    from adaptctl.scenarios import robot_add

    problem = robot_add.simulation_problem(t_final=t_final)
    fused = problem["sys"]
    plant = five_bar_robot()
    ctrl = robot_add_controller(FiveBarModel(), QD_THESIS[:2])
    composed = control.interconnect(
        [plant, ctrl], inplist=list(fused.input_labels),
        outlist=list(plant.output_labels) + list(ctrl.output_labels), name="robot_add")
    x_test = problem["X0"] + 0.01
    u_test = problem["inputs"][:, 3]
    assert np.allclose(composed.dynamics(0.1, x_test, u_test),
                       fused.dynamics(0.1, x_test, u_test), rtol=1e-12, atol=1e-12)
    T, U = problem["timepts"], problem["inputs"]

    def hand_fused():
        ufun = interpolator(T, U)
        upd, out = fused.updfcn, fused.outfcn

        def rhs(t, x):
            return upd(t, x, ufun(t), {})

        def outputs(t, x):
            return np.stack([out(tk, x[:, k], U[:, k], {}) for k, tk in enumerate(t)], axis=1)
        return rhs, outputs
    single = dict(problem)
    problem = dict(problem, sys=composed)
    return "robot-add (plant + ADD controller)", problem, hand_fused, single


def aircraft_case():
    return aircraft_deadzone_problem() + (None,)


# ---------------------------------------------------------------------------------------------
# aircraft-mrac: 747, LDU adaptive controller, adaptive dead-zone inverse, dead-zone
# ---------------------------------------------------------------------------------------------

def aircraft_mrac_problem(t_final=10.0):
    """The scenario's closed loop and a hand-fused right-hand side of the same model.

    The hand-fused function evaluates each block's own update/output functions once per
    signal it needs, with the signal routing written out (plant, reference model, tracking
    error, controller, adaptive inverse, dead-zone). The controller's ``ud`` depends on the
    regressor ``omegaN, aN`` the inverse computes from ``ud`` itself, through a triangular
    coupling of the two channels: two controller/inverse passes settle it (checked below).
    """
    from adaptctl.scenarios import aircraft_mrac

    problem = aircraft_mrac.simulation_problem(t_final=t_final)
    loop = problem["sys"]
    blk = {s.name: s for s in loop.syslist}
    plant, ctrl, ref = blk["plant"], blk["ldu_controller"], blk["reference_model"]
    dz, inv = blk["deadzone"], blk["adaptive_deadzone_inverse"]
    assert ctrl.input_labels[:9] == ["e[0]", "e[1]"] + [f"x[{j}]" for j in range(5)] + \
        ["r[0]", "r[1]"] and ctrl.input_labels[9:17] == inv.output_labels[2:10]
    assert inv.input_labels == ctrl.output_labels[:10]
    assert [s.nstates for s in loop.syslist] == [5, 94, 4, 0, 0, 0]
    A, B, C = (np.asarray(m) for m in (plant.A, plant.B, plant.C))
    Am, Bm, Cm = (np.asarray(m) for m in (ref.A, ref.B, ref.C))
    c_out, c_upd, c_par = ctrl.outfcn, ctrl.updfcn, ctrl.params
    i_out, d_out = inv.outfcn, dz.outfcn
    T, U = problem["timepts"], problem["inputs"]
    empty = np.zeros(0)

    def signals(t, x, rw):
        xp, xc, xm = x[0:5], x[5:99], x[99:103]
        y = C @ xp
        e = y[0:2] - Cm @ xm
        cin = np.concatenate([e, xp, rw[0:2], np.zeros(10)])
        for _ in range(2):                      # ud <-> (omegaN, aN): two passes settle it
            cy = c_out(t, xc, cin, c_par)
            iy = i_out(t, empty, cy[0:10], {})
            cin[9:19] = iy[2:12]
        u = d_out(t, empty, iy[0:2], {})
        return xp, xc, xm, y, e, cin, cy, iy, u

    def hand_fused():
        ufun = interpolator(T, U)

        def rhs(t, x):
            rw = ufun(t)
            xp, xc, xm, _, _, cin, _, _, u = signals(t, x, rw)
            return np.concatenate([A @ xp + B @ np.concatenate([u, rw[2:4]]),
                                   c_upd(t, xc, cin, c_par), Am @ xm + Bm @ rw[0:2]])

        def outputs(times, X):
            cols = []
            for k, t in enumerate(times):
                _, xc, xm, y, e, cin, _, iy, u = signals(t, X[:, k], U[:, k])
                cy = c_out(t, xc, cin, c_par)   # eps at the settled regressor
                cols.append(np.concatenate([y[0:2], Cm @ xm, e, iy[0:2], u, cy]))
            return np.stack(cols, axis=1)
        return rhs, outputs
    return "aircraft-mrac (adaptive inverse)", problem, hand_fused, None


# ---------------------------------------------------------------------------------------------

def solver_own_time(sys, T, U, x0, params, solver):
    """Wall time of the fast path's solve_ivp run outside its right-hand side (best of runs).

    The right-hand side is timed from inside a wrapper; the wrapper's own cost per call
    (calibrated on a no-op) is taken off, so that it does not count as the solver's work.
    """
    from adaptctl.analysis.simulation.response import _interpolator

    rhs = compile_system(sys, params).rhs(_interpolator(T, U))
    clock = time.perf_counter
    spent, calls = [0.0], [0]

    def wrap(fun):
        def timed(t, x):
            start = clock()
            out = fun(t, x)
            spent[0] += clock() - start
            calls[0] += 1
            return out
        return timed

    def noop(t, x):
        return x
    n = 20000
    start = clock()
    for _ in range(n):
        noop(0.0, x0)
    direct = clock() - start
    spent[0], timed_noop = 0.0, wrap(noop)
    start = clock()
    for _ in range(n):
        timed_noop(0.0, x0)
    extra = max((clock() - start - spent[0] - direct) / n, 0.0)   # wrapper's cost per call

    timed = wrap(rhs)

    def run():
        spent[0], calls[0] = 0.0, 0
        start = clock()
        scipy.integrate.solve_ivp(timed, (T[0], T[-1]), x0, t_eval=T, **solver)
        return clock() - start - spent[0] - calls[0] * extra
    return min(run() for _ in range(REPEATS))


def _block_functions(sys, codes=None):
    """Code objects of the nonlinear leaf blocks' functions: {code: (blocks, role)}.

    Nested interconnections are walked down to their leaves. Blocks whose functions share one
    code object (built by the same factory) are counted together, under all their names.
    """
    from adaptctl.analysis import JointIOSystem

    codes = {} if codes is None else codes
    for block in getattr(sys, "syslist", [sys]):
        if isinstance(block, control.StateSpace):
            continue
        if hasattr(block, "syslist"):
            _block_functions(block, codes)
            continue
        roles = [("law", getattr(block, "law", None))] if isinstance(block, JointIOSystem) \
            else [("output", block.outfcn)] + ([("update", block.updfcn)] if block.nstates else [])
        for role, fn in roles:
            code = getattr(getattr(fn, "__func__", fn), "__code__", None)
            if code is not None:
                names = codes.get(code, ("", role))[0]
                codes[code] = ("+".join(filter(None, [names, block.name])), role)
    return codes


def evaluations_per_rhs(sys, x, u, params):
    """Calls of each block function in one right-hand side: python-control vs the fast path."""
    import sys as _sys

    codes = _block_functions(sys)

    def count(fn):
        calls = dict.fromkeys(codes.values(), 0)

        def profiler(frame, event, arg):
            if event == "call" and frame.f_code in codes:
                calls[codes[frame.f_code]] += 1
        _sys.setprofile(profiler)
        try:
            fn()
        finally:
            _sys.setprofile(None)
        return calls
    pc = count(lambda: sys.dynamics(0.0, x, u, params))
    rhs = compile_system(sys, params).rhs(lambda t: u)
    fast = count(lambda: rhs(0.0, x))
    return ", ".join(f"{name} {role} {pc[k]}/{fast[k]}" for k in pc for name, role in [k])


def run_case(name, problem, hand_fused, single=None):
    sys, T, U, X0 = problem["sys"], problem["timepts"], problem["inputs"], problem["X0"]
    params = problem.get("params")
    opts = dict(problem.get("solve_ivp_kwargs") or {})
    U = np.atleast_2d(np.asarray(U, dtype=float))
    if U.shape[1] != T.size:
        U = np.broadcast_to(U.reshape(-1, 1), (sys.ninputs, T.size))
    x0 = np.asarray(X0, dtype=float).reshape(-1)
    x0 = np.concatenate([x0, np.zeros(sys.nstates - x0.size)])

    t_pc, ref = best_time(lambda: control.input_output_response(
        sys, T, U, x0, params=params, solve_ivp_kwargs=opts, return_states=True))
    t_fast, fast = best_time(lambda: simulate(sys, T, U, x0, params=params,
                                              solve_ivp_kwargs=opts))
    t_compile, _ = best_time(lambda: compile_system(sys, params))

    solver = {"method": "RK45", **opts}           # python-control's defaults

    def fused():
        rhs, outputs = hand_fused()
        soln = scipy.integrate.solve_ivp(rhs, (T[0], T[-1]), x0, t_eval=T, **solver)
        return soln, outputs(soln.t, soln.y)
    t_hand, (hand, y_hand) = best_time(fused)
    t_solver = solver_own_time(sys, T, U, x0, params, solver)
    scale = max(np.max(np.abs(ref.states)), 1e-300)
    print(f"{name}: {sys.nstates} states, {len(getattr(sys, 'syslist', [sys]))} blocks, "
          f"{T.size} time points")
    print(f"  input_output_response {t_pc:8.3f} s")
    print(f"  analysis.simulate     {t_fast:8.3f} s   (compile {1e3 * t_compile:.1f} ms)")
    print(f"  hand-fused rhs        {t_hand:8.3f} s")
    print(f"  ratio python-control / fast path {t_pc / t_fast:6.1f}")
    print(f"  ratio fast path / hand-fused     {t_fast / t_hand:6.2f}")
    print(f"  ratio python-control / hand-fused {t_pc / t_hand:5.1f}   (the speedup of a fast path "
          "exactly as fast as the hand-fused model)")
    print("  block-function calls per right-hand side (python-control/fast path): "
          + evaluations_per_rhs(sys, x0 + 0.01, U[:, T.size // 2], params))
    print(f"  solve_ivp's own work {t_solver:8.3f} s   (ceiling of any speedup, a right-hand side "
          f"of zero cost: {t_pc / t_solver:.1f})")
    d_fast = np.max(np.abs(fast.states - ref.states)) / scale
    d_hand = np.max(np.abs(hand.y - ref.states)) / scale
    assert y_hand.shape[1] == ref.outputs.shape[1]
    y_scale = max(np.max(np.abs(ref.outputs)), 1e-300)
    d_out = np.max(np.abs(fast.outputs - ref.outputs)) / y_scale
    same = y_hand.shape == ref.outputs.shape and single is None
    d_hand_out = f"{np.max(np.abs(y_hand - ref.outputs)) / y_scale:.1e}" if same else "n/a"
    print(f"  max state difference to python-control (relative): fast path {d_fast:.1e}, "
          f"hand-fused {d_hand:.1e}; outputs: fast path {d_out:.1e}, hand-fused {d_hand_out}")
    if single is not None:                      # the scenario's own one-block system
        s_sys = single["sys"]
        t_pc1, _ = best_time(lambda: control.input_output_response(
            s_sys, T, U, x0, solve_ivp_kwargs=opts))
        t_fast1, _ = best_time(lambda: simulate(s_sys, T, U, x0, solve_ivp_kwargs=opts))
        print(f"  (scenario's one-block system: input_output_response {t_pc1:.3f} s, "
              f"adaptctl.analysis.simulate {t_fast1:.3f} s, ratio {t_pc1 / t_fast1:.2f})")
    return t_pc / t_fast


def cases():
    return [aircraft_mrac_problem(), robot_add_problem()]


def engine_case(label, problem, hand=None):
    """``speedup <label>`` of the numba engine over input_output_response, ``vs_hand <label>``.

    Contestants, interleaved, best of ``REPEATS`` rounds (a contestant faster than
    ``ROUND_S`` runs repeatedly within a round): ``control.input_output_response``,
    ``adaptctl.analysis.simulate`` with the Python engine, with the numba engine (compiled
    beforehand: the compile time is printed apart) and the hand-written numba model (``hand``, a
    callable returning states and outputs, compiled beforehand as well). Returns the speedup.
    """
    import warnings

    sys, T, U, X0 = problem["sys"], problem["timepts"], problem["inputs"], problem["X0"]
    opts = dict(problem.get("solve_ivp_kwargs") or {})
    U = np.atleast_2d(np.asarray(U, dtype=float))
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fast = compile_system(sys, engine="numba")
    simulate(fast, T, U, X0, solve_ivp_kwargs=opts)        # compiles the integrator
    t_compile = time.perf_counter() - start
    contestants = {
        "input_output_response": lambda: control.input_output_response(
            sys, T, U, X0, solve_ivp_kwargs=opts, return_states=True),
        "simulate, python engine": lambda: simulate(sys, T, U, X0, solve_ivp_kwargs=opts,
                                                     engine="python", return_states=True),
        "simulate, numba engine": lambda: simulate(fast, T, U, X0, solve_ivp_kwargs=opts,
                                                    return_states=True),
    }
    t_hand_compile = None
    if hand is not None:
        start = time.perf_counter()
        hand()
        t_hand_compile = time.perf_counter() - start
        contestants["hand-written numba"] = hand
    best = dict.fromkeys(contestants, np.inf)
    cpu = dict.fromkeys(contestants, np.inf)              # CPU time of the (single) thread
    results = {}
    # a run of a few milliseconds is repeated within each round (as often as fills about
    # ROUND_S seconds), so that a fast contestant's minimum is not left to three samples of a
    # busy moment while a slow one's spans seconds
    burst = {}
    for name, fn in contestants.items():
        start = time.perf_counter()
        fn()
        burst[name] = int(min(max(ROUND_S / max(time.perf_counter() - start, 1e-6), 1), 50))
    for _ in range(REPEATS):                              # interleaved repeats
        for name, fn in contestants.items():
            for _ in range(burst[name]):
                start, start_cpu = time.perf_counter(), time.thread_time()
                results[name] = fn()
                cpu[name] = min(cpu[name], time.thread_time() - start_cpu)
                best[name] = min(best[name], time.perf_counter() - start)
    ref = results["input_output_response"]
    print(f"{label}: {sys.nstates} states, {T.size} time points, solver {opts or 'RK45'}")
    if caught:
        print(f"  (numba engine fell back: {caught[0].message})")
    print(f"  numba engine compile (first call, or cache load) {t_compile:.2f} s"
          + (f"; hand-written model {t_hand_compile:.2f} s" if t_hand_compile else ""))
    scale = max(np.max(np.abs(ref.states)), 1e-300)
    for name, t in best.items():
        res = results[name]
        states = res[0] if isinstance(res, tuple) else res.states
        diff = np.max(np.abs(states - ref.states)) / scale
        print(f"  {name:26s} {t:9.4f} s   ratio {best['input_output_response'] / t:7.1f}   "
              f"state difference {diff:.1e}")
    speedup = best["input_output_response"] / best["simulate, numba engine"]
    line = (f"  CPU time of the thread (insensitive to other load, {os.getloadavg()[0]:.1f} "
            f"now): speedup {cpu['input_output_response'] / cpu['simulate, numba engine']:.1f}")
    if hand is not None:
        line += f", vs_hand {cpu['simulate, numba engine'] / cpu['hand-written numba']:.2f}"
    print(line)
    print(f"speedup {label} {speedup:.1f}")
    if hand is not None:
        print(f"vs_hand {label} {best['simulate, numba engine'] / best['hand-written numba']:.2f}")
    else:
        print(f"vs_hand {label} n/a (no hand-written numba model)")
    return speedup


def main():
    import sys as _sys

    if "--python-path" in _sys.argv:                    # the Python engine's own analysis
        print("reference loop with cheap blocks (not part of the speedup figure):")
        run_case(*aircraft_case())
        print()
        ratios = [run_case(*case) for case in cases()]
        print(f"speedup {min(ratios):.1f}")
        return
    from hand_numba import aircraft_mrac_hand
    from hand_robot import robot_add_hand

    from adaptctl.scenarios import aircraft_mrac, robot_add

    air = aircraft_mrac.simulation_problem(t_final=10.0)
    ratios = [engine_case("aircraft-mrac", air,
                          aircraft_mrac_hand(air, air["solve_ivp_kwargs"]["step"]))]
    # the scenario's gamma (0.1: RK45) and a stiff one of its sweep (0.01: Radau)
    for label, gamma in (("robot-add", 0.1), ("robot-add-stiff", 0.01)):
        robot = robot_add.simulation_problem(t_final=3.0, gamma=gamma)
        ratios.append(engine_case(label, robot, robot_add_hand(robot, gamma)))
    print(f"speedup {min(ratios):.1f}")


if __name__ == "__main__":
    main()
