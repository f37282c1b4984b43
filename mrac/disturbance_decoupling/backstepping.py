r"""Adaptive backstepping with almost disturbance decoupling, Abareghi (2015), Chapter 3.

A symbolic (sympy) designer for MIMO lower-triangular systems with unknown constant parameters
``theta`` (p of them) and disturbances ``w`` (q of them), eq. (3-15)::

    x_i^j' = x_i^(j+1) + theta^T phi_i^j(x) + psi_i^j(x)^T w,      j = 1 .. rho_i - 1
    x_i^rho_i' = u_i   + theta^T phi_i^rho_i(x) + psi_i^rho_i(x)^T w,
    y_i = x_i^1,                                                    i = 1 .. m.

*Lower triangular*: ``phi_i^j`` and ``psi_i^j`` depend only on states of levels ``<= j`` (any
subsystem), ``x_k^l`` with ``l <= j``.

Design (tuning functions, one estimate)
---------------------------------------
The ``N = sum rho_i`` steps are taken in the order (level, subsystem), with every last step
``j = rho_i`` (where ``u_i`` appears) after all others.  For step ``s = (i, j)`` with
``alpha_p = alpha_i^(j-1)`` (``alpha_i^0 = 0``)::

    z_s     = x_i^j - alpha_p
    w_s     = phi_i^j - sum_x (d alpha_p / dx) phi_x             (regressor of z_s')
    psib_s  = psi_i^j - sum_x (d alpha_p / dx) psi_x             (disturbance gain of z_s')
    tau_s   = tau_(s-1) + w_s z_s                                (tuning function, tau_0 = 0)
    alpha_s = -c_s z_s - z_(i,j-1) - theta^^T w_s + sum_x (d alpha_p/dx) x_next
              + (d alpha_p / d theta^) Gamma tau_s
              + sum_(r<s) z_r (d alpha_(prev r) / d theta^) Gamma w_s
              - |psib_s|^2 z_s / (4 gamma_s^2)

and ``u_i = alpha_(i, rho_i)``, ``theta^' = Gamma tau_N`` (Abareghi (2015), eqs. (3-19), (3-23),
(3-28), (3-31), (3-38), (3-40); the ``sum_(r<s)`` terms are the tuning-function corrections that
let one estimate serve all steps).  With ``V = sum_s z_s^2 / 2 + (theta - theta^)^T Gamma^-1
(theta - theta^) / 2`` the closed loop satisfies the exact identity

    V' = -sum_s c_s z_s^2 + gamma^2 |w|^2 - sum_s |gamma_s w - psib_s z_s / (2 gamma_s)|^2,

where the Young split ``sum_s gamma_s^2 = gamma^2`` (eq. (3-5) applied at every step,
``z_s psib_s^T w <= gamma_s^2 |w|^2 + |psib_s|^2 z_s^2 / (4 gamma_s^2)``) distributes the
attenuation budget.  Since ``y_i = z_(i,1)``, ``c_(i,1) >= 1`` gives
``V' + |y|^2 - gamma^2 |w|^2 <= 0`` (eqs. (3-41)-(3-43)): from ``V(0) = 0`` (zero state,
``theta^(0) = theta``) the L2 gain from ``w`` to ``y`` is at most ``gamma``, and with ``w = 0``
``V' <= -sum c_s z_s^2`` drives ``z`` (hence ``x``) to zero.

The designer refuses systems that are not lower triangular, naming the offending term, and
systems whose virtual controls would depend on a state whose derivative contains an input.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np
import sympy as sp
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.simulation import AdaptiveIOSystem, JointIOSystem, joint_nlsys
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.analysis.validation import checked_scalar, checked_vector

_KERNELS = "adaptctl.mrac.disturbance_decoupling.kernels"

__all__ = ["LowerTriangularSystem", "BacksteppingDesign", "design_add_backstepping"]


def _as_symbols(values: Sequence[Any], what: str) -> list[sp.Symbol]:
    out = []
    for v in values:
        if not isinstance(v, sp.Symbol):
            raise ValueError(f"{what} must be sympy Symbols, got {v!r}")
        out.append(v)
    if len(set(out)) != len(out):
        raise ValueError(f"{what} must be distinct, got {out}")
    return out


@dataclass(frozen=True)
class LowerTriangularSystem:
    """A MIMO lower-triangular system with unknown parameters, Abareghi (2015), eq. (3-15).

    Parameters
    ----------
    states : list of list of sympy.Symbol
        ``states[i]`` is the chain of integrators ``x_i^1, ..., x_i^rho_i`` of subsystem ``i``.
    phi : list of list of sequences
        ``phi[i][j]`` is the length-``p`` regressor vector of step ``j`` of subsystem ``i`` (the
        unknown term is ``theta^T phi[i][j]``); sympy expressions in the states.
    psi : list of list of sequences
        ``psi[i][j]`` is the length-``q`` disturbance gain (the term is ``psi[i][j]^T w``).
    theta : sequence of sympy.Symbol
        The unknown parameters (names only; values are given when simulating).
    w : sequence of sympy.Symbol
        The disturbances.
    inputs : sequence of str, optional
        Control-input names (default ``u1, ..., um``).

    Attributes
    ----------
    states : list of list of sympy.Symbol
        The chains, validated.
    phi, psi : list of list of sympy.Matrix
        Regressors (``p x 1``) and disturbance gains (``q x 1``) per subsystem and step.
    theta, w : list of sympy.Symbol
        Parameter and disturbance symbols.
    inputs : list of str
        Control-input names.

    Raises
    ------
    ValueError
        On shape mismatches, expressions that depend on ``theta``, ``w`` or unknown symbols,
        and on a term that breaks the lower-triangular structure (the message names it).

    Examples
    --------
    >>> x, th, w = sp.symbols("x theta w")
    >>> sys = LowerTriangularSystem([[x]], [[[x**2]]], [[[1]]], [th], [w])
    >>> sys.relative_degrees, sys.n_params, sys.n_disturbances
    ([1], 1, 1)
    >>> LowerTriangularSystem([[x]], [[[th * x]]], [[[1]]], [th], [w])
    Traceback (most recent call last):
    ...
    ValueError: phi[0][0][0] = theta*x depends on the parameters or disturbances (theta)...
    """

    states: list[list[sp.Symbol]]
    phi: list[list[Sequence[Any]]]
    psi: list[list[Sequence[Any]]]
    theta: Sequence[sp.Symbol]
    w: Sequence[sp.Symbol]
    inputs: Sequence[str] | None = None
    _flat: list[sp.Symbol] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.states or any(len(chain) == 0 for chain in self.states):
            raise ValueError(f"states must be non-empty chains, got {self.states!r}")
        # frozen: the validated, converted fields are set once, here
        def set_field(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        set_field("states", [_as_symbols(chain, "states") for chain in self.states])
        set_field("_flat", [x for chain in self.states for x in chain])
        if len(set(self._flat)) != len(self._flat):
            raise ValueError(f"states must be distinct, got {self._flat}")
        set_field("theta", _as_symbols(self.theta, "theta"))
        set_field("w", _as_symbols(self.w, "w"))
        if not self.theta:
            raise ValueError("theta must hold at least one unknown parameter")
        m = len(self.states)
        inputs = [f"u{i + 1}" for i in range(m)] if self.inputs is None else self.inputs
        set_field("inputs", [str(u) for u in inputs])
        if len(self.inputs) != m:
            raise ValueError(f"inputs must have length {m}, got {len(self.inputs)}")
        taken = {str(v) for v in [*self._flat, *self.theta, *self.w]}
        clash = sorted(set(self.inputs) & taken)
        if clash or len(set(self.inputs)) != m:
            raise ValueError(f"input names must be distinct from each other and from the state, "
                             f"parameter and disturbance names, got {self.inputs}")
        set_field("phi", self._matrix_field(self.phi, "phi", len(self.theta)))
        set_field("psi", self._matrix_field(self.psi, "psi", len(self.w)))
        self._check_structure()

    def _matrix_field(self, value, name, length):
        if len(value) != len(self.states):
            raise ValueError(f"{name} must have one entry per subsystem ({len(self.states)}), "
                             f"got {len(value)}")
        out = []
        for i, (chain, rows) in enumerate(zip(self.states, value, strict=True)):
            if len(rows) != len(chain):
                raise ValueError(f"{name}[{i}] must have one entry per state of subsystem {i} "
                                 f"({len(chain)}), got {len(rows)}")
            conv = []
            for j, vec in enumerate(rows):
                vec = list(vec) if isinstance(vec, (list, tuple, sp.Matrix)) else [vec]
                if len(vec) != length:
                    raise ValueError(f"{name}[{i}][{j}] must have length {length}, got {len(vec)}")
                conv.append(sp.Matrix([sp.sympify(e) for e in vec]))
            out.append(conv)
        return out

    def _check_structure(self) -> None:
        forbidden = set(self.theta) | set(self.w)
        known = set(self._flat)
        for name, field_ in (("phi", self.phi), ("psi", self.psi)):
            for i, rows in enumerate(field_):
                for j, vec in enumerate(rows):
                    allowed = {x for chain in self.states for x in chain[: j + 1]}
                    for k, expr in enumerate(vec):
                        syms = expr.free_symbols
                        label = f"{name}[{i}][{j}][{k}] = {expr}"
                        if syms & forbidden:
                            bad = ", ".join(sorted(map(str, syms & forbidden)))
                            raise ValueError(f"{label} depends on the parameters or disturbances "
                                             f"({bad}); it must be a function of the states only")
                        if syms - known:
                            bad = ", ".join(sorted(map(str, syms - known)))
                            raise ValueError(f"{label} contains unknown symbols ({bad})")
                        if syms - allowed:
                            bad = ", ".join(sorted(map(str, syms - allowed)))
                            ok = ", ".join(sorted(map(str, allowed)))
                            raise ValueError(
                                f"{label} depends on {bad}: not lower triangular (step {j + 1} "
                                f"of subsystem {i + 1} may depend only on {ok})")

    @property
    def relative_degrees(self) -> list[int]:
        """``rho_i``: chain lengths."""
        return [len(chain) for chain in self.states]

    @property
    def n_params(self) -> int:
        """Number of unknown parameters ``p``."""
        return len(self.theta)

    @property
    def n_disturbances(self) -> int:
        """Number of disturbances ``q``."""
        return len(self.w)

    @property
    def state_symbols(self) -> list[sp.Symbol]:
        """All states, subsystem by subsystem."""
        return list(self._flat)

    def rhs(self, u: Sequence[Any] | None = None, theta: Sequence[Any] | None = None) -> sp.Matrix:
        """Symbolic right-hand side (states in :attr:`state_symbols` order)."""
        u = [sp.Symbol(name) for name in self.inputs] if u is None else list(u)
        th = sp.Matrix(self.theta if theta is None else list(theta))
        wv = sp.Matrix(self.w)
        out = []
        for i, chain in enumerate(self.states):
            for j in range(len(chain)):
                nxt = chain[j + 1] if j + 1 < len(chain) else u[i]
                out.append(nxt + (th.T * self.phi[i][j])[0] + (self.psi[i][j].T * wv)[0])
        return sp.Matrix(out)

    def plant(self, theta: ArrayLike, name: str = "plant") -> control.NonlinearIOSystem:
        """The system with parameter values ``theta`` as a ``NonlinearIOSystem``.

        Inputs: the control inputs, then the disturbances; outputs: all states (``y_i`` is the
        first state of chain ``i``).

        Examples
        --------
        >>> x, th, w = sp.symbols("x theta w")
        >>> p = LowerTriangularSystem([[x]], [[[x**2]]], [[[1]]], [th], [w]).plant([2.0])
        >>> float(p.dynamics(0.0, [1.0], [0.5, 0.25])[0])  # 2*1 + 0.5 + 0.25
        2.75
        """
        theta = checked_vector(np.atleast_1d(theta), "theta", self.n_params)
        usyms = [sp.Symbol(nm) for nm in self.inputs]
        rhs = self.rhs(usyms, list(map(sp.Float, theta)))
        f = sp.lambdify((self._flat, usyms + list(self.w)), list(rhs), modules="numpy", cse=True)
        n = len(self._flat)

        def updfcn(t, x, u, prm):
            return np.asarray(f(x, u), dtype=float).reshape(n)

        sys = control.nlsys(updfcn, lambda t, x, u, prm: x, name=name,
                            states=[str(s) for s in self._flat],
                            inputs=list(self.inputs) + [str(s) for s in self.w],
                            outputs=[str(s) for s in self._flat])
        return attach_kernel(sys, lazy_kernel(_KERNELS, "sympy_io_kernel", list(self._flat),
                                              usyms + list(self.w), list(rhs), list(self._flat)))


@dataclass(frozen=True)
class BacksteppingDesign:
    """Result of :func:`design_add_backstepping`.

    Attributes
    ----------
    system : LowerTriangularSystem
        The designed-for system.
    gamma : float
        Attenuation level.
    steps : list of (int, int)
        Design order: (subsystem, step) pairs, 0-based.
    gammas : ndarray
        Young split ``gamma_s`` per step (``sum gamma_s^2 = gamma^2``).
    c : ndarray
        Step gains ``c_s`` (design order).
    adaptation_gain : ndarray
        Diagonal of the adaptation gain ``Gamma``, shape (p,).
    theta_hat : list of sympy.Symbol
        Estimate symbols ``theta_hat[k]``.
    z : list of sympy.Expr
        Error coordinates (design order), in states and ``theta_hat``.
    psi_bar : list of sympy.Matrix
        Disturbance gains of ``z_s'`` (design order).
    control_laws : list of sympy.Expr
        ``u_i(x, theta_hat)``, one per subsystem.
    tuning : sympy.Matrix
        Final tuning function ``tau_N``; the update law is ``theta_hat' = Gamma tau_N``.
    V : sympy.Expr
        Storage function in the states, ``theta_hat`` and the true ``theta``.
    controller : JointIOSystem
        States ``theta_hat[k]``; inputs the plant states; outputs the control inputs.

    Examples
    --------
    >>> x, th, w = sp.symbols("x theta w")
    >>> d = design_add_backstepping(
    ...     LowerTriangularSystem([[x]], [[[x**2]]], [[[1]]], [th], [w]), gamma=0.5)
    >>> d.storage([1.0], [0.0], [1.0])          # x^2/2 + (theta - theta_hat)^2 / 2
    1.0
    >>> rate = d.storage_rate([1.0], [0.0], [1.0], [0.3])
    >>> bool(abs(rate - d.dissipation_identity([1.0], [0.0], [1.0], [0.3])) < 1e-12)
    True
    >>> loop = d.closed_loop([1.0])
    >>> loop.state_labels, loop.law is d
    (['x', 'theta_hat[0]'], True)
    """

    system: LowerTriangularSystem
    gamma: float
    steps: list[tuple[int, int]]
    gammas: np.ndarray
    c: np.ndarray
    adaptation_gain: np.ndarray
    theta_hat: list[sp.Symbol]
    z: list[sp.Expr]
    psi_bar: list[sp.Matrix]
    control_laws: list[sp.Expr]
    tuning: sp.Matrix
    V: sp.Expr
    controller: JointIOSystem
    # lambdified functions, built on first use (the dict is filled in, never reassigned)
    _num: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def _args(self):
        s = self.system
        return (s.state_symbols, self.theta_hat, list(s.theta), list(s.w))

    def _lambdified(self, key: str):
        if key not in self._num:
            s = self.system
            th_hat = sp.Matrix(self.theta_hat)
            update = sp.Matrix(self.adaptation_gain.tolist()).multiply_elementwise(self.tuning)
            f_x = s.rhs(self.control_laws)
            if key == "rhs":
                expr = list(f_x) + list(update)
            elif key == "V":
                expr = self.V
            elif key == "Vdot":
                grad_x = [sp.diff(self.V, x) for x in s.state_symbols]
                grad_t = [sp.diff(self.V, t) for t in th_hat]
                expr = (sum(g * f for g, f in zip(grad_x, f_x, strict=True))
                        + sum(g * f for g, f in zip(grad_t, update, strict=True)))
            elif key == "identity":
                wv = sp.Matrix(s.w)
                expr = self.gamma**2 * (wv.T * wv)[0]
                for cs, zs, gs, pb in zip(self.c, self.z, self.gammas, self.psi_bar,
                                          strict=True):
                    r = gs * wv - pb * zs / (2 * gs)
                    expr += -cs * zs**2 - (r.T * r)[0]
            else:  # pragma: no cover - internal keys only
                raise KeyError(key)
            self._num[key] = sp.lambdify(self._args(), expr, modules="numpy", cse=True)
        return self._num[key]

    def _call(self, key, x, theta_hat, theta, w):
        s = self.system
        x = checked_vector(np.atleast_1d(x), "x", len(s.state_symbols))
        theta_hat = checked_vector(np.atleast_1d(theta_hat), "theta_hat", s.n_params)
        theta = checked_vector(np.atleast_1d(theta), "theta", s.n_params)
        w = checked_vector(np.atleast_1d(w), "w", s.n_disturbances)
        return self._lambdified(key)(x, theta_hat, theta, w)

    def storage(self, x: ArrayLike, theta_hat: ArrayLike, theta: ArrayLike) -> float:
        """``V(x, theta_hat; theta)``."""
        return float(self._call("V", x, theta_hat, theta, np.zeros(self.system.n_disturbances)))

    def storage_rate(self, x: ArrayLike, theta_hat: ArrayLike, theta: ArrayLike,
                     w: ArrayLike) -> float:
        """Exact ``V'`` along the closed loop: ``grad V`` times the closed-loop vector field."""
        return float(self._call("Vdot", x, theta_hat, theta, w))

    def dissipation_identity(self, x: ArrayLike, theta_hat: ArrayLike, theta: ArrayLike,
                             w: ArrayLike) -> float:
        """Right side of the identity for ``V'`` (module docstring), from ``z`` and ``psi_bar``."""
        return float(self._call("identity", x, theta_hat, theta, w))

    def closed_loop(self, theta: ArrayLike, name: str = "add_loop") -> AdaptiveIOSystem:
        """Plant with parameters ``theta`` and the controller, as one system.

        States: plant states then ``theta_hat[k]``; inputs: the disturbances; outputs: the
        plant states, then the control inputs.  Same dynamics as ``control.interconnect`` of
        :meth:`LowerTriangularSystem.plant` and :attr:`controller`, in one lambdified function;
        the system's ``law`` is this design (storage function, dissipation identity).
        """
        s = self.system
        theta = checked_vector(np.atleast_1d(theta), "theta", s.n_params)
        rhs = self._lambdified("rhs")
        if "u" not in self._num:
            self._num["u"] = sp.lambdify(self._args(), self.control_laws, modules="numpy",
                                         cse=True)
        ufun = self._num["u"]
        n = len(s.state_symbols)

        def updfcn(t, x, w, prm):
            return np.asarray(rhs(x[:n], x[n:], theta, w), dtype=float).reshape(-1)

        def outfcn(t, x, w, prm):
            u = np.asarray(ufun(x[:n], x[n:], theta, w), dtype=float).reshape(-1)
            return np.concatenate([x[:n], u])

        names = [str(x) for x in s.state_symbols]
        sys = AdaptiveIOSystem(updfcn, outfcn, law=self, name=name,
                               states=names + [str(t) for t in self.theta_hat],
                               inputs=[str(v) for v in s.w], outputs=names + list(s.inputs))
        values = dict(zip(s.theta, map(sp.Float, theta), strict=True))
        update = sp.Matrix(self.adaptation_gain.tolist()).multiply_elementwise(self.tuning)
        f_x = [e.xreplace(values) for e in s.rhs(self.control_laws)]
        laws = [sp.sympify(e).xreplace(values) for e in self.control_laws]
        return attach_kernel(sys, lazy_kernel(
            _KERNELS, "sympy_io_kernel", list(s.state_symbols) + list(self.theta_hat),
            list(s.w), f_x + list(update), list(s.state_symbols) + laws))


