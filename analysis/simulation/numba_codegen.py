"""Code generation of the numba engine: one fused, compiled right-hand side per interconnection.

:class:`NumbaSystem` starts from the block-diagram analysis of
:class:`adaptctl.analysis.simulation.CompiledSystem` (leaf blocks, linear blocks eliminated into the
matrices of the work vector ``z = [x, u, y_N]``, nonlinear blocks in topological order, the
structural algebraic loops) and writes it as the source of one Python module:

* ``signals_rhs`` / ``signals_all``: the outputs of the nonlinear blocks, each through its
  :class:`~adaptctl.analysis.simulation.kernels.Kernel` (written in place into ``z`` by the kernel's
  ``output_into`` when it has one, with one scratch vector per evaluation shared by the
  kernels), their inputs gathered from ``z`` by sparse
  products written out term by term (a dense product for a large, mostly non-zero matrix);
  a loop of blocks with feedthrough is settled by Gauss-Seidel passes exactly as the Python
  path does (a block is evaluated again only when its input changed; ``AlgebraicLoopError``
  if the outputs do not settle);
* ``finish``: the state derivative (next state in discrete time), linear rows then the
  kernels' updates; ``rhs``, ``output`` and ``wout`` (the system outputs from ``z``);
  each has a form writing into given arrays with a given workspace ``WS`` (``NWS`` entries
  holding ``z``, the blocks' gathered inputs and the kernels' scratch):
  ``signals_*_ws``, ``finish_into``, ``rhs_into``, ``output_into``, ``wout_into``, so that
  the integrators allocate their buffers once per run;
* the integrators of :mod:`adaptctl.analysis.simulation.numba_integrators` and the compiled Radau of
  :mod:`adaptctl.analysis.simulation.numba_radau`.

Every function is ``numba.njit(cache=True)``. The source is written to a file named by the hash
of its text and of the kernels' code, in the cache directory (:func:`cache_directory`), so that
numba's on-disk cache finds the compiled code again in another process. The parameter vectors
of the blocks are arguments (a tuple ``P``), not constants: systems that differ only in block
parameters share the compiled code.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys as _sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numba
import numpy as np

from adaptctl.analysis.errors import AlgebraicLoopError
from adaptctl.analysis.simulation import numba_integrators, numba_radau
from adaptctl.analysis.simulation.compiled import CompiledSystem
from adaptctl.analysis.simulation.kernels import Kernel, KernelError, kernel_of

__all__ = ["CACHE_ENV", "NumbaSystem", "NumbaFallbackWarning", "cache_directory",
           "missing_kernels"]

#: Environment variable naming the directory of generated sources and numba's cache.
CACHE_ENV = "ADAPTCTL_NUMBA_CACHE"

#: A matrix block is written as a dense product when it has more entries than this and more
#: than a quarter of them are non-zero; otherwise term by term.
_DENSE_MIN = 400


class NumbaFallbackWarning(UserWarning):
    """The numba engine was asked for but a block has no kernel: the Python path runs."""


def cache_directory() -> Path:
    """Directory of the generated sources and numba's cache files.

    ``$ADAPTCTL_NUMBA_CACHE`` if set, else ``$XDG_CACHE_HOME/adaptctl/numba`` (default
    ``~/.cache/adaptctl/numba``); created on first use.

    Examples
    --------
    >>> import os
    >>> path = cache_directory()
    >>> path.is_dir(), os.environ.get("ADAPTCTL_NUMBA_CACHE") in (None, "", str(path))
    (True, True)
    """
    env = os.environ.get(CACHE_ENV)
    if env:
        path = Path(env)
    else:
        base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        path = Path(base) / "adaptctl" / "numba"
    path.mkdir(parents=True, exist_ok=True)
    return path


def missing_kernels(compiled: CompiledSystem) -> list[str]:
    """Names of the nonlinear leaf blocks of a compiled system that have no kernel."""
    plan = compiled._plan
    return [leaf.sys.name for leaf in plan["nonlin"] if kernel_of(leaf.sys) is None]


# --------------------------------------------------------------------------------------------
# Source text
# --------------------------------------------------------------------------------------------

def _term(w: float, src: str) -> str:
    if w == 1.0:
        return f"+ {src}"
    if w == -1.0:
        return f"- {src}"
    return f"+ {float(w)!r} * {src}" if w > 0 else f"- {float(-w)!r} * {src}"


class _Writer:
    """Source lines of products of constant matrices with the work vector."""

    def __init__(self) -> None:
        self.dense: list[np.ndarray] = []         # matrices passed in the tuple P (flattened)
        self.n_params = 0

    def product(self, target: str, M: np.ndarray, src: str, indent: str,
                offset: int = 0, skip: frozenset = frozenset()) -> list[str]:
        """``target[offset + r] = (M @ src)[r]`` for every row ``r`` (but the zero rows in
        ``skip``, which the caller writes itself)."""
        rows, cols = M.shape
        nnz = int(np.count_nonzero(M))
        if M.size > _DENSE_MIN and nnz > M.size // 4:
            j = self.n_params + len(self.dense)
            self.dense.append(np.ascontiguousarray(M, dtype=float).reshape(-1))
            return [f"{indent}{target}[{offset}:{offset + rows}] = "
                    f"_matvec(P[{j}], {rows}, {cols}, {src})"]
        lines = []
        for r in range(rows):
            cols_r = np.flatnonzero(M[r])
            if cols_r.size == 0 and r in skip:
                continue
            if cols_r.size == 0:
                expr = "0.0"
            else:
                expr = " ".join(_term(M[r, c], f"{src}[{c}]") for c in cols_r.tolist())
                expr = expr[2:] if expr.startswith("+ ") else "-" + expr[2:]
            lines.append(f"{indent}{target}[{offset + r}] = {expr}")
        return lines


def _kernel_fingerprint(fn: Any) -> str:
    py = getattr(fn, "py_func", fn)
    code = getattr(py, "__code__", None)
    text = f"{getattr(py, '__module__', '')}.{getattr(py, '__qualname__', '')}"
    if code is not None:
        text += code.co_code.hex() + repr(code.co_consts)
        try:
            text += str(os.path.getmtime(code.co_filename))
        except OSError:
            pass
    return text


class NumbaSystem(CompiledSystem):
    """A system compiled by numba into one fused right-hand side (see the module docstring).

    Built by :func:`adaptctl.analysis.compile_system` with ``engine="numba"``; same interface as
    :class:`CompiledSystem` (``dynamics``, ``output``, ``step``, ``outputs``, ``rhs``), every
    evaluation compiled, plus :meth:`integrate`, the compiled integrators used by
    :func:`adaptctl.analysis.simulate`.

    Attributes
    ----------
    source_path : pathlib.Path
        The generated module (in :func:`cache_directory`).
    kernels : list of Kernel
        The kernels of the nonlinear blocks, in evaluation order.
    params : tuple of ndarray
        The parameter vectors passed to the compiled functions (one per nonlinear block,
        then the dense matrices).

    Raises
    ------
    KernelError
        If a nonlinear block has no kernel (:func:`adaptctl.analysis.compile_system` falls back to
        the Python path instead, with a warning).
    """

    def __init__(self, sys, params: Mapping | None = None):
        super().__init__(sys, params)
        plan = self._plan
        nonlin = plan["nonlin"]
        kernels: list[Kernel] = []
        # an interconnection hands every block all the blocks' parameters: a value that is
        # some block's own default is not a parameter given by the user
        declared: dict[str, list] = {}
        for leaf in nonlin:
            for k, v in (getattr(leaf.sys, "params", None) or {}).items():
                declared.setdefault(k, []).append(v)
        for leaf in nonlin:
            kernel = kernel_of(leaf.sys)
            if kernel is None:
                raise KernelError(f"block {leaf.sys.name!r} has no numba kernel")
            defaults = getattr(leaf.sys, "params", None) or {}
            user = {k: v for k, v in leaf.params.items()
                    if (k in defaults and not np.array_equal(v, defaults[k]))
                    or (k not in defaults and not any(np.array_equal(v, d)
                                                      for d in declared.get(k, [])))}
            if user:
                raise KernelError(
                    f"block {leaf.sys.name!r}: its numba kernel has fixed parameters, got "
                    f"params {sorted(user)}")
            kernels.append(kernel)
        self.kernels = kernels
        self._write(plan, kernels)

    # ----------------------------------------------------------------------------------------
    def _write(self, plan: dict, kernels: list[Kernel]) -> None:
        nonlin, funcs, W, slots, order = (plan[k] for k in ("nonlin", "funcs", "W", "slots",
                                                             "order"))
        loops = [set(c) for c in plan["loops"]]
        nx, nu, nz = self._nx, self._nu, self._nz
        writer = _Writer()
        writer.n_params = len(nonlin)
        ns: dict[str, Any] = {}
        prints = []
        for k, kernel in enumerate(kernels):
            if kernel.key:
                prints.append(kernel.key)
            for name, fn in ((f"_o{k}", kernel.output), (f"_u{k}", kernel.update),
                             (f"_oi{k}", kernel.output_into), (f"_ui{k}", kernel.update_into)):
                if fn is not None:
                    ns[name] = fn
                    prints.append(_kernel_fingerprint(fn))
        # the workspace WS of one evaluation: z, then per block its input and the input of
        # its last evaluation (settle loops), then the scratch shared by in-place kernels
        ws_in, at = {}, nz
        for k, leaf in enumerate(nonlin):
            ws_in[k] = (at, at + leaf.sys.ninputs, at + 2 * leaf.sys.ninputs)
            at += 2 * leaf.sys.ninputs
        in_place = [k.work_size for k in kernels
                    if k.output_into is not None or k.update_into is not None]
        n_ws = max(at + max(in_place or [0]), 1)
        scratch = [f"    _wk = WS[{at}:{n_ws}]"] if in_place else []

        def ws_input(k: int, indent: str) -> str:
            return f"{indent}_in{k} = WS[{ws_in[k][0]}:{ws_in[k][1]}]"

        def xs(k: int) -> str:
            f = nonlin[k]
            return f"x[{f.x0}:{f.x0 + f.sys.nstates}]"

        def output_line(k: int, u_var: str, indent: str) -> str:
            """``z[slot] = output of block k`` (in place when the kernel can)."""
            sl = slots[k]
            if kernels[k].output is None:
                f = nonlin[k]
                return f"{indent}z[{sl.start}:{sl.stop}] = x[{f.x0}:{f.x0 + f.sys.noutputs}]"
            if kernels[k].output_into is not None:
                return (f"{indent}_oi{k}(t, {xs(k)}, {u_var}, P[{k}], z[{sl.start}:{sl.stop}], "
                        "_wk)")
            return f"{indent}z[{sl.start}:{sl.stop}] = _o{k}(t, {xs(k)}, {u_var}, P[{k}])"

        def evaluate(k: int, indent: str) -> list[str]:
            lines = [ws_input(k, indent)]
            if funcs[k].feedthrough:
                lines += writer.product(f"_in{k}", W[k], "z", indent)
            else:
                lines.append(f"{indent}_in{k}[:] = 0.0")
            return lines + [output_line(k, f"_in{k}", indent)]

        def settle(g: int, comp: list[int]) -> list[str]:
            passes = sum(nonlin[k].sys.noutputs for k in comp) + 2
            names = [nonlin[k].sys.name for k in comp]
            lines = []
            for k in comp:
                lines.append(f"    _last{k} = WS[{ws_in[k][1]}:{ws_in[k][2]}]")
                lines.append(f"    _last{k}[:] = 0.0")
                lines.append(ws_input(k, "    "))
                lines.append(f"    _fresh{k} = True")
            lines += ["    _settled = False", f"    for _pass in range({passes}):",
                      "        _changed = False"]
            for k in comp:
                lines += writer.product(f"_in{k}", W[k], "z", "        ")
                lines += [f"        if _fresh{k} or not same(_in{k}, _last{k}):",
                          f"            _fresh{k} = False",
                          f"            _last{k}[:] = _in{k}",
                          "            _changed = True",
                          output_line(k, f"_in{k}", "            ")]
            lines += ["        if not _changed:", "            _settled = True",
                      "            break", "    if not _settled:",
                      "        raise AlgebraicLoopError(" + repr(
                          f"algebraic loop detected among subsystems {names}: their outputs "
                          "did not settle") + ")"]
            return lines

        def body(want: set[int]) -> list[str]:
            lines = []
            for g, comp in enumerate(order):
                if not want & set(comp):
                    continue
                if set(comp) in loops:
                    lines += settle(g, comp)
                else:
                    lines += evaluate(comp[0], "    ")
            return lines

        head = scratch + [f"    z = WS[0:{nz}]", f"    z[{nx + nu}:] = 0.0", f"    z[:{nx}] = x"]
        if nu:
            head.append(f"    z[{nx}:{nx + nu}] = u")
        out = ["# generated by adaptctl (analysis.simulation.numba_codegen); do not edit",
               "import numpy as np", "from numba import njit, prange", ""]
        for name, want in (("signals_rhs", plan["for_rhs"]),
                           ("signals_all", plan["for_rhs"] | plan["for_out"])):
            out += ["@njit(cache=True)", f"def {name}_ws(t, x, u, P, WS):"] + head + body(want)
            out += ["    return z", "",
                    "@njit(cache=True)", f"def {name}(t, x, u, P):",
                    f"    return {name}_ws(t, x, u, P, np.empty({n_ws}))", ""]
        stateful = plan["stateful"]
        out += ["@njit(cache=True)", "def finish_into(t, x, z, P, WS, dx):"]
        if any(kernels[k].update_into is not None for k in stateful):
            out += scratch
        by_kernel = frozenset(j for k in stateful
                              for j in range(nonlin[k].x0, nonlin[k].x0 + nonlin[k].sys.nstates))
        out += writer.product("dx", self._X, "z", "    ", skip=by_kernel)
        for k in stateful:
            f = nonlin[k]
            out.append(ws_input(k, "    "))
            out += writer.product(f"_in{k}", W[k], "z", "    ")
            target = f"dx[{f.x0}:{f.x0 + f.sys.nstates}]"
            if kernels[k].update_into is not None:
                out.append(f"    _ui{k}(t, {xs(k)}, _in{k}, P[{k}], {target}, _wk)")
            else:
                out.append(f"    {target} = _u{k}(t, {xs(k)}, _in{k}, P[{k}])")
        out += ["    return dx", ""]
        out += ["@njit(cache=True)", "def wout_into(z, y):"]
        out += writer.product("y", self._Wout, "z", "    ")
        out += ["    return y", ""]
        out += ["@njit(cache=True)", "def finish(t, x, z, P):",
                f"    return finish_into(t, x, z, P, np.empty({n_ws}), np.empty({nx}))", "",
                "@njit(cache=True)", "def wout(z):",
                f"    return wout_into(z, np.empty({self.noutputs}))", "",
                "@njit(cache=True)", "def rhs_into(t, x, u, P, WS, dx):",
                "    return finish_into(t, x, signals_rhs_ws(t, x, u, P, WS), P, WS, dx)", "",
                "@njit(cache=True)", "def rhs(t, x, u, P):",
                f"    return rhs_into(t, x, u, P, np.empty({n_ws}), np.empty({nx}))", "",
                "@njit(cache=True)", "def output_into(t, x, u, P, WS, y):",
                "    return wout_into(signals_all_ws(t, x, u, P, WS), y)", "",
                "@njit(cache=True)", "def rhs_checked(t, x, u, P):",
                "    dx = rhs(t, x, u, P)", "    return dx, np.all(np.isfinite(dx))", "",
                "@njit(cache=True)", "def output(t, x, u, P):",
                f"    return output_into(t, x, u, P, np.empty({n_ws}), "
                f"np.empty({self.noutputs}))", "",
                "@njit(cache=True)", "def step(t, x, u, P):",
                f"    WS = np.empty({n_ws})",
                "    z = signals_all_ws(t, x, u, P, WS)",
                f"    return wout(z), finish_into(t, x, z, P, WS, np.empty({nx}))", "",
                f"NOUT = {self.noutputs}", f"NWS = {n_ws}"]
        out.append(numba_integrators.INTEGRATOR_SOURCE)
        out.append(numba_radau.RADAU_SOURCE)
        n_params = max(len(nonlin) + len(writer.dense), 1)
        out.append(numba_integrators.batch_source(n_params))
        source = "\n".join(out)
        # the helpers every generated module uses
        ns.update(interp=numba_integrators.interp, same=numba_integrators.same,
                  interp_into=numba_integrators.interp_into,
                  rms=numba_integrators.rms, _matvec=_matvec,
                  AlgebraicLoopError=AlgebraicLoopError, **numba_integrators.TABLEAU,
                  **numba_radau.RADAU_CONSTANTS)
        digest = hashlib.sha256("\n".join([source, numba.__version__, np.__version__]
                                          + prints).encode()).hexdigest()[:24]
        path = cache_directory() / f"adaptctl_{digest}.py"
        if not path.exists() or path.read_text() != source:
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(source)
            os.replace(tmp, path)
        self.source_path = path
        self.params = tuple(k.params for k in kernels) + tuple(writer.dense)
        if not self.params:
            self.params = (np.zeros(0),)
        self._module = _load(path, f"adaptctl_generated_{digest}", ns)

    # ----------------------------------------------------------------------------------------
    def dynamics(self, t: float, x: np.ndarray, u=()) -> np.ndarray:
        """State derivative (continuous time) or next state (discrete time), compiled."""
        t, x, u = float(t), _vec(x), _vec(u)
        dx, finite = self._module.rhs_checked(t, x, u, self.params)
        if not finite:
            self._explain(t, x, u)
        return dx

    def output(self, t: float, x: np.ndarray, u=()) -> np.ndarray:
        """System outputs at time ``t``, compiled."""
        t, x, u = float(t), _vec(x), _vec(u)
        y = self._module.output(t, x, u, self.params)
        if not np.all(np.isfinite(y)):
            self._explain(t, x, u, output=True)
        return y

    def _explain(self, t: float, x: np.ndarray, u: np.ndarray, output: bool = False) -> None:
        """Evaluate the blocks' Python functions where a kernel returned NaN/inf.

        A kernel signals a condition its Python function raises as a named error (for
        example a singular pose) by NaN: the Python evaluation raises that error here. If it
        raises nothing, the NaN/inf is the model's own and the compiled value stands.
        """
        with np.errstate(all="ignore"):
            if output:
                CompiledSystem.output(self, t, x, u)
            else:
                CompiledSystem.dynamics(self, t, x, u)

    def step(self, t: float, x: np.ndarray, u=()) -> tuple[np.ndarray, np.ndarray]:
        """Outputs and right-hand side (next state) from one compiled evaluation."""
        return self._module.step(float(t), _vec(x), _vec(u), self.params)

    def outputs(self, times: np.ndarray, states: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """Outputs along a trajectory, inputs given at the times themselves."""
        times = np.ascontiguousarray(times, dtype=float)
        out = np.empty((self.noutputs, times.size))
        fn, P = self._module.output, self.params
        X = np.ascontiguousarray(states.T)
        U = np.ascontiguousarray(np.asarray(inputs, dtype=float).reshape(-1, times.size).T)
        for k in range(times.size):
            out[:, k] = fn(float(times[k]), X[k], U[k], P)
        if not np.all(np.isfinite(out)):
            for k in np.flatnonzero(~np.all(np.isfinite(out), axis=0)):
                self._explain(float(times[k]), X[k], U[k], output=True)
        return out

    def rhs(self, ufun=None):
        """``f(t, x)`` for :func:`scipy.integrate.solve_ivp` (the compiled ``rhs`` per call;
        where it is not finite, the Python functions are evaluated for a named error)."""
        fn, P = self._module.rhs_checked, self.params
        zero = np.zeros(self._nu)

        def f(t, x):
            u = zero if ufun is None else np.ascontiguousarray(ufun(t), dtype=float)
            dx, finite = fn(t, x, u, P)
            if not finite:
                self._explain(t, x, u)
            return dx
        return f

    @property
    def cached(self) -> bool:
        """Whether numba's on-disk cache already holds compiled code of this module."""
        pycache = self.source_path.parent / "__pycache__"
        stem = self.source_path.stem + "."
        return pycache.is_dir() and any(p.name.startswith(stem) and p.suffix == ".nbi"
                                        for p in pycache.iterdir())

    @property
    def loaded(self) -> bool:
        """Whether this process has compiled (or loaded) the evaluation functions already."""
        m = self._module
        return any(getattr(m, name).signatures for name in ("rhs_checked", "rhs", "step"))

    def warm_up(self) -> None:
        """Compile (or load from the cache) the evaluation functions now."""
        x, u = np.zeros(self._nx), np.zeros(self._nu)
        self._module.rhs(0.0, x, u, self.params)
        self._module.step(0.0, x, u, self.params)

    def integrate(self, method: str, T: np.ndarray, U: np.ndarray, x0: np.ndarray,
                  t_eval: np.ndarray, options: Mapping, P: tuple | None = None):
        """Run a compiled integrator: ``(states, outputs, status, t_stop, filled)``.

        Discrete time returns ``(states, outputs)`` (one sample per time of ``t_eval``).

        ``method`` is ``"rk4"`` (``options["step"]``), ``"rk45"`` or ``"radau"`` (``rtol``,
        ``atol``, ``max_step``, ``first_step``; :mod:`adaptctl.analysis.simulation.numba_radau`) or
        ``"discrete"``; ``U`` holds the inputs at the times
        ``T`` (one column each); ``P`` replaces the parameter vectors (same shapes).
        """
        P = self.params if P is None else P
        m = self._module
        T = np.ascontiguousarray(T, dtype=float)
        UT = np.ascontiguousarray(np.asarray(U, dtype=float).reshape(self._nu, T.size).T)
        x0 = np.ascontiguousarray(x0, dtype=float)
        t_eval = np.ascontiguousarray(t_eval, dtype=float)
        if method == "discrete":
            return m.run_discrete(T, UT, x0, t_eval, P)
        if method == "rk4":
            X, status, t_stop, k = m.run_rk4(T, UT, x0, float(options["step"]), t_eval, P)
        elif method in ("rk45", "radau"):
            atol = np.broadcast_to(np.asarray(options.get("atol", 1e-6), dtype=float),
                                   x0.shape).copy()
            rtol = float(options.get("rtol", 1e-3))
            rtol = max(rtol, 100 * np.finfo(float).eps)
            first = options.get("first_step")
            run = m.run_rk45 if method == "rk45" else m.run_radau
            X, status, t_stop, k = run(
                T, UT, x0, t_eval, rtol, atol, float(options.get("max_step", np.inf)),
                0.0 if first is None else float(first), P)
        else:
            raise ValueError(f"method must be 'rk4', 'rk45', 'radau' or 'discrete', got "
                             f"{method!r}")
        X = X[:, :k]
        Y = m.run_outputs(T, UT, t_eval[:k], np.ascontiguousarray(X), P)
        return X, Y, status, t_stop, k


@numba.njit(cache=True)
def _matvec(flat, rows, cols, z):
    out = np.zeros(rows)
    for r in range(rows):
        acc = 0.0
        base = r * cols
        for c in range(cols):
            acc += flat[base + c] * z[c]
        out[r] = acc
    return out


def _vec(v) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(v, dtype=float).reshape(-1))


def _load(path: Path, name: str, namespace: dict):
    """Import the generated module at ``path`` with ``namespace`` in its globals."""
    module = _sys.modules.get(name)
    if module is not None and getattr(module, "__file__", None) == str(path):
        return module
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    module.__dict__.update(namespace)
    _sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
