"""Fast simulation of python-control interconnections.

:func:`control.input_output_response` evaluates an :class:`control.InterconnectedSystem` by
sweeping every subsystem repeatedly until the internal signals stop changing, copying arrays
and parameter dictionaries on every call of the right-hand side. :func:`compile_system` does the
block-diagram work once: it flattens nested interconnections into their leaf blocks, eliminates
every linear (``StateSpace``) block symbolically so that all linear signal flow becomes a few
matrix products, orders the nonlinear blocks topologically and resolves their parameters. The
resulting right-hand side calls only the blocks' own update and output functions.
:func:`simulate` integrates it with the same :func:`scipy.integrate.solve_ivp` settings that
:func:`control.input_output_response` uses (or steps a discrete-time loop exactly), and returns
a :class:`control.TimeResponseData`.

What the speedup over :func:`control.input_output_response` is made of: python-control
evaluates every block's output function once per sweep, several sweeps per right-hand side
(until the signals repeat), and evaluates the update functions after that; the compiled path
evaluates each needed output once (a block in an algebraic-looking loop as often as the loop
needs to settle) and each update once, and a :func:`adaptctl.analysis.joint_nlsys` block's shared
law once for both. The ratio is therefore large for diagrams of many cheap blocks, and approaches
the ratio of block-function calls (``benchmarks/simulate.py`` prints both) when the blocks' own
functions dominate; the solver's own work is common to both paths.
"""

from __future__ import annotations

import dis
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np
from control.nlsys import InterconnectedSystem, NonlinearIOSystem

from adaptctl.analysis.errors import AlgebraicLoopError, InvalidValueError
from adaptctl.analysis.simulation.systems import JointIOSystem

__all__ = ["CompiledSystem"]


# --------------------------------------------------------------------------------------------
# Leaves of the block diagram
# --------------------------------------------------------------------------------------------

_OPAQUE_NAMES = {"locals", "vars", "eval", "exec", "globals"}


def _reads_argument(func: Callable, position: int) -> bool:
    """Whether ``func`` may read its positional argument ``position`` (conservative).

    The answer is ``False`` only when the argument provably never reaches the function body:
    the compiled code neither loads nor captures it and does not introspect its frame.
    """
    code = getattr(func, "__code__", None)
    if code is None and hasattr(func, "__func__"):
        code = getattr(func.__func__, "__code__", None)
        position += 1                                        # bound method: skip self
    if code is None or position >= code.co_argcount:
        return True
    name = code.co_varnames[position]
    if name in code.co_cellvars:
        return True
    for ins in dis.get_instructions(code):
        arg = ins.argval
        if ins.opname.endswith("FAST") or "FAST_" in ins.opname:
            if arg == name or (isinstance(arg, tuple) and name in arg):
                return True
        if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME") and arg in _OPAQUE_NAMES:
            return True
    return False


@dataclass
class _Leaf:
    """One leaf block: where its states, inputs and outputs live in the flat problem."""

    sys: Any
    x0: int                       # first state index in the flat state vector
    y0: int                       # first output index in the stacked leaf outputs
    u0: int                       # first input index in the stacked leaf inputs
    params: dict = field(default_factory=dict)

    @property
    def linear(self) -> bool:
        return isinstance(self.sys, control.StateSpace)

    @property
    def xs(self) -> slice:
        return slice(self.x0, self.x0 + self.sys.nstates)

    def functions(self) -> _Functions:
        """Output and update functions with their resolved parameters."""
        sys, params = self.sys, self.params
        base = (type(sys)._out is NonlinearIOSystem._out
                and type(sys)._rhs is NonlinearIOSystem._rhs)
        if not base:                                      # a subclass with its own evaluation
            sys._update_params(params)
            return _Functions(sys._out, sys._rhs, None, True, None)
        if sys.outfcn is None:
            ny = sys.nstates if sys.noutputs is None else sys.noutputs
            return _Functions(None, sys.updfcn, params, False, ny)
        joint = sys.law if isinstance(sys, JointIOSystem) and sys.nstates else None
        return _Functions(sys.outfcn, sys.updfcn, params, _reads_argument(sys.outfcn, 2), None,
                          joint)


def _is_leaf(sys) -> bool:
    return not isinstance(sys, InterconnectedSystem) or isinstance(sys, control.StateSpace)


