"""Regularization of a semi-explicit DAE: hidden constraints and a full-row-rank constraint.

Abareghi (2015), Section 2.2.2, Algorithm 2.  The unknowns of the algebraic equation are
``xi = (u, z)`` (inputs are to be designed by feedback), with coefficient ``E = [G, H]``.

* Step 0: choose a maximal set ``I`` of generically independent rows of ``E``; every other row
  ``j`` is ``E_j = c_j(x) E_I`` and gives the hidden constraint ``lam = F_j - c_j F_I = 0``
  (eqs. (2-11)-(2-18)).  Its ``theta``/``w`` coefficient ``Phi_j - c_j Phi_I`` (resp. ``Psi``)
  must vanish (Assumption 1).
* Step k: for every pending hidden constraint run Algorithm 1 under the current algebraic
  equation; the functions ``lam_0 .. lam_(rho-1)`` are hidden constraints (they must stay free of
  ``theta`` and ``w``: their derivatives ``phi_k, psi_k`` must vanish, eqs. (2-19)-(2-20)) and the
  last derivative, which involves ``(u, z)`` outside the row space of ``E``, is appended to the
  algebraic equation (eqs. (2-21)-(2-24)).  Each append raises the rank of ``E`` by one, so the
  procedure ends with a full-row-rank algebraic equation (eq. (2-39)).

The thesis treats the hidden constraints of one step as a vector; here they are processed one
at a time, each under the algebraic equation augmented by the rows already appended, which gives
the same set of equations (a row that depends on an appended row is eliminated by Algorithm 1
instead of being appended).  The algebraic equation of the result may contain ``theta`` and
``w`` terms (they come from the last derivative of a hidden constraint); hidden constraints may
not.  The consistent initial states are the zeros of all hidden constraints (eq. (2-40)).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property
from math import comb

import control
import numpy as np
import scipy.integrate
import sympy as sp

from adaptctl.analysis.dae.characteristic import (
    CharacteristicNumber,
    InfiniteCharacteristicNumber,
    characteristic_number,
)
from adaptctl.analysis.dae.index import differential_index
from adaptctl.analysis.dae.linalg import Sampler, format_point, lambdify_matrix
from adaptctl.analysis.dae.model import SemiExplicitDAE, check_dae
from adaptctl.analysis.dae.numeric import NumericDAE, gauss_newton_project, parameter_vector
from adaptctl.analysis.dae.points import as_point, sampler_for
from adaptctl.analysis.errors import DAEAssumptionError, RankDropError, SimulationDivergedError
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.analysis.validation import checked_array

__all__ = ["Regularization", "HiddenChain", "ReducedSimulation", "regularize"]


@dataclass
class HiddenChain:
    """One hidden constraint and its Algorithm-1 chain.

    Attributes
    ----------
    label : str
        Where the hidden constraint comes from (e.g. ``"constraint[1]"``).
    chain : CharacteristicNumber
        Algorithm 1 applied to it; ``chain.functions`` are hidden constraints.
    row : int
        Index of the appended row in the regular algebraic equation.
    """

    label: str
    chain: CharacteristicNumber
    row: int


@dataclass
class ReducedSimulation:
    """Trajectory of the index-reduced model.

    Attributes
    ----------
    t, states, outputs, algebraic : ndarray
        Times, ``x`` (n, nt), ``y`` (ny, nt), ``z`` (nz, nt).
    hidden : ndarray
        Hidden-constraint residuals along the trajectory (nh, nt).
    """

    t: np.ndarray
    states: np.ndarray
    outputs: np.ndarray
    algebraic: np.ndarray
    hidden: np.ndarray

    @property
    def max_drift(self) -> float:
        """Largest absolute hidden-constraint residual along the trajectory."""
        return float(np.abs(self.hidden).max()) if self.hidden.size else 0.0


def _combine(dae: SemiExplicitDAE, F, E, Phi, Psi) -> list:
    xi = sp.Matrix(dae.u + dae.z)
    rows = []
    for i in range(F.shape[0]):
        e = F[i]
        if xi.shape[0]:
            e += (E[i, :] * xi)[0]
        if dae.theta:
            e += (Phi[i, :] * sp.Matrix(dae.theta))[0]
        if dae.w:
            e += (Psi[i, :] * sp.Matrix(dae.w))[0]
        rows.append(e)
    return rows


def _nonzero_where(sampler: Sampler, mat: sp.Matrix) -> str:
    """Describe a point where ``mat`` is nonzero (the operating point if it is one)."""
    if sampler.point is not None:
        val = sampler.at_point(mat)
        if np.abs(val).max() > 1e-12:
            return f"at the point {format_point(sampler.point)} (value {val.ravel()})"
    for vals, arr in zip(sampler.values, sampler.evaluate(mat), strict=True):
        if np.abs(arr).max() > 1e-12:
            pt = dict(zip(sampler.symbols, vals, strict=True))
            return f"e.g. at {format_point(pt)} (value {arr.ravel()})"
    return "generically"


def _check_free(sampler: Sampler, coeff: sp.Matrix, what: str, label: str, expr) -> None:
    if coeff.shape[1] and not sampler.is_zero(coeff, f"{what} coefficient of {label}"):
        raise DAEAssumptionError(
            f"hidden constraint {label}: 0 = {expr} has a nonzero {what} coefficient "
            f"{list(coeff)} {_nonzero_where(sampler, coeff)}; Assumption 1 (hidden "
            f"constraints free of the unknown parameters and disturbances) fails")


class Regularization:
    """Result of :func:`regularize` (Abareghi (2015), Algorithm 2).

    Attributes
    ----------
    dae : SemiExplicitDAE
        The original system.
    regular : SemiExplicitDAE
        The equivalent DAE whose algebraic equation has full row rank in ``(u, z)``
        (eqs. (2-38)-(2-39)).
    index : int or None
        Differential index of the original DAE (:func:`differential_index`), ``None`` when it
        is not defined with the inputs given as functions of time (the algebraic variables
        are then determined only through a feedback, if at all).
    hidden_constraints : sympy.Matrix
        All hidden constraints ``lam(x) = 0`` (column), the consistent-initialisation manifold
        (eq. (2-40)).
    hidden_labels : list of str
        Provenance of each hidden constraint (``"d^k/dt^k constraint[j]"``).
    chains : list of HiddenChain
        Algorithm-1 chains with the rows they appended.
    constraint_labels : list of str
        Provenance of each row of ``regular.constraint``.
    """

    def __init__(self, dae, regular, index, chains, kept, sampler):
        self.dae = dae
        self.regular = regular
        self.index = index
        self.chains = chains
        self._sampler = sampler
        self.point = sampler.point
        hidden, labels = [], []
        for ch in chains:
            for k, fn in enumerate(ch.chain.functions):
                hidden.append(fn)
                labels.append(ch.label if k == 0 else f"d^{k}/dt^{k} {ch.label}")
        self.hidden_constraints = sp.Matrix(len(hidden), 1, hidden)
        self.hidden_labels = labels
        self.constraint_labels = [f"constraint[{i}]" for i in kept] + [
            f"d/dt hidden {ch.label} (order {ch.chain.number})" for ch in chains]

    def __repr__(self) -> str:
        return (f"Regularization(index={self.index}, hidden={len(self.hidden_labels)}, "
                f"rows={self.regular.m})")

    # ---------------------------------------------------------------- numeric forms
    @cached_property
    def numeric(self) -> NumericDAE:
        """Lambdified coefficients of the regular DAE."""
        return NumericDAE(self.regular)

    @cached_property
    def _hidden_funcs(self):
        X = [list(self.dae.x)]
        mu = self.hidden_constraints
        return (lambdify_matrix(mu, X),
                lambdify_matrix(mu.jacobian(sp.Matrix(self.dae.x)), X))

    def hidden_residual(self, x) -> np.ndarray:
        """Values of the hidden constraints at ``x`` (``n`` finite real numbers)."""
        x = checked_array(x, "x", shape=(self.dae.n,))
        return self._hidden_funcs[0](x).ravel()

    def consistency_residual(self, x0, u0=None, z0=None, theta=None, w0=None) -> np.ndarray:
        """Residuals of the consistency conditions at an initial condition.

        The hidden constraints at ``x0`` and, if ``z0`` is given, the regular algebraic
        equation at ``(x0, u0, z0, theta, w0)``.
        """
        x0 = np.asarray(x0, dtype=float).ravel()
        if x0.size != self.dae.n:
            raise ValueError(f"x0 has {x0.size} entries, the DAE has {self.dae.n} states")
        res = self.hidden_residual(x0)
        if z0 is not None:
            num = self.numeric
            th = parameter_vector(self.dae, theta) if self.dae.theta else np.zeros(0)
            res = np.concatenate([res, num.residual(
                x0, np.zeros(num.nu) if u0 is None else u0, z0, th,
                np.zeros(num.nw) if w0 is None else w0)])
        return res

    def is_consistent(self, x0, tol: float = 1e-8, **kwargs) -> bool:
        """True if all consistency residuals at ``x0`` are below ``tol``."""
        r = self.consistency_residual(x0, **kwargs)
        return bool(r.size == 0 or np.abs(r).max() <= tol)

    def consistent_state(self, x_guess, fixed=None, tol: float = 1e-12) -> np.ndarray:
        """Project ``x_guess`` onto the hidden-constraint manifold.

        Parameters
        ----------
        x_guess : array_like
            Initial guess of ``x``.
        fixed : sequence of int or str, optional
            States kept at their guessed values (by index or name).

        Examples
        --------
        >>> from adaptctl.analysis.dae import cartesian_pendulum, regularize
        >>> reg = regularize(cartesian_pendulum())
        >>> x = reg.consistent_state([0.6, -0.9, 1.0, 0.0], fixed=["px", "vx"])
        >>> np.round(x, 6).tolist()
        [0.6, -0.8, 1.0, 0.75]
        """
        x_guess = checked_array(x_guess, "x_guess", shape=(self.dae.n,))
        free = None
        if fixed:
            names = self.dae.state_names
            fix = {names.index(f) if isinstance(f, str) else int(f) for f in fixed}
            free = [i for i in range(self.dae.n) if i not in fix]
        fun, jac = self._hidden_funcs
        return gauss_newton_project(lambda x: fun(x).ravel(), jac, x_guess, free=free, tol=tol)

    def algebraic_values(self, x, u=None, theta=None, w=None) -> np.ndarray:
        """``z`` solved from the regular algebraic equation (needs ``H`` nonsingular)."""
        num = self.numeric
        th = parameter_vector(self.dae, theta) if self.dae.theta else np.zeros(0)
        return num.solve_z(x, np.zeros(num.nu) if u is None else u, th,
                           np.zeros(num.nw) if w is None else w)

    def stabilized_F(self, alpha: float) -> sp.Matrix:
        """Drift of the algebraic equation with Baumgarte terms ``sum_k a_k lam_k``.

        Each appended row ``d/dt lam_(rho-1) = 0`` becomes ``lam^(rho) + sum_k a_k lam^(k) = 0``
        with ``s^rho + sum_k a_k s^k = (s + alpha)^rho``, so hidden-constraint errors decay like
        ``exp(-alpha t)`` instead of drifting.

        Examples
        --------
        >>> from adaptctl.analysis.dae import cartesian_pendulum, regularize
        >>> reg = regularize(cartesian_pendulum(actuated=False, damping=False,
        ...                                     disturbance=False))
        >>> sp.expand(reg.stabilized_F(1.0)[0] - reg.regular.F[0])  # (s + 1)^2 = s^2 + 2 s + 1
        1.0*px**2 + 4.0*px*vx + 1.0*py**2 + 4.0*py*vy - 1.0
        """
        alpha = float(alpha)
        if not alpha > 0:
            raise ValueError(f"Baumgarte rate alpha must be positive; got {alpha}")
        F = sp.Matrix(self.regular.F)
        for ch in self.chains:
            rho = ch.chain.number
            extra = sum(comb(rho, k) * alpha ** (rho - k) * fn
                        for k, fn in enumerate(ch.chain.functions))
            F[ch.row] = F[ch.row] + extra
        return F

    def _rhs_factory(self, stabilization, alpha):
        if stabilization is None:
            num = self.numeric
        elif stabilization == "baumgarte":
            num = NumericDAE(self.regular, F=self.stabilized_F(alpha))
        else:
            raise ValueError(
                f"stabilization must be None or 'baumgarte' (projection is an option of "
                f"simulate); got {stabilization!r}")
        return num

    def to_iosystem(self, theta=None, stabilization: str | None = None, alpha: float = 10.0,
                    name: str | None = None, include_algebraic: bool = False,
                    include_states: bool = False) -> control.NonlinearIOSystem:
        """Index-reduced model as a :class:`control.NonlinearIOSystem`.

        ``z`` is solved from the regular algebraic equation at every instant and ``x`` follows
        the ODE.  States ``x`` (named after the symbols), inputs ``u`` then ``w``, outputs ``y``
        (then ``z`` if ``include_algebraic``, then the states ``x`` if ``include_states``, named
        after them; an output that bears a state's name must be that state and is not repeated);
        ``theta`` values are parameters (keyed by name, defaults from ``theta``).

        Parameters
        ----------
        theta : array_like or mapping, optional
            Default parameter values (required if the DAE has parameters).
        stabilization : {None, 'baumgarte'}
            Baumgarte stabilisation of the hidden constraints with rate ``alpha``.

        Examples
        --------
        >>> from adaptctl.analysis.dae import cartesian_pendulum, regularize
        >>> reg = regularize(cartesian_pendulum())
        >>> sys = reg.to_iosystem(theta=[0.0], stabilization="baumgarte", alpha=5.0)
        >>> sys.input_labels, sys.output_labels, sys.nstates
        (['u', 'w'], ['px'], 4)
        >>> resp = control.input_output_response(sys, [0.0, 0.5], 0.0, [0.6, -0.8, 0.0, 0.0],
        ...                                      solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-11})
        >>> bool(abs(reg.hidden_residual(resp.states[:, -1])).max() < 1e-8)
        True
        """
        dae = self.dae
        num = self._rhs_factory(stabilization, alpha)
        outputs = list(dae.output_names) + ([str(s) for s in dae.z] if include_algebraic else [])
        extra_states: list[int] = []
        if include_states:
            for k, s in enumerate(dae.x):
                if str(s) not in outputs:
                    extra_states.append(k)
                elif str(s) not in dae.output_names or sp.simplify(
                        dae.h[list(dae.output_names).index(str(s))] - s) != 0:
                    raise ValueError(
                        f"include_states: the output {str(s)!r} is not the state {s}; rename "
                        "the output (output_names) to expose the states")
            outputs += [str(dae.x[k]) for k in extra_states]
        defaults = dict(zip(dae.parameter_names, parameter_vector(dae, theta), strict=True)) \
            if dae.theta else {}
        nu, nw = num.nu, num.nw

        pnames = dae.parameter_names

        def split(u, params):
            u = np.asarray(u, dtype=float).ravel()
            merged = {**defaults, **(params or {})}
            th = np.array([float(merged[nm]) for nm in pnames])
            return u[:nu], u[nu:nu + nw], th

        def updfcn(t, x, u, params):
            uu, ww, th = split(u, params)
            return num.xdot_solved(x, uu, th, ww)

        if include_algebraic:
            def outfcn(t, x, u, params):
                uu, ww, th = split(u, params)
                y = np.concatenate([num.output(x), num.solve_z(x, uu, th, ww)])
                return np.concatenate([y, np.asarray(x, dtype=float)[extra_states]])
        else:
            # the output does not read u: the compiled simulation then needs no loop solve
            def outfcn(t, x, u, params):
                return np.concatenate([num.output(x), np.asarray(x, dtype=float)[extra_states]])

        sys = control.nlsys(updfcn, outfcn, name=name or f"{dae.name}_reduced",
                            states=list(dae.state_names),
                            inputs=list(dae.input_names) + list(dae.disturbance_names),
                            outputs=outputs, params=defaults)
        if include_algebraic:
            return sys
        theta_vec = np.array([float(defaults[nm]) for nm in pnames])
        return attach_kernel(sys, lazy_kernel("adaptctl.analysis.dae.kernels",
                                              "reduced_kernel", num,
                                              extra_states, theta_vec))

    def simulate(self, timepts, x0, inputs: Callable | np.ndarray | None = None, theta=None,
                 stabilization: str | None = None, alpha: float = 10.0,
                 projection: bool = False, rtol: float = 1e-10, atol: float = 1e-12
                 ) -> ReducedSimulation:
        """Simulate the index-reduced model and measure the hidden-constraint drift.

        Parameters
        ----------
        timepts : array_like
            Output times (increasing).
        x0 : array_like
            Initial state (should be consistent, see :meth:`consistent_state`).
        inputs : callable or array, optional
            ``inputs(t) -> [u, w]`` or an array (nu + nw, len(timepts)) interpolated linearly.
        stabilization : {None, 'baumgarte'}
            Baumgarte stabilisation with rate ``alpha``.
        projection : bool
            Project the state onto the hidden-constraint manifold at every output time.

        Examples
        --------
        >>> from adaptctl.analysis.dae import cartesian_pendulum, regularize
        >>> reg = regularize(cartesian_pendulum())
        >>> sim = reg.simulate(np.linspace(0.0, 1.0, 11), [0.6, -0.8, 0.0, 0.0], theta=[0.1])
        >>> sim.states.shape, bool(sim.max_drift < 1e-8)
        ((4, 11), True)
        """
        dae = self.dae
        t = np.asarray(timepts, dtype=float).ravel()
        num = self._rhs_factory(stabilization, alpha)
        th = parameter_vector(dae, theta) if dae.theta else np.zeros(0)
        nu, nw = num.nu, num.nw
        if inputs is None:
            def ufun(tt):
                return np.zeros(nu + nw)
        elif callable(inputs):
            def ufun(tt):
                return np.asarray(inputs(tt), dtype=float).ravel()
        else:
            arr = np.asarray(inputs, dtype=float).reshape(nu + nw, t.size)

            def ufun(tt):
                return np.array([np.interp(tt, t, row) for row in arr])

        def rhs(tt, x):
            uw = ufun(tt)
            z = num.solve_z(x, uw[:nu], th, uw[nu:])
            return num.xdot(x, uw[:nu], z, th, uw[nu:])

        x = np.array(x0, dtype=float).ravel()
        states = [x.copy()]
        for t0, t1 in zip(t[:-1], t[1:], strict=True):
            sol = scipy.integrate.solve_ivp(rhs, (t0, t1), x, rtol=rtol, atol=atol,
                                            method="DOP853")
            if not sol.success:
                raise SimulationDivergedError(
                    f"integration failed at t = {sol.t[-1]}: {sol.message}")
            x = sol.y[:, -1]
            if projection:
                x = self.consistent_state(x)
            states.append(x.copy())
        X = np.array(states).T
        Y = np.array([num.output(xx) for xx in X.T]).T.reshape(-1, t.size)
        Z = np.array([num.solve_z(xx, ufun(tt)[:nu], th, ufun(tt)[nu:])
                      for tt, xx in zip(t, X.T, strict=True)]).T.reshape(-1, t.size)
        hidden = np.array([self._hidden_funcs[0](xx).ravel() for xx in X.T]).T.reshape(-1, t.size)
        return ReducedSimulation(t, X, Y, Z, hidden)


def regularize(dae: SemiExplicitDAE, point: Mapping | None = None) -> Regularization:
    """Regularize ``dae``: hidden constraints and a full-row-rank algebraic equation.

    Abareghi (2015), Algorithm 2 (Section 2.2.2).

    Parameters
    ----------
    dae : SemiExplicitDAE
        The system.
    point : mapping or array, optional
        Operating point (values of ``x``) at which every rank decision is re-checked.

    Returns
    -------
    Regularization

    Raises
    ------
    DAEAssumptionError
        If a hidden constraint depends on ``theta`` or ``w`` (Assumption 1), naming the
        constraint and a point where the dependence shows.
    RankDropError
        If a rank decision fails at ``point`` or the hidden constraints are dependent.

    Examples
    --------
    >>> import sympy as sp
    >>> px, py, vx, vy, lam = sp.symbols("px py vx vy lam")
    >>> dae = SemiExplicitDAE([px, py, vx, vy], [lam], [vx, vy, -lam*px, -lam*py - 9.81],
    ...                       [px**2 + py**2 - 1])
    >>> reg = regularize(dae)
    >>> reg.index, list(reg.hidden_constraints)
    (3, [px**2 + py**2 - 1, 2*px*vx + 2*py*vy])
    >>> reg.regular.H
    Matrix([[-2*px**2 - 2*py**2]])
    >>> reg.is_consistent([0.0, -1.0, 0.3, 0.0])
    True
    """
    check_dae(dae)
    pt = as_point(dae, point)
    sampler = sampler_for(dae, pt)
    try:
        index = differential_index(dae, point=pt)
    except RankDropError:
        raise
    except ValueError:
        index = None  # not defined with u(t) given; feedback may still regularize the DAE
    E = dae.E
    ncol = E.shape[1]
    indep = sampler.independent_rows(E, "[G, H]") if dae.m else []
    if indep:
        sampler.check_rank_at_point(E.extract(indep, list(range(ncol))), len(indep),
                                    "[G, H] of the independent algebraic-equation rows")
    EI = E.extract(indep, list(range(ncol))) if indep else sp.zeros(0, ncol)

    def sub(mat, rows):
        return mat.extract(rows, list(range(mat.shape[1]))) if rows else sp.zeros(
            0, mat.shape[1])

    FI, PhiI, PsiI = sub(dae.F, indep), sub(dae.Phi, indep), sub(dae.Psi, indep)
    pending = []
    for j in range(dae.m):
        if j in indep:
            continue
        c = sampler.row_combination(E[j, :], EI, f"constraint[{j}]")
        if c is None:
            raise RankDropError(f"constraint[{j}] is not in the span of the independent rows")
        lam = dae.F[j] - ((c * FI)[0] if FI.shape[0] else 0)
        label = f"constraint[{j}]" if c.is_zero_matrix else f"constraint[{j}] - c(x) rows{indep}"
        _check_free(sampler, dae.Phi[j, :] - c * PhiI if PhiI.shape[0] else dae.Phi[j, :],
                    "theta", label, lam)
        _check_free(sampler, dae.Psi[j, :] - c * PsiI if PsiI.shape[0] else dae.Psi[j, :],
                    "w", label, lam)
        if sampler.is_zero(sp.Matrix([lam]), f"hidden constraint {label}"):
            continue
        pending.append((lam, label))
    rows = _combine(dae, FI, EI, PhiI, PsiI)

    def make(rows_):
        return SemiExplicitDAE(dae.x, dae.z, dae.xdot, rows_, u=dae.u, y=dae.h,
                               theta=dae.theta, w=dae.w, name=dae.name,
                               output_names=dae.output_names, domain=dae.domain)

    current = make(rows)
    chains: list[HiddenChain] = []
    for lam, label in pending:
        try:
            cn = characteristic_number(current, lam, rows=list(range(current.m)),
                                       sampler=sampler, label=f"hidden constraint {label}")
        except InfiniteCharacteristicNumber as err:
            raise DAEAssumptionError(
                f"hidden constraint {label}: 0 = {lam} never brings in (u, z) beyond the "
                f"algebraic equation built so far (its derivatives are eliminated by it), so "
                f"it adds no equation for the unknowns; the DAE is not regularizable by "
                f"Algorithm 2 ({err})") from err
        for k in range(cn.number - 1):
            what = f"d^{k + 1}/dt^{k + 1} of {label}"
            _check_free(sampler, cn.theta_coeffs[k], "theta", what, cn.functions[k + 1])
            _check_free(sampler, cn.w_coeffs[k], "w", what, cn.functions[k + 1])
        rows = rows + [cn.last_equation(current)]
        current = make(rows)
        chains.append(HiddenChain(label, cn, len(rows) - 1))
    result = Regularization(dae, current, index, chains, indep, sampler)
    mu = result.hidden_constraints
    if mu.shape[0]:
        J = mu.jacobian(sp.Matrix(dae.x))
        r = sampler.rank(J, "Jacobian of the hidden constraints")
        if r < mu.shape[0]:
            raise RankDropError(
                f"the {mu.shape[0]} hidden constraints {result.hidden_labels} are dependent "
                f"(Jacobian rank {r})")
        sampler.check_rank_at_point(J, mu.shape[0], "Jacobian of the hidden constraints")
    return result