def design_add_backstepping(
    system: LowerTriangularSystem,
    gamma: float,
    c: ArrayLike | Sequence[Sequence[float]] = 1.0,
    adaptation_gain: ArrayLike = 1.0,
    gamma_split: ArrayLike | None = None,
    name: str = "add_backstepping",
) -> BacksteppingDesign:
    """Adaptive almost-disturbance-decoupling backstepping controller (Abareghi (2015), Ch. 3).

    Parameters
    ----------
    system : LowerTriangularSystem
    gamma : float
        Attenuation level ``gamma > 0``: with ``c_(i,1) >= 1`` the L2 gain from ``w`` to ``y``
        is at most ``gamma``.
    c : float, or per-subsystem lists of per-step gains
        Positive step gains ``c_i^j`` (default 1).
    adaptation_gain : float or array_like, shape (p,)
        Positive diagonal adaptation gain ``Gamma``.
    gamma_split : array_like, optional
        Positive weights ``omega_s`` (one per step, design order) of the Young split
        ``gamma_s^2 = gamma^2 omega_s / sum omega`` (default equal).
    name : str
        Name of the controller system.

    Returns
    -------
    BacksteppingDesign
        Symbolic laws, storage function ``V`` and the controller block.

    Raises
    ------
    ValueError
        For ``gamma <= 0``, non-positive or wrongly sized gains, and a virtual control that
        would depend on a state whose derivative contains a control input.

    Examples
    --------
    Scalar system ``x' = theta x^2 + u + w`` (Abareghi (2015), eqs. (3-3)-(3-8)):

    >>> x, th, w = sp.symbols("x theta w")
    >>> sys = LowerTriangularSystem([[x]], [[[x**2]]], [[[1]]], [th], [w])
    >>> d = design_add_backstepping(sys, gamma=0.5, c=1.0, adaptation_gain=2.0)
    >>> sp.expand(d.control_laws[0])
    -theta_hat[0]*x**2 - 2.0*x
    >>> d.tuning
    Matrix([[x**3]])
    >>> d.controller.input_labels, d.controller.output_labels
    (['x'], ['u1'])
    """
    if not isinstance(system, LowerTriangularSystem):
        raise InvalidValueError(
            f"system must be a LowerTriangularSystem, got {type(system).__name__}")
    gamma = checked_scalar(gamma, "gamma", positive=True)
    rho = system.relative_degrees
    p = system.n_params
    adaptation_gain = checked_vector(adaptation_gain, "adaptation_gain", p, positive=True,
                                     broadcast=True)
    steps = sorted(((i, j) for i, r in enumerate(rho) for j in range(r)),
                   key=lambda s: (s[1] == rho[s[0]] - 1, s[1], s[0]))
    n_steps = len(steps)
    if not isinstance(c, Sequence | np.ndarray) or isinstance(c, str | bytes) or (
            isinstance(c, np.ndarray) and c.ndim == 0):
        gains = {s: checked_scalar(c, "c", positive=True) for s in steps}
    else:
        if len(c) != len(rho) or any(
                not isinstance(ci, Sequence | np.ndarray) or isinstance(ci, str | bytes)
                or len(ci) != r for ci, r in zip(c, rho, strict=True)):
            raise ShapeError(
                f"c must be a scalar or per-subsystem lists of lengths {rho}, got {c!r}")
        gains = {(i, j): checked_scalar(c[i][j], f"c[{i}][{j}]", positive=True)
                 for i, j in steps}
    low = [(i, v) for (i, j), v in gains.items() if j == 0 and v < 1.0]
    if low:
        cmin = min(v for _, v in low)
        warnings.warn(f"first-step gains below 1 ({low}): the L2-gain bound from w to y is "
                      f"gamma / sqrt({cmin}) instead of gamma", stacklevel=2)
    weights = (np.ones(n_steps) if gamma_split is None
               else checked_vector(gamma_split, "gamma_split", n_steps, positive=True,
                                   broadcast=True))
    gammas = gamma * np.sqrt(weights / weights.sum())

    states = system.states
    flat = system.state_symbols
    final = {chain[-1] for chain in states}
    theta_hat = [sp.Symbol(label) for label in vector_names("theta_hat", p)]
    th_hat = sp.Matrix(theta_hat)
    G = sp.diag(*[sp.Float(g) for g in adaptation_gain])
    phi = {x: system.phi[i][j] for i, chain in enumerate(states) for j, x in enumerate(chain)}
    psi = {x: system.psi[i][j] for i, chain in enumerate(states) for j, x in enumerate(chain)}
    nxt = {chain[j]: chain[j + 1] for chain in states for j in range(len(chain) - 1)}

    alpha: dict[tuple[int, int], sp.Expr] = {}
    z: dict[tuple[int, int], sp.Expr] = {}
    dalpha_dth: dict[tuple[int, int], sp.Matrix] = {}  # d alpha_prev(s) / d theta_hat (1 x p)
    tau = sp.zeros(p, 1)
    done: list[tuple[int, int]] = []
    zs, psibs, ws = [], [], []
    for k, (i, j) in enumerate(steps):
        x = states[i][j]
        prev = alpha.get((i, j - 1), sp.Integer(0))
        deps = prev.free_symbols & set(flat)
        bad = sorted(map(str, deps & final))
        if bad:
            raise ValueError(
                f"the virtual control alpha of subsystem {i + 1}, step {j} depends on "
                f"{', '.join(bad)}, whose derivative contains a control input: the coupling "
                "between subsystems of different lengths is not lower triangular")
        grads = {v: sp.diff(prev, v) for v in deps}
        w_s = phi[x] - sum((g * phi[v] for v, g in grads.items()), sp.zeros(p, 1))
        psib = psi[x] - sum((g * psi[v] for v, g in grads.items()),
                            sp.zeros(system.n_disturbances, 1))
        known = sum((g * nxt[v] for v, g in grads.items()), sp.Integer(0))
        d_th = sp.Matrix([[sp.diff(prev, t) for t in theta_hat]])
        z_s = x - prev
        tau = tau + w_s * z_s
        a = (-gains[(i, j)] * z_s - (th_hat.T * w_s)[0] + known + (d_th * G * tau)[0]
             - (psib.T * psib)[0] * z_s / (4 * gammas[k] ** 2))
        if j > 0:
            a -= z[(i, j - 1)]
        for r in done:
            if r[1] > 0:
                a += z[r] * (dalpha_dth[r] * G * w_s)[0]
        alpha[(i, j)] = a
        z[(i, j)] = z_s
        dalpha_dth[(i, j)] = d_th
        done.append((i, j))
        zs.append(z_s)
        psibs.append(psib)
        ws.append(w_s)

    controls = [alpha[(i, r - 1)] for i, r in enumerate(rho)]
    th = sp.Matrix(system.theta)
    err = th - th_hat
    V = sum((zz**2 for zz in zs), sp.Integer(0)) / 2
    V += sum(err[k] ** 2 / (2 * sp.Float(adaptation_gain[k])) for k in range(p))
    update = [sp.Float(adaptation_gain[k]) * tau[k] for k in range(p)]
    u_fun = sp.lambdify((flat, theta_hat), controls, modules="numpy", cse=True)
    upd_fun = sp.lambdify((flat, theta_hat), update, modules="numpy", cse=True)
    n = len(flat)

    def law(t, xhat, u, prm):
        return (np.asarray(upd_fun(u[:n], xhat), dtype=float).reshape(p),
                np.asarray(u_fun(u[:n], xhat), dtype=float).reshape(len(rho)))

    ctrl = joint_nlsys(law, name=name, states=[str(t) for t in theta_hat],
                       inputs=[str(v) for v in flat], outputs=list(system.inputs))
    attach_kernel(ctrl, lazy_kernel(_KERNELS, "sympy_io_kernel", list(theta_hat), list(flat),
                                    update, controls))
    return BacksteppingDesign(
        system=system, gamma=gamma, steps=steps, gammas=gammas,
        c=np.array([gains[s] for s in steps]), adaptation_gain=adaptation_gain,
        theta_hat=theta_hat, z=zs, psi_bar=psibs, control_laws=controls, tuning=tau, V=V,
        controller=ctrl,
    )