def _collect_leaves(sys, params: dict | None, leaves: list, counters: list) -> None:
    """Depth-first leaves in state order, with python-control's parameter resolution."""
    if _is_leaf(sys):
        current = dict(sys.params) if hasattr(sys, "params") else {}
        current.update(params or {})
        leaves.append(_Leaf(sys, counters[0], counters[1], counters[2], current))
        counters[0] += sys.nstates
        counters[1] += sys.noutputs
        counters[2] += sys.ninputs
        return
    for sub in sys.syslist:
        local = dict(sub.params)
        local.update(sys.params)
        local.update(params or {})
        _collect_leaves(sub, local, leaves, counters)


def _inverse_unit_minus(N: np.ndarray, what: str) -> np.ndarray:
    """``(I - N)^{-1}``; a Neumann series when ``N`` is structurally nilpotent (exact zeros)."""
    n = N.shape[0]
    if n == 0:
        return np.eye(0)
    pattern = (N != 0).astype(np.int64)
    power = pattern.copy()
    for _ in range(n):
        if not power.any():
            break
        power = ((power @ pattern) > 0).astype(np.int64)
    if not power.any():
        inverse, term = np.eye(n), np.eye(n)
        for _ in range(n):
            term = term @ N
            if not term.any():
                break
            inverse = inverse + term
        return inverse
    M = np.eye(n) - N
    cond = np.linalg.cond(M)
    if not np.isfinite(cond) or cond > 1e12:
        raise AlgebraicLoopError(
            f"{what}: the linear algebraic loop is ill-posed (condition number of I - D K "
            f"is {cond:.3g})")
    return np.linalg.inv(M)


def _wire(sys, leaves_iter, nb: int):
    """Signal algebra of ``sys`` over the basis ``b`` of stacked leaf outputs.

    Returns ``(E, T, L, K)`` with outputs ``y = E b + T u`` and stacked leaf inputs
    ``u_leaf = L b + K u`` (``u`` = inputs of ``sys``).
    """
    if _is_leaf(sys):
        leaf = next(leaves_iter)
        E = np.zeros((sys.noutputs, nb))
        E[:, leaf.y0:leaf.y0 + sys.noutputs] = np.eye(sys.noutputs)
        return (E, np.zeros((sys.noutputs, sys.ninputs)),
                np.zeros((sys.ninputs, nb)), np.eye(sys.ninputs))
    parts = [_wire(sub, leaves_iter, nb) for sub in sys.syslist]
    E_sub = np.vstack([p[0] for p in parts])
    T_sub = _block_diag([p[1] for p in parts])
    L_sub = np.vstack([p[2] for p in parts])
    K_sub = _block_diag([p[3] for p in parts])
    connect, inmap = sys.connect_map, sys.input_map
    n_sub_out = E_sub.shape[0]
    out_y, out_u = sys.output_map[:, :n_sub_out], sys.output_map[:, n_sub_out:]
    inv = _inverse_unit_minus(connect @ T_sub, f"interconnection '{sys.name}'")
    Ub, Uu = inv @ (connect @ E_sub), inv @ inmap
    E = out_y @ (E_sub + T_sub @ Ub) + out_u @ Ub
    T = (out_y @ T_sub + out_u) @ Uu
    return E, T, L_sub + K_sub @ Ub, K_sub @ Uu


def _block_diag(blocks: list[np.ndarray]) -> np.ndarray:
    rows = sum(b.shape[0] for b in blocks)
    cols = sum(b.shape[1] for b in blocks)
    out = np.zeros((rows, cols))
    r = c = 0
    for b in blocks:
        out[r:r + b.shape[0], c:c + b.shape[1]] = b
        r, c = r + b.shape[0], c + b.shape[1]
    return out


def _strongly_connected(nodes: list[int], succ: dict[int, list[int]]) -> list[list[int]]:
    """Tarjan's algorithm; components in reverse topological order of the successor graph."""
    index: dict[int, int] = {}
    low: dict[int, int] = {}
    stack: list[int] = []
    on: set[int] = set()
    out: list[list[int]] = []
    counter = [0]

    def visit(v: int) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in succ.get(v, []):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(sorted(comp))

    for v in nodes:
        if v not in index:
            visit(v)
    return out


# --------------------------------------------------------------------------------------------
# Compiled system
# --------------------------------------------------------------------------------------------

