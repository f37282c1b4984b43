r"""From a semi-explicit DAE to an adaptive ADD controller: Abareghi (2015), Chapters 2 and 3.

:func:`design_add` connects the structure algorithms of :mod:`adaptctl.analysis.dae` with the
tuning-function backstepping designer of :mod:`~adaptctl.mrac.disturbance_decoupling.backstepping`:

1. **Index** (Section 2.1.2): the differential index of the DAE must be defined
   (:func:`adaptctl.analysis.dae.differential_index`).
2. **Regularization** (Algorithm 2): hidden constraints ``mu(x) = 0`` and a full-row-rank
   algebraic equation (:func:`adaptctl.analysis.dae.regularize`); the hidden constraints must be
   free of ``theta`` and ``w`` (Assumption 1).
3. **Standardization** (Algorithm 3): output coordinates ``zeta_i^j = h_i^(j-1)``,
   complementary coordinates ``eta``, the regular feedback ``u = alpha(x) + beta(x) v`` and the
   lower-triangular form (eq. (2-46))::

       zeta_i^j' = zeta_i^(j+1) + theta^T phi_i^j + psi_i^j^T w,   zeta_i^(rho_i)' = v_i + ...

   The entries ``phi_i^j, psi_i^j`` come out of Algorithm 3 as functions of the original state
   ``x``.  Here they are rewritten in the new coordinates: the map ``x -> (zeta, eta, mu)`` is
   inverted in closed form on the consistent manifold ``mu = 0`` (``sympy.solve``, the branch
   through the operating point), the entries are composed with the inverse and checked
   numerically against their values in ``x`` at consistent states near the point.  They must
   not depend on ``eta`` (:meth:`adaptctl.analysis.dae.Standardization.check_triangular`).
4. **Backstepping** (eq. (3-15) and the recursion (3-19)-(3-40)): the tracking errors
   ``e_i = zeta_i^1 - r_i`` for constant references ``r_i`` replace ``zeta_i^1``; the system in
   ``(e, zeta_i^2, ...)`` keeps the lower-triangular form (``r`` is a constant that enters the
   entries through ``zeta_i^1 = e_i + r_i``), and
   :func:`~adaptctl.mrac.disturbance_decoupling.design_add_backstepping` designs ``v`` and the
   update law ``theta_hat' = Gamma tau_N`` for it.

The controller measures the DAE's differential variables ``x`` and the references ``r``,
computes ``zeta(x)``, the law ``v`` and the regular feedback ``u = alpha(x) + beta(x) v``.  With
``V`` the storage function of the backstepping design (in ``e``, ``zeta`` and the estimation
error) the closed loop satisfies ``V' <= -sum_s c_s z_s^2 + gamma^2 |w|^2``; since ``e_i =
z_(i,1)`` and ``c_(i,1) >= 1``, ``V' + |y - r|^2 <= gamma^2 |w|^2`` (eqs. (3-41)-(3-43)): the L2
gain from ``w`` to ``y - r`` is at most ``gamma`` from zero storage, and with ``w = 0`` the outputs
converge to the references.  The complementary coordinates ``eta`` follow the zero dynamics,
whose stability the design does not change (check them for the DAE at hand).
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np
import sympy as sp
from numpy.typing import ArrayLike

from adaptctl.analysis.dae import (
    Regularization,
    SemiExplicitDAE,
    Standardization,
    differential_index,
    regularize,
    standardize,
)
from adaptctl.analysis.dae.linalg import lambdify_matrix
from adaptctl.analysis.dae.numeric import coupled_solve
from adaptctl.analysis.errors import (
    AdaptctlError,
    DAEAssumptionError,
    IndexUndefinedError,
    InvalidValueError,
    NotStandardizableError,
)
from adaptctl.analysis.simulation import AdaptiveIOSystem, joint_nlsys
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.analysis.validation import checked_vector
from adaptctl.mrac.disturbance_decoupling.backstepping import (
    BacksteppingDesign,
    LowerTriangularSystem,
    design_add_backstepping,
)

__all__ = ["ADDDesign", "design_add"]

_SIMPLIFY_OPS = 400
_CHECK_RTOL = 1e-7


@dataclass(frozen=True)
class _ReferenceShifted(LowerTriangularSystem):
    """The standardized system in the tracking errors ``e_i = zeta_i^1 - r_i``.

    Its entries contain the constant references ``r_i``; the structure was checked on the
    unshifted system (:attr:`ADDDesign.standardized`), and the shift ``zeta_i^1 = e_i + r_i``
    maps a level-1 coordinate to a level-1 coordinate, so it is not checked again.
    """

    def _check_structure(self) -> None:
        return None


@dataclass(frozen=True)
class ADDDesign:
    """Result of :func:`design_add`: the pipeline's intermediate results and the controller.

    Attributes
    ----------
    dae : SemiExplicitDAE
        The designed-for DAE.
    index : int
        Its differential index.
    regularization : Regularization
        Algorithm 2 result (hidden constraints, regular algebraic equation).
    standardization : Standardization
        Algorithm 3 result (coordinates, regular feedback).
    standardized : LowerTriangularSystem
        The lower-triangular system (eq. (2-46)) in the coordinates ``zeta`` (states named
        ``zeta{i}_{j}``, inputs ``v1, ..., vM``), entries expressed in ``zeta``.
    backstepping : BacksteppingDesign
        The tuning-function design for the system in the tracking errors; its symbols
        include the references, so its own ``controller`` and ``closed_loop`` are not usable
        (use :attr:`controller` and :meth:`closed_loop`).
    gamma : float
        Attenuation level.
    reference_names : tuple of str
        Names of the reference inputs (``<output>_ref``).
    controller : AdaptiveIOSystem
        States ``theta_hat[k]``; inputs the DAE's differential variables then the references;
        outputs the DAE's inputs ``u``.
    point : dict
        Consistent operating point of the standardization.
    """

    dae: SemiExplicitDAE
    index: int
    regularization: Regularization
    standardization: Standardization
    standardized: LowerTriangularSystem
    backstepping: BacksteppingDesign
    gamma: float
    reference_names: tuple[str, ...]
    controller: AdaptiveIOSystem
    point: dict
    _num: dict = field(repr=False, compare=False)

    def __repr__(self) -> str:
        return (f"ADDDesign(dae={self.dae.name!r}, index={self.index}, "
                f"rho={self.standardization.characteristic_numbers}, gamma={self.gamma}, "
                f"references={list(self.reference_names)})")

    @property
    def theta_hat_names(self) -> list[str]:
        """State names of the controller (the estimates)."""
        return [str(t) for t in self.backstepping.theta_hat]

    def coordinates(self, x: ArrayLike) -> np.ndarray:
        """The output coordinates ``zeta(x)`` of a state ``x``."""
        x = checked_vector(np.atleast_1d(x), "x", self.dae.n)
        return self._num["zeta"](x).ravel()

    def _errors(self, x, reference) -> np.ndarray:
        s = self.coordinates(x)
        r = checked_vector(np.atleast_1d(reference), "reference", len(self.reference_names),
                           broadcast=True)
        s[self._num["first"]] -= r
        return s, r

    def controller_with(self, theta_hat0: ArrayLike | None = None, name: str = "add_controller"
                        ) -> AdaptiveIOSystem:
        """The controller block with initial estimate ``theta_hat0`` (default zeros)."""
        p = len(self.dae.theta)
        x0 = np.zeros(p) if theta_hat0 is None else checked_vector(
            np.atleast_1d(theta_hat0), "theta_hat0", p)
        return _controller_block(self._num, self.dae, self.standardization,
                                 self.reference_names, self.theta_hat_names, x0, name)

    def closed_loop(self, theta: ArrayLike, theta_hat0: ArrayLike | None = None, *,
                    stabilization: str | None = "baumgarte", alpha: float = 10.0,
                    name: str = "dae_add_loop") -> control.InterconnectedSystem:
        """The DAE (index-reduced, :meth:`adaptctl.analysis.dae.Regularization.to_iosystem`) and the
        controller, interconnected by signal names.

        Parameters
        ----------
        theta : array_like
            True parameter values of the DAE.
        theta_hat0 : array_like, optional
            Initial estimate (the controller's ``x0``; default zeros).
        stabilization, alpha : optional
            Baumgarte stabilisation of the hidden constraints (as in ``to_iosystem``).

        Returns
        -------
        control.InterconnectedSystem
            States: the DAE's ``x`` then ``theta_hat``; inputs: the references then the
            disturbances ``w``; outputs: the DAE's outputs ``y`` then its inputs ``u``.  The DAE
            part starts from zero: give a consistent ``x0`` when simulating
            (:meth:`adaptctl.analysis.dae.Regularization.consistent_state`).
        """
        dae = self.dae
        theta = checked_vector(np.atleast_1d(theta), "theta", len(dae.theta))
        plant = self.regularization.to_iosystem(theta=theta, stabilization=stabilization,
                                                alpha=alpha, include_states=True,
                                                name=f"{dae.name}_plant")
        ctrl = self.controller_with(theta_hat0)
        inputs = list(self.reference_names) + list(dae.disturbance_names)
        outputs = list(dae.output_names) + list(dae.input_names)
        return control.interconnect([plant, ctrl], name=name, inplist=inputs, inputs=inputs,
                                    outlist=outputs, outputs=outputs)

    def standardized_closed_loop(self, theta: ArrayLike, theta_hat0: ArrayLike | None = None,
                                 name: str = "standardized_add_loop"
                                 ) -> control.InterconnectedSystem:
        """The standardized ODE (:attr:`standardized`) under the same law, in ``zeta``.

        States: ``zeta`` then ``theta_hat``; inputs: the references then ``w``; outputs: the
        DAE's outputs ``y_i = zeta_i^1`` then ``v``.  Started at ``zeta(x0)`` it gives the same
        outputs as :meth:`closed_loop` started at ``x0``.
        """
        dae = self.dae
        theta = checked_vector(np.atleast_1d(theta), "theta", len(dae.theta))
        p = len(dae.theta)
        x0 = np.zeros(p) if theta_hat0 is None else checked_vector(
            np.atleast_1d(theta_hat0), "theta_hat0", p)
        plant = self.standardized.plant(theta, name="standardized")
        num = self._num
        names = [str(s) for s in self.standardized.state_symbols]
        n = len(names)
        first = num["first"]

        def law(t, xhat, inp, params):
            s = np.array(inp[:n], dtype=float)
            r = np.asarray(inp[n:], dtype=float)
            s[first] -= r
            return (np.asarray(num["update"](s, xhat, r), dtype=float).reshape(p),
                    np.asarray(num["v"](s, xhat, r), dtype=float).reshape(-1))

        ctrl = joint_nlsys(law, name="add_law", states=self.theta_hat_names,
                           inputs=names + list(self.reference_names),
                           outputs=list(self.standardized.inputs), x0=x0)
        attach_kernel(ctrl, lazy_kernel("adaptctl.mrac.disturbance_decoupling.kernels",
                                        "sympy_io_kernel", *num["standardized_law"]))
        outs = [names[k] for k in first]
        inputs = list(self.reference_names) + list(dae.disturbance_names)
        return control.interconnect(
            [plant, ctrl], name=name, inplist=inputs, inputs=inputs,
            outlist=outs + list(self.standardized.inputs),
            outputs=list(dae.output_names) + list(self.standardized.inputs))

    def storage(self, x: ArrayLike, theta_hat: ArrayLike, theta: ArrayLike,
                reference: ArrayLike) -> float:
        """Storage function ``V`` of the design at the DAE state ``x``.

        ``V = sum_s z_s^2 / 2 + (theta - theta_hat)^T Gamma^-1 (theta - theta_hat) / 2`` with
        the backstepping errors ``z_s`` in ``e = zeta^1 - r`` and ``zeta``; zero at rest at the
        references with ``theta_hat = theta`` (zero storage, Definition 3.1).
        """
        s, r = self._errors(x, reference)
        p = len(self.dae.theta)
        th_hat = checked_vector(np.atleast_1d(theta_hat), "theta_hat", p)
        th = checked_vector(np.atleast_1d(theta), "theta", p)
        return float(self._num["V"](s, th_hat, th, r))


def _law_in_zeta(flat, design, update, refs, starts) -> tuple:
    """States, inputs, update and output of the law in ``zeta`` and ``r`` (for its kernel)."""
    zeta = [sp.Dummy(f"zeta{k}", real=True) for k in range(len(flat))]
    shift = {sym: zeta[k] - (refs[starts.index(k)] if k in starts else 0)
             for k, sym in enumerate(flat)}
    return (list(design.theta_hat), zeta + list(refs), [e.xreplace(shift) for e in update],
            [sp.sympify(e).xreplace(shift) for e in design.control_laws])


def _controller_block(num, dae, std, refs, th_names, x0, name) -> AdaptiveIOSystem:
    n, p, nu = dae.n, len(dae.theta), len(dae.u)
    M = len(refs)
    update_x, v_x, feedback = num["update_x"], num["v_x"], num["feedback"]

    def updfcn(t, xhat, inp, params):
        return np.asarray(update_x(inp[:n], xhat, inp[n:]), dtype=float).reshape(p)

    def outfcn(t, xhat, inp, params):
        v = np.asarray(v_x(inp[:n], xhat, inp[n:]), dtype=float).reshape(M)
        # regular feedback: D(x) xi = [v - b(x); -F(x)], u the first nu entries of xi
        Dr = feedback(inp[:n])
        rhs = Dr[:, -1].copy()
        rhs[:M] += v
        return coupled_solve(Dr[:, :-1], rhs)[:nu]      # NaN in, NaN out (as the kernel)

    sys = AdaptiveIOSystem(updfcn, outfcn, name=name, states=th_names,
                           inputs=list(dae.state_names) + list(refs),
                           outputs=list(dae.input_names), x0=x0, law=num["backstepping"])
    return attach_kernel(sys, lazy_kernel("adaptctl.mrac.disturbance_decoupling.kernels",
                                          "dae_controller_kernel", num["symbolic"], nu))


def _tidy(expr: sp.Expr) -> sp.Expr:
    # cancel is enough for the rational-with-radicals entries of mechanical systems and far
    # cheaper than simplify
    return sp.cancel(expr) if sp.count_ops(expr) < _SIMPLIFY_OPS else expr


def _inverse_map(std: Standardization, Z: list[sp.Symbol]) -> dict:
    """``x`` as closed-form functions of ``zeta`` on ``mu = 0``, ``eta`` at the point."""
    dae = std.dae
    X = list(dae.x)
    x0 = np.array([std.point[s] for s in X])
    eta_vals = {X[k]: sp.Float(x0[k]) for k in std.eta_index}
    eqs = [fn.xreplace(eta_vals) - z for fn, z in zip(std.zeta, Z, strict=True)]
    eqs += [mu.xreplace(eta_vals) for mu in std.hidden]
    unknown = [s for s in X if s not in eta_vals]
    what = "the coordinate map x -> (zeta, eta, mu)"
    # states given by an equation linear in them with a constant coefficient (typically
    # zeta_k = x_j) are eliminated first; sympy.solve gets the smaller rest
    direct: dict[sp.Symbol, sp.Expr] = {}
    changed = True
    while changed:
        changed = False
        for k, eq in enumerate(eqs):
            for v in [s for s in unknown if s not in direct and s in eq.free_symbols]:
                a = sp.diff(eq, v)
                if a.free_symbols or a == 0 or sp.diff(a, v) != 0:
                    continue
                value = sp.expand(v - eq / a)
                direct[v] = value
                eqs = [e.xreplace({v: value}) for i, e in enumerate(eqs) if i != k]
                changed = True
                break
            if changed:
                break
    rest = [s for s in unknown if s not in direct]
    eqs = [e for e in eqs if e != 0]
    try:
        # check=False: the branch is selected at the point and every entry verified below
        sols = sp.solve(eqs, rest, dict=True, check=False) if rest else [{}]
        sols = [{**{v: e.xreplace(sol) for v, e in direct.items()}, **sol} for sol in sols]
    except (NotImplementedError, ValueError) as err:
        raise NotStandardizableError(
            f"{what} has no closed-form inverse on the consistent manifold (sympy.solve: "
            f"{err}); the entries of the lower-triangular form cannot be written in zeta"
        ) from err
    zeta0 = std.transform(x0)[:len(Z)]
    at = dict(zip(Z, zeta0.tolist(), strict=True))
    best, dist = None, np.inf
    for sol in sols:
        if set(sol) != set(unknown) or any(set(v.free_symbols) - set(Z) for v in sol.values()):
            continue
        try:
            vals = np.array([complex(sol[s].evalf(subs=at)) for s in unknown])
        except (TypeError, ValueError):
            continue
        if np.abs(vals.imag).max(initial=0.0) > 1e-9:
            continue
        d = np.abs(vals.real - x0[[X.index(s) for s in unknown]]).max(initial=0.0)
        if d < dist:
            best, dist = sol, d
    if best is None or dist > 1e-6 * max(1.0, np.abs(x0).max()):
        raise NotStandardizableError(
            f"{what}: sympy.solve found {len(sols)} closed-form branch(es), none of them "
            f"through the operating point x = {np.round(x0, 6).tolist()}; the entries of the "
            "lower-triangular form cannot be written in zeta")
    return {**{s: best[s] for s in unknown}, **eta_vals}


def _entries_in_zeta(std: Standardization, Z: list[sp.Symbol]):
    """``phi_i^j``, ``psi_i^j`` of eq. (2-46) as functions of ``zeta`` (checked numerically)."""
    dae = std.dae
    rows = std.lower_triangular
    inv = _inverse_map(std, Z)
    phi_x = [[sp.diff(row, t) for t in dae.theta] for row in rows]
    psi_x = [[sp.diff(row, w) for w in dae.w] for row in rows]
    phi_z = [[_tidy(e.xreplace(inv)) for e in r] for r in phi_x]
    psi_z = [[_tidy(e.xreplace(inv)) for e in r] for r in psi_x]
    X = [list(dae.x)]
    fx = lambdify_matrix(sp.Matrix([e for r in phi_x + psi_x for e in r]), X)
    fz = lambdify_matrix(sp.Matrix([e for r in phi_z + psi_z for e in r]), [Z])
    k = len(Z)
    for x in std.sample_states():
        a, b = fx(x), fz(std.transform(x)[:k])
        if not np.allclose(a, b, rtol=_CHECK_RTOL, atol=_CHECK_RTOL * max(1.0, np.abs(a).max())):
            raise NotStandardizableError(
                "the entries of the lower-triangular form written in zeta differ from their "
                f"values in x at the consistent state x = {np.round(x, 6).tolist()} (largest "
                f"difference {np.abs(a - b).max():.3g}): they depend on the complementary "
                "coordinates eta or the inverse coordinate map is not valid there")
    return phi_z, psi_z


def _step(step: str, err: AdaptctlError, cls: type[AdaptctlError] | None = None):
    cls = cls or type(err)
    return cls(f"design_add, step {step} failed: {err}")


def design_add(
    dae: SemiExplicitDAE,
    *,
    gamma: float,
    c: float | Sequence[Sequence[float]] | None = None,
    adaptation_gain: float | ArrayLike | None = None,
    point: Mapping | ArrayLike | None = None,
) -> ADDDesign:
    """Adaptive almost-disturbance-decoupling controller for a semi-explicit DAE.

    Runs the index test, Algorithm 2 (regularization), Algorithm 3 (standardization), rewrites
    the lower-triangular form (eq. (2-46)) in the coordinates ``zeta`` and designs the
    tuning-function backstepping controller (eqs. (3-15)-(3-43)) for the tracking errors (see
    the module docstring).

    Parameters
    ----------
    dae : SemiExplicitDAE
        The system: unknown parameters ``dae.theta`` (at least one) entering affinely,
        disturbances ``dae.w``, outputs ``dae.h`` (one per input, after the algebraic
        variables are accounted for: the decoupling matrix must be square).
    gamma : float
        Attenuation level: the L2 gain from ``w`` to ``y - r`` is at most ``gamma``.
    c : float or per-output lists of per-step gains, optional
        Step gains ``c_i^j`` (default 1; the first-step gains must be at least 1 for the bound).
    adaptation_gain : float or array_like, optional
        Diagonal of ``Gamma`` (default 1).
    point : mapping or array, optional
        Operating point (values of ``x``); projected onto the consistent manifold, it fixes
        the complementary coordinates and the branch of the inverse coordinate map, and every
        rank decision is re-checked there.

    Returns
    -------
    ADDDesign

    Raises
    ------
    IndexUndefinedError
        Step ``index``: the differential index is not defined.
    DAEAssumptionError, RankDropError
        Step ``regularization``: a hidden constraint depends on ``theta`` or ``w``, or a rank
        condition fails.
    NotStandardizableError
        Step ``standardization``: singular decoupling matrix, a lower-triangular entry that
        depends on a forbidden coordinate, or no closed-form inverse of the coordinate map.
    NonAffineError
        Raised by :class:`adaptctl.analysis.dae.SemiExplicitDAE` when the parameters do not enter
        affinely (the DAE cannot be built).
    ValueError
        For a DAE without parameters or disturbances, or bad gains.

    Examples
    --------
    The Cartesian pendulum (index 3), output ``px``, unknown damping, horizontal disturbance:

    >>> from adaptctl.analysis.dae import cartesian_pendulum
    >>> d = design_add(cartesian_pendulum(), gamma=0.2, point=[0.3, -0.95, 0.0, 0.0])
    >>> d
    ADDDesign(dae='pendulum', index=3, rho=[2], gamma=0.2, references=['px_ref'])
    >>> d.standardized.relative_degrees, d.reference_names
    ([2], ('px_ref',))
    >>> d.controller.input_labels, d.controller.output_labels
    (['px', 'py', 'vx', 'vy', 'px_ref'], ['u'])
    >>> loop = d.closed_loop([0.5])
    >>> loop.input_labels, loop.output_labels
    (['px_ref', 'w'], ['px', 'u'])
    """
    if not isinstance(dae, SemiExplicitDAE):
        raise InvalidValueError(
            f"dae must be an adaptctl.analysis.dae.SemiExplicitDAE; got {type(dae).__name__}")
    if not dae.theta:
        raise DAEAssumptionError(
            "design_add needs unknown parameters dae.theta (the design is adaptive)")
    if not dae.w:
        raise DAEAssumptionError("design_add needs disturbances dae.w (the design attenuates them)")
    if isinstance(gamma, bool) or not isinstance(gamma, numbers.Real) or not (
            np.isfinite(gamma) and gamma > 0):
        raise InvalidValueError(f"gamma must be finite and positive; got {gamma!r}")
    gamma = float(gamma)
    def index_error() -> AdaptctlError | None:
        try:
            differential_index(dae, point=point)
        except AdaptctlError as err:
            return err
        return None

    # regularize computes the index (None when it is undefined); the index step is
    # re-run only to report why it failed
    try:
        reg = regularize(dae, point=point)
    except AdaptctlError as err:
        ierr = index_error()
        if ierr is not None:
            raise _step("index", ierr) from ierr
        raise _step("regularization (Algorithm 2)", err) from err
    if reg.index is None:
        ierr = index_error() or IndexUndefinedError("the differential index is not defined")
        raise _step("index", ierr) from ierr
    index = reg.index
    try:
        std = standardize(reg, point=point, structure="level")
    except AdaptctlError as err:
        raise _step("standardization (Algorithm 3)", err, NotStandardizableError) from err
    violations = std.check_triangular()
    if violations:
        raise NotStandardizableError(
            "design_add, step standardization (Algorithm 3) failed: the standardized system is "
            "not lower triangular: " + "; ".join(map(str, violations)))
    Z = [sp.Symbol(nm, real=True) for nm in std.zeta_names]
    try:
        phi_z, psi_z = _entries_in_zeta(std, Z)
    except NotStandardizableError as err:
        raise _step("standardization (coordinates)", err) from err
    rho = std.characteristic_numbers
    chains, pos = [], 0
    for r in rho:
        chains.append(Z[pos:pos + r])
        pos += r
    starts = np.cumsum([0] + rho[:-1]).astype(int).tolist()

    def nest(entries):
        return [[entries[s + j] for j in range(r)] for s, r in zip(starts, rho, strict=True)]

    vnames = [f"v{i + 1}" for i in range(len(rho))]
    try:
        standardized = LowerTriangularSystem(chains, nest(phi_z), nest(psi_z), list(dae.theta),
                                             list(dae.w), inputs=vnames)
    except ValueError as err:
        raise NotStandardizableError(
            f"design_add, step standardization (lower-triangular form) failed: {err}") from err
    refs = [sp.Dummy(f"r{i + 1}", real=True) for i in range(len(rho))]
    errs = [sp.Dummy(f"e{i + 1}", real=True) for i in range(len(rho))]
    shift = {chains[i][0]: errs[i] + refs[i] for i in range(len(rho))}
    shifted_states = [[errs[i], *chains[i][1:]] for i in range(len(rho))]
    tracking = _ReferenceShifted(
        shifted_states, [[[e.xreplace(shift) for e in vec] for vec in row]
                         for row in standardized.phi],
        [[[e.xreplace(shift) for e in vec] for vec in row] for row in standardized.psi],
        list(dae.theta), list(dae.w), inputs=vnames)
    design = design_add_backstepping(
        tracking, gamma, c=1.0 if c is None else c,
        adaptation_gain=1.0 if adaptation_gain is None else adaptation_gain,
        name="add_law")
    flat = tracking.state_symbols
    gain = sp.Matrix(design.adaptation_gain.tolist())
    args = (flat, design.theta_hat, refs)
    # the law in the DAE's own state: s = zeta(x) - (r at the first coordinates)
    in_x = {sym: std.zeta[k] - (refs[starts.index(k)] if k in starts else 0)
            for k, sym in enumerate(flat)}
    update = list(gain.multiply_elementwise(design.tuning))
    R = std.dae
    feedback = std.decoupling_matrix.row_join((-std.b).col_join(-R.F))
    num: dict[str, Any] = {
        # the symbolic laws in x, for the compiled kernel (mrac.disturbance_decoupling.kernels)
        "symbolic": {"args": [list(dae.x), list(design.theta_hat), list(refs)],
                     "update_x": [e.xreplace(in_x) for e in update],
                     "v_x": [e.xreplace(in_x) for e in design.control_laws],
                     "feedback": feedback},
        "backstepping": design,
        "update_x": sp.lambdify((list(dae.x), design.theta_hat, refs),
                                [e.xreplace(in_x) for e in update], modules="numpy", cse=True),
        "v_x": sp.lambdify((list(dae.x), design.theta_hat, refs),
                           [e.xreplace(in_x) for e in design.control_laws], modules="numpy",
                           cse=True),
        "feedback": lambdify_matrix(feedback, [list(dae.x)]),
        "zeta": lambdify_matrix(std.zeta, [list(dae.x)]),
        "first": starts,
        "v": sp.lambdify(args, design.control_laws, modules="numpy", cse=True),
        "update": sp.lambdify(args, update, modules="numpy", cse=True),
        # the same law with the inputs of standardized_closed_loop's block (zeta, r)
        "standardized_law": _law_in_zeta(flat, design, update, refs, starts),
        "V": sp.lambdify((flat, design.theta_hat, list(dae.theta), refs), design.V,
                         modules="numpy", cse=True),
    }
    ref_names = tuple(f"{nm}_ref" for nm in dae.output_names)
    clash = set(ref_names) & set(dae.state_names + dae.input_names + dae.disturbance_names)
    if clash:
        raise ValueError(f"reference names {sorted(clash)} clash with the DAE's signal names")
    th_names = [str(t) for t in design.theta_hat]
    ctrl = _controller_block(num, dae, std, ref_names, th_names, np.zeros(len(dae.theta)),
                             "add_controller")
    return ADDDesign(dae=dae, index=index, regularization=reg, standardization=std,
                     standardized=standardized, backstepping=design, gamma=gamma,
                     reference_names=ref_names, controller=ctrl, point=dict(std.point),
                     _num=num)