class CompiledSystem:
    """A python-control system compiled into a flat right-hand side.

    Built by :func:`compile_system`. The flat problem uses the work vector
    ``z = [x, u, y_N]`` (states, external inputs, outputs of the nonlinear blocks): the inputs of
    every block, the state derivatives of the linear blocks and the system outputs are fixed
    matrices applied to ``z``; the nonlinear blocks are evaluated in topological order.

    Attributes
    ----------
    sys : InputOutputSystem
        The system that was compiled.
    nstates, ninputs, noutputs : int
        Dimensions, equal to those of ``sys``.
    dt : float, True, 0 or None
        Time base of ``sys``.
    loops : list of list of str
        Names of the nonlinear blocks forming structural algebraic loops (a block output
        feeding, through other blocks with feedthrough, its own input), evaluated by
        fixed-point passes until every signal settles exactly (empty when the diagram is
        acyclic).

    Examples
    --------
    >>> import control, numpy as np, scipy.integrate
    >>> plant = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u", outputs="y")
    >>> sat = control.nlsys(None, lambda t, x, u, p: np.tanh(u), inputs="e", outputs="u")
    >>> err = control.summing_junction(["r", "-y"], "e")
    >>> fast = CompiledSystem(control.interconnect([plant, sat, err], inplist="r",
    ...                                            outlist="y"))
    >>> sol = scipy.integrate.solve_ivp(fast.rhs(lambda t: np.array([1.0])), (0, 10), [0.0])
    >>> round(float(sol.y[0, -1]), 2)         # x = tanh(1 - x) at rest
    0.48
    """

    def __init__(self, sys, params: Mapping | None = None):
        if isinstance(sys, control.TransferFunction):
            sys = control.ss(sys)
        if not isinstance(sys, NonlinearIOSystem):
            raise InvalidValueError(
                f"sys must be a python-control input/output system, got {type(sys).__name__}")
        if params is not None and not isinstance(params, Mapping):
            raise InvalidValueError(f"params must be a mapping, got {type(params).__name__}")
        self.sys = sys
        self.nstates, self.ninputs, self.noutputs = sys.nstates, sys.ninputs, sys.noutputs
        self.dt = sys.dt
        leaves: list[_Leaf] = []
        counters = [0, 0, 0]
        _collect_leaves(sys, dict(params) if params else None, leaves, counters)
        nx, nb, nu = counters[0], counters[1], sys.ninputs
        if nx != sys.nstates:
            raise RuntimeError(f"flattened {nx} states, system has {sys.nstates}")
        E, T, L, K = _wire(sys, iter(leaves), nb)
        self._build(leaves, E, T, L, K, nx, nb, nu)

    def _build(self, leaves, E, T, L, K, nx, nb, nu) -> None:
        lin = [leaf for leaf in leaves if leaf.linear]
        nonlin = [leaf for leaf in leaves if not leaf.linear]
        yL = np.concatenate([np.arange(f.y0, f.y0 + f.sys.noutputs) for f in lin] or
                            [np.zeros(0, int)]).astype(int)
        yN = np.concatenate([np.arange(f.y0, f.y0 + f.sys.noutputs) for f in nonlin] or
                            [np.zeros(0, int)]).astype(int)
        uL = np.concatenate([np.arange(f.u0, f.u0 + f.sys.ninputs) for f in lin] or
                            [np.zeros(0, int)]).astype(int)
        nN = yN.size
        nz = nx + nu + nN
        self._nz, self._nx, self._nu = nz, nx, nu
        # Linear leaf outputs: b_L = C_L x + D_L (L_LL b_L + L_LN b_N + K_L u)
        C_L = np.zeros((yL.size, nx))
        D_L = _block_diag([np.atleast_2d(f.sys.D).reshape(f.sys.noutputs, f.sys.ninputs)
                           for f in lin]) if lin else np.zeros((0, 0))
        r = 0
        for f in lin:
            C_L[r:r + f.sys.noutputs, f.xs] = f.sys.C
            r += f.sys.noutputs
        L_lin = L[uL]
        inv = _inverse_unit_minus(D_L @ L_lin[:, yL], f"linear blocks of '{self.sys.name}'")
        Z_L = inv @ np.hstack([C_L, D_L @ K[uL], D_L @ L_lin[:, yN]])
        # The leaf-output basis as a function of z
        Bz = np.zeros((nb, nz))
        Bz[yL] = Z_L
        Bz[yN, nx + nu:] = np.eye(nN)
        Kz = np.zeros((K.shape[0], nz))
        Kz[:, nx:nx + nu] = K
        Win = L @ Bz + Kz
        Tz = np.zeros((self.noutputs, nz))
        Tz[:, nx:nx + nu] = T
        self._Wout = E @ Bz + Tz
        # Linear state derivatives (or next states)
        X = np.zeros((nx, nz))
        for f in lin:
            if f.sys.nstates:
                X[f.xs] = f.sys.B @ Win[f.u0:f.u0 + f.sys.ninputs]
                X[f.xs, f.xs] += f.sys.A
        self._X = X
        # Nonlinear blocks: slots in z, dependency graph, evaluation order
        slots, pos = [], nx + nu
        for f in nonlin:
            slots.append(slice(pos, pos + f.sys.noutputs))
            pos += f.sys.noutputs
        funcs = [f.functions() for f in nonlin]
        W = [Win[f.u0:f.u0 + f.sys.ninputs] for f in nonlin]
        succ: dict[int, list[int]] = {}
        for j in range(len(nonlin)):
            for i in range(len(nonlin)):
                if funcs[i].feedthrough and W[j][:, slots[i]].any():
                    succ.setdefault(i, []).append(j)
        comps = _strongly_connected(list(range(len(nonlin))), succ)[::-1]

        def is_loop(c):
            return len(c) > 1 or c[0] in succ.get(c[0], [])
        self.loops = [[nonlin[k].sys.name for k in c] for c in comps if is_loop(c)]
        first = [k for k in range(len(nonlin)) if not funcs[k].feedthrough]
        order = [[k] for k in first] + [c for c in comps if not (len(c) == 1 and c[0] in first)]
        # the block-diagram analysis, read by the numba engine (analysis.simulation.numba_codegen)
        self._plan = dict(nonlin=nonlin, funcs=funcs, W=W, slots=slots, order=order,
                          loops=[c for c in comps if is_loop(c)])
        self._generate(nonlin, funcs, W, slots, order, is_loop)

    def _generate(self, nonlin, funcs, W, slots, order, is_loop) -> None:
        """Write the flat evaluation as Python source, compiled once."""
        nx, nu, nz = self._nx, self._nu, self._nz
        ns: dict[str, Any] = {"_empty": np.empty, "_ravel": np.ravel, "_X": self._X,
                              "_Wout": self._Wout}

        def xs(f):
            return f"x[{f.x0}:{f.x0 + f.sys.nstates}]"

        def inp(k):
            expr, value = _gather_source(W[k], k)
            if value is not None:
                ns[f"_g{k}"] = value
            return expr

        def call(k, which, u_expr):
            fn = funcs[k]
            f = getattr(fn, which)
            ns[f"_{which[0]}{k}"] = f
            if which == "output" and fn.passthrough is not None:
                return f"x[{nonlin[k].x0}:{nonlin[k].x0 + fn.passthrough}]"
            if fn.params is None:
                return f"_{which[0]}{k}(t, {xs(nonlin[k])}, {u_expr})"
            ns[f"_p{k}"] = fn.params
            return f"_{which[0]}{k}(t, {xs(nonlin[k])}, {u_expr}, _p{k})"

        def assign(target, expr):
            return [f"    _r = {expr}", "    try:", f"        {target} = _r",
                    "    except ValueError:", f"        {target} = _ravel(_r)"]

        def needed(mask: np.ndarray) -> set[int]:
            """Blocks whose outputs reach the columns ``mask`` of z, with their upstream."""
            want = {k for k in range(len(nonlin)) if mask[slots[k]].any()}
            grow = True
            while grow:
                grow = False
                for comp in order:
                    if is_loop(comp) and want & set(comp) and not set(comp) <= want:
                        want |= set(comp)
                        grow = True
                for k in list(want):
                    if funcs[k].feedthrough:
                        for i in range(len(nonlin)):
                            if i not in want and W[k][:, slots[i]].any():
                                want.add(i)
                                grow = True
            return want

        def body(want: set[int], use_joint: bool = False) -> tuple[list[str], set[int]]:
            """Output evaluations of the blocks ``want``, and the joint blocks among them.

            With ``use_joint``, a joint block with feedthrough outside a loop is evaluated
            through its law, its derivative kept in ``_j<k>`` for ``finish``: its input is final
            there, since every block it reads comes earlier in the topological order.
            """
            out, joint = [], set()
            for g, comp in enumerate(order):
                if not want & set(comp):
                    continue
                if is_loop(comp):
                    out += settle(g, comp)
                    continue
                k = comp[0]
                if funcs[k].feedthrough:
                    u_expr = inp(k)
                else:
                    ns[f"_zero{k}"] = np.zeros(nonlin[k].sys.ninputs)
                    u_expr = f"_zero{k}"
                sl = slots[k]
                if use_joint and funcs[k].joint is not None and funcs[k].feedthrough:
                    ns[f"_jl{k}"], ns[f"_p{k}"] = funcs[k].joint, funcs[k].params
                    out.append(f"    _j{k} = _jl{k}(t, {xs(nonlin[k])}, {u_expr}, _p{k})")
                    out += assign(f"z[{sl.start}:{sl.stop}]", f"_j{k}[1]")
                    joint.add(k)
                    continue
                out += assign(f"z[{sl.start}:{sl.stop}]", call(k, "output", u_expr))
            return out, joint

        def settle(g: int, comp: list[int]) -> list[str]:
            """Fixed point of a group of blocks whose outputs may feed their own inputs.

            Gauss-Seidel passes from zero outputs; a block is evaluated again only when its
            input changed (bitwise). When the signals are acyclic (feedthrough that is
            structural only), each pass settles at least one more output signal, so the number
            of outputs + 1 passes settles them and one more pass sees nothing change; the fixed
            point is then exact: every output equals its block's output function at its
            current input, as python-control's sweeps require. Otherwise the group is a true
            algebraic loop and raises.
            """
            passes = sum(nonlin[k].sys.noutputs for k in comp) + 2
            ns[f"_loop_error{g}"] = _loop_error([nonlin[k].sys.name for k in comp])
            # the passes start from zero outputs: z is a fresh zero vector in every function
            lines = ["    " + " = ".join(f"_last{k}" for k in comp) + " = None"]
            lines += [f"    for _pass in range({passes}):", "        _changed = False"]
            for k in comp:
                sl = slots[k]
                lines += [f"        _v = {inp(k)}", "        _key = _v.tobytes()",
                          f"        if _key != _last{k}:", f"            _last{k} = _key",
                          "            _changed = True"]
                lines += ["        " + line for line in
                          assign(f"z[{sl.start}:{sl.stop}]", call(k, "output", "_v"))]
            lines += ["        if not _changed:", "            break", "    else:",
                      f"        _loop_error{g}(t)"]
            return lines

        def finish(joint: set[int]) -> list[str]:
            lines = ["    xdot = _X @ z" if nx else "    xdot = _empty(0)"]
            for k in stateful:
                f = nonlin[k]
                update = f"_j{k}[0]" if k in joint else call(k, "update", inp(k))
                lines += assign(f"xdot[{f.x0}:{f.x0 + f.sys.nstates}]", update)
            lines.append("    return xdot")
            return lines

        stateful = [k for k, f in enumerate(nonlin) if f.sys.nstates]
        rhs_mask = (self._X != 0).any(axis=0)
        for k in stateful:
            rhs_mask |= (W[k] != 0).any(axis=0)
        for_rhs = needed(rhs_mask)
        for_out = needed((self._Wout != 0).any(axis=0))
        self._plan.update(for_rhs=for_rhs, for_out=for_out, stateful=stateful)
        # unevaluated slots stay exactly zero, so the products below never see garbage
        lines = [f"    z = _zeros({nz})", f"    z[:{nx}] = x"]
        head = list(lines)
        if nu:
            lines.append(f"    z[{nx}:{nx + nu}] = u")
            head.append(f"    z[{nx}:{nx + nu}] = _ufun(t)")
        ns["_zeros"] = np.zeros
        # Only the solver's right-hand side ``_rhs`` evaluates joint blocks through their law:
        # ``_signals*`` and ``_finish`` (dynamics, output, the discrete-time steps) keep outputs
        # and updates apart, and a discrete-time system never uses ``_rhs``.
        rhs_body, joint = body(for_rhs, use_joint=control.isctime(self.sys))
        source = "\n".join(
            ["def _signals_rhs(t, x, u):"] + lines + body(for_rhs)[0] + ["    return z"]
            + ["def _signals_out(t, x, u):"] + lines + body(for_out)[0] + ["    return z"]
            + ["def _signals(t, x, u):"] + lines + body(for_rhs | for_out)[0] + ["    return z"]
            + ["def _finish(t, x, z):"] + finish(set())
            + ["def _rhs(t, x):"] + head + rhs_body + finish(joint))
        self._source, self._namespace = source, ns
        self._code = compile(source, f"<compiled {self.sys.name}>", "exec")
        local = dict(ns, _ufun=None)
        exec(self._code, local)
        self._signals, self._finish = local["_signals"], local["_finish"]
        self._signals_rhs, self._signals_out = local["_signals_rhs"], local["_signals_out"]

    # ----------------------------------------------------------------------------------------
    def dynamics(self, t: float, x: np.ndarray, u=()) -> np.ndarray:
        """State derivative (continuous time) or next state (discrete time).

        Same value as ``sys.dynamics(t, x, u, params)`` of the compiled system.
        """
        x = np.asarray(x, dtype=float).reshape(-1)
        u = np.asarray(u, dtype=float).reshape(-1)
        return self._finish(t, x, self._signals_rhs(t, x, u))

    def output(self, t: float, x: np.ndarray, u=()) -> np.ndarray:
        """System outputs at time ``t`` (same value as ``sys.output(t, x, u, params)``)."""
        x = np.asarray(x, dtype=float).reshape(-1)
        return self._Wout @ self._signals_out(t, x, np.asarray(u, dtype=float).reshape(-1))

    def step(self, t: float, x: np.ndarray, u=()) -> tuple[np.ndarray, np.ndarray]:
        """Outputs and right-hand side from one evaluation of the diagram."""
        z = self._signals(t, x, u)
        return self._Wout @ z, self._finish(t, x, z)

    def outputs(self, times: np.ndarray, states: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """Outputs along a trajectory (columns of ``states`` and ``inputs`` at ``times``)."""
        nx, nu = self._nx, self._nu
        if self._nz == nx + nu:                        # linear signal flow: one product
            return self._Wout @ np.vstack([states, inputs]) if self._nz else \
                np.zeros((self.noutputs, len(times)))
        signals = self._signals_out
        X, U = np.ascontiguousarray(states.T), np.ascontiguousarray(inputs.T)
        Z = np.empty((len(times), self._nz))
        for k, t in enumerate(np.asarray(times).tolist()):
            Z[k] = signals(t, X[k], U[k])
        return self._Wout @ Z.T

    def rhs(self, ufun: Callable[[float], np.ndarray] | None = None):
        """``f(t, x)`` for :func:`scipy.integrate.solve_ivp`, inputs given by ``ufun(t)``.

        Without ``ufun`` the external inputs are zero.
        """
        if ufun is None:
            zero = np.zeros(self._nu)

            def ufun(t):
                return zero
        local = dict(self._namespace, _ufun=ufun)
        exec(self._code, local)
        return local["_rhs"]


@dataclass
class _Functions:
    output: Callable
    update: Callable
    params: dict | None           # None: the callables take (t, x, u)
    feedthrough: bool
    passthrough: int | None       # output = x[:passthrough] (outfcn=None)
    joint: Callable | None = None  # law(t, x, u, params) -> (dxdt, y) of a JointIOSystem


def _gather_source(W: np.ndarray, k: int) -> tuple[str, Any]:
    """Source text evaluating ``W @ z``, and the constant it needs (or None)."""
    if W.shape[0] == 0:
        return "_empty(0)", None
    nonzero = W != 0
    if (nonzero.sum(axis=1) == 1).all() and (W[nonzero] == 1).all():
        idx = np.argmax(nonzero, axis=1)
        if (np.diff(idx) == 1).all():
            return f"z[{int(idx[0])}:{int(idx[-1]) + 1}]", None
        return f"z[_g{k}]", idx
    return f"_g{k} @ z", np.ascontiguousarray(W)


def _loop_error(names: list[str]) -> Callable[[float], None]:
    def fail(t: float) -> None:
        raise AlgebraicLoopError(
            f"algebraic loop detected among subsystems {names}: their outputs did not settle "
            f"at t={t:g}")
    return fail
