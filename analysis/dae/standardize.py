"""Standardization: coordinates, regular feedback and the lower-triangular form.

Abareghi (2015), Section 2.3, Algorithm 3 and Section 2.3.1.  Start from the regular DAE of
Algorithm 2 (full-row-rank algebraic equation ``0 = F + E xi + Phi theta + Psi w`` with
``xi = (u, z)``, ``E = [G, H]``).

* For each output ``y_i = h_i(x)`` Algorithm 1 gives the characteristic number ``rho_i``, the
  functions ``zeta_i^j = h_i^(j-1)`` (``j = 1..rho_i``) and the last row ``a_i`` of the
  coefficient of ``xi`` in ``d/dt zeta_i^(rho_i)``; ``b_i = L_f h_i^(rho_i - 1)``.
* Assumption 1: the decoupling matrix ``D = [a_1; ...; a_M; E]`` is square and nonsingular.
  The regular feedback solves ``D xi = [v - b; -F]`` for the known part:
  ``u = alpha(x) + beta(x) v`` (the ``u`` block of ``D^-1 [-b; -F]`` and ``D^-1 [I; 0]``).
  With ``u`` fixed, ``z`` follows from ``H z = -(F + G u + Phi theta + Psi w)``, so ``H`` must be
  nonsingular (the closed-loop DAE then has index one, i.e. it is regular).
* Coordinates (Lemma 1): ``zeta`` together with the hidden constraints ``mu`` of Algorithm 2
  have independent differentials; complementary coordinates ``eta`` are chosen among the state
  variables so that ``(zeta, eta, mu)`` is a diffeomorphism near the operating point (the states
  whose unit rows are best conditioned against the span of ``d zeta, d mu``, by a pivoted QR of
  the null-space basis).  On the consistent manifold ``mu = 0`` the coordinates are
  ``(zeta, eta)``.
* In these coordinates (eq. (2-46))::

      zeta_i^j'       = zeta_i^(j+1) + phi_i^j theta + psi_i^j w        (j < rho_i)
      zeta_i^(rho_i)' = v_i          + phi_i^rho theta + psi_i^rho w

  with ``phi_i^j, psi_i^j`` from Algorithm 1 and, at the top, ``phi_i^rho = L_phi h_i^(rho-1) -
  a_i^z H^-1 Phi`` (the effect of the parameters on ``z`` through the algebraic equation) and
  the same for ``psi``.  The entries are computed as functions of ``x``; their dependence on
  the new coordinates is ``d phi / dx (d(zeta, eta, mu)/dx)^-1``, evaluated on the manifold
  near the operating point by :meth:`Standardization.check_triangular`.

Allowed dependence (``structure``): ``"level"`` (default, the block-triangular form used for the
robot, eq. (4-27)-(4-28)): ``phi_i^j`` may depend on ``zeta_k^l`` with ``l <= j`` for every
output ``k``; ``"sequential"``: on all of ``zeta_k`` for ``k < i`` and ``zeta_i^l`` with
``l <= j`` (the subsystem-by-subsystem recursion of eq. (3-15)); ``"decoupled"``: only on
``zeta_i^l``, ``l <= j``.  Dependence on ``eta`` is never allowed in ``phi, psi``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import control
import numpy as np
import scipy.linalg
import sympy as sp

from adaptctl.analysis.dae.characteristic import CharacteristicNumber, characteristic_number
from adaptctl.analysis.dae.linalg import format_point, lambdify_matrix, numeric_rank
from adaptctl.analysis.dae.model import SemiExplicitDAE, check_dae
from adaptctl.analysis.dae.numeric import (
    CONTINUATION_STEP,
    coupled_solve,
    gauss_newton_project,
    parameter_vector,
)
from adaptctl.analysis.dae.points import as_point, sampler_for
from adaptctl.analysis.dae.regularize import Regularization, regularize
from adaptctl.analysis.errors import InvalidValueError, RankDropError, SingularDecouplingError
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel

__all__ = ["Standardization", "TriangularViolation", "standardize"]

_STRUCTURES = ("level", "sequential", "decoupled")


@dataclass(frozen=True)
class TriangularViolation:
    """One entry of the lower-triangular form that depends on a forbidden coordinate.

    Attributes
    ----------
    equation : str
        The coordinate whose derivative contains the entry (e.g. ``"zeta1_2"``).
    kind : str
        ``"theta"`` or ``"w"``.
    entry : str
        The parameter or disturbance the entry multiplies.
    coordinate : str
        The forbidden coordinate it depends on.
    sensitivity : float
        Largest ``|d entry / d coordinate|`` found.
    point : tuple
        State ``x`` where it was found.
    """

    equation: str
    kind: str
    entry: str
    coordinate: str
    sensitivity: float
    point: tuple

    def __str__(self) -> str:
        return (f"{self.kind} entry {self.entry} of d/dt {self.equation} depends on "
                f"{self.coordinate} (|d/d{self.coordinate}| = {self.sensitivity:.3g} at x = "
                f"{np.round(self.point, 6).tolist()})")


class Standardization:
    """Result of :func:`standardize` (Abareghi (2015), Algorithm 3).

    Attributes
    ----------
    regularization : Regularization
        Algorithm 2 result the standardization starts from.
    dae : SemiExplicitDAE
        The regular DAE.
    chains : list of CharacteristicNumber
        Algorithm 1 for each output; ``chains[i].number`` is ``rho_i``.
    characteristic_numbers : list of int
    zeta : sympy.Matrix
        Output coordinates ``h_i^(j)`` stacked output by output.
    zeta_names, eta_names : list of str
    eta : sympy.Matrix
        Complementary coordinates (state variables chosen near ``point``).
    hidden : sympy.Matrix
        Hidden constraints (zero on the consistent manifold).
    decoupling_matrix : sympy.Matrix
        ``D = [a_1; ...; a_M; E]``.
    point : dict
        Consistent operating point used for the choices.
    structure : str
        Allowed-dependence pattern checked by :meth:`check_triangular`.
    """

    def __init__(self, reg: Regularization, chains: list[CharacteristicNumber], D, eta_idx,
                 point: dict, structure: str) -> None:
        self.regularization = reg
        self.dae = reg.regular
        self.chains = chains
        self.characteristic_numbers = [c.number for c in chains]
        self.point = point
        self.structure = structure
        dae = self.dae
        self.zeta = sp.Matrix([fn for c in chains for fn in c.functions])
        self.zeta_names = [f"zeta{i + 1}_{j + 1}" for i, c in enumerate(chains)
                           for j in range(c.number)]
        self.eta_index = list(eta_idx)
        self.eta = sp.Matrix([dae.x[k] for k in eta_idx]) if eta_idx else sp.zeros(0, 1)
        self.eta_names = [f"eta{k + 1}" for k in range(len(eta_idx))]
        self.hidden = reg.hidden_constraints
        self.decoupling_matrix = D
        self.b = sp.Matrix([c.last_drift for c in chains])
        self._x0 = np.array([point[s] for s in dae.x])

    def __repr__(self) -> str:
        return (f"Standardization(rho={self.characteristic_numbers}, "
                f"eta={[str(e) for e in self.eta]}, structure={self.structure!r})")

    # ------------------------------------------------------------ symbolic feedback
    @cached_property
    def _feedback_symbolic(self):
        dae = self.dae
        M, m, nu = len(self.chains), dae.m, len(dae.u)
        rhs = (-self.b).col_join(-dae.F)
        rhs_v = sp.eye(M).col_join(sp.zeros(m, M))
        sol = self.decoupling_matrix.LUsolve(rhs.row_join(rhs_v))
        return sol[:nu, 0], sol[:nu, 1:]

    @property
    def alpha(self) -> sp.Matrix:
        """``alpha(x)`` of the regular feedback ``u = alpha(x) + beta(x) v`` (symbolic)."""
        return self._feedback_symbolic[0]

    @property
    def beta(self) -> sp.Matrix:
        """``beta(x)`` of the regular feedback ``u = alpha(x) + beta(x) v`` (symbolic)."""
        return self._feedback_symbolic[1]

    @cached_property
    def lower_triangular(self) -> sp.Matrix:
        """Right-hand sides of eq. (2-46), one row per coordinate ``zeta_i^j``.

        ``zeta_i^(j+1)`` and ``v_i`` appear as the symbols ``zeta{i}_{j+1}`` and ``v{i}``; the
        parameter and disturbance entries ``phi_i^j, psi_i^j`` are functions of the original
        state ``x`` (use :meth:`inverse_transform` to evaluate them in the new coordinates).

        Examples
        --------
        >>> import sympy as sp
        >>> from adaptctl.analysis.dae import SemiExplicitDAE, standardize
        >>> a, b, u, th = sp.symbols("a b u th")
        >>> dae = SemiExplicitDAE([a, b], [], [b + th * sp.sin(a), u], [], u=[u], y=[a],
        ...                       theta=[th])
        >>> standardize(dae, point=[0.0, 0.0]).lower_triangular
        Matrix([
        [th*sin(a) + zeta1_2],
        [               v1]])
        """
        dae = self.dae
        nu = len(dae.u)
        theta, w = sp.Matrix(dae.theta), sp.Matrix(dae.w)
        corr_t = corr_w = None
        if dae.z and (dae.theta or dae.w):
            if dae.theta and not dae.Phi.is_zero_matrix:
                corr_t = dae.H.LUsolve(dae.Phi)
            if dae.w and not dae.Psi.is_zero_matrix:
                corr_w = dae.H.LUsolve(dae.Psi)
        rows = []
        for i, c in enumerate(self.chains):
            for j in range(c.number):
                if j < c.number - 1:
                    e = sp.Symbol(f"zeta{i + 1}_{j + 2}")
                    pt, pw = c.theta_coeffs[j], c.w_coeffs[j]
                else:
                    e = sp.Symbol(f"v{i + 1}")
                    az = c.last_row[:, nu:]
                    pt = c.last_theta - (az * corr_t if corr_t is not None else 0 * c.last_theta)
                    pw = c.last_w - (az * corr_w if corr_w is not None else 0 * c.last_w)
                if dae.theta:
                    e += (pt * theta)[0]
                if dae.w:
                    e += (pw * w)[0]
                rows.append(e)
        return sp.Matrix(rows)

    # ------------------------------------------------------------ numeric pieces
    @cached_property
    def _num(self):
        dae = self.dae
        X = [list(dae.x)]
        nu = len(dae.u)
        A = sp.Matrix.vstack(*[c.last_row for c in self.chains])
        coords = self.zeta.col_join(self.eta).col_join(self.hidden)
        low_theta = [lambdify_matrix(sp.Matrix.vstack(*c.theta_coeffs), X)
                     if c.number > 1 and dae.theta else None for c in self.chains]
        low_w = [lambdify_matrix(sp.Matrix.vstack(*c.w_coeffs), X)
                 if c.number > 1 and dae.w else None for c in self.chains]
        top_theta = lambdify_matrix(sp.Matrix.vstack(*[c.last_theta for c in self.chains]), X)
        top_w = lambdify_matrix(sp.Matrix.vstack(*[c.last_w for c in self.chains]), X)
        return {
            "D": lambdify_matrix(self.decoupling_matrix, X),
            "b": lambdify_matrix(self.b, X),
            "Az": lambdify_matrix(A[:, nu:], X),
            "T": lambdify_matrix(coords, X),
            "J": lambdify_matrix(coords.jacobian(sp.Matrix(dae.x)), X),
            "low_theta": low_theta, "low_w": low_w, "top_theta": top_theta, "top_w": top_w,
        }

    @cached_property
    def _regnum(self):
        return self.regularization.numeric

    def feedback(self, x, v) -> np.ndarray:
        """Regular feedback ``u = alpha(x) + beta(x) v`` evaluated numerically.

        NaN if ``x`` or ``v`` holds a non-finite value the solve ``D(x) xi = [v - b(x);
        -F(x)]`` reads (a diverging simulation: the solve couples every entry).

        Examples
        --------
        >>> from adaptctl.analysis.dae import cartesian_pendulum, standardize
        >>> std = standardize(cartesian_pendulum(), point=[0.0, -1.0, 0.0, 0.0])
        >>> float(np.round(std.feedback([0.0, -1.0, 0.0, 0.0], [2.0])[0], 12))
        2.0
        """
        dae = self.dae
        M, nu = len(self.chains), len(dae.u)
        v = np.asarray(v, dtype=float).ravel()
        if v.size != M:
            raise ValueError(f"v must have {M} entries (one per output); got {v.size}")
        D = self._num["D"](x)
        rhs = np.concatenate([v - self._num["b"](x).ravel(), -self._regnum._F(x).ravel()])
        return coupled_solve(D, rhs)[:nu]        # NaN if D or the rest is not finite

    def closed_loop_xdot(self, x, v, theta, w) -> np.ndarray:
        """``x'`` of the regular DAE under the regular feedback (``z`` from the constraint)."""
        num = self._regnum
        u = self.feedback(x, v)
        z = num.solve_z(x, u, theta, w)
        return num.xdot(x, u, z, theta, w)

    def triangular_entries(self, x) -> tuple[list, list]:
        """``phi_i^j`` and ``psi_i^j`` at ``x``: lists over outputs of (rho_i, ntheta/nw)."""
        dae = self.dae
        nt, nw = len(dae.theta), len(dae.w)
        num, reg = self._num, self._regnum
        top_t, top_w = num["top_theta"](x), num["top_w"](x)
        if dae.z and (nt or nw):
            H = reg._cmats[1](x)
            Az = num["Az"](x)
            if nt:
                top_t = top_t - Az @ coupled_solve(H, reg._cmats[2](x))
            if nw:
                top_w = top_w - Az @ coupled_solve(H, reg._cmats[3](x))
        phis, psis = [], []
        for i, c in enumerate(self.chains):
            lt = num["low_theta"][i](x) if num["low_theta"][i] else np.zeros((c.number - 1, nt))
            lw = num["low_w"][i](x) if num["low_w"][i] else np.zeros((c.number - 1, nw))
            phis.append(np.vstack([lt.reshape(c.number - 1, nt), top_t[i:i + 1, :]]))
            psis.append(np.vstack([lw.reshape(c.number - 1, nw), top_w[i:i + 1, :]]))
        return phis, psis

    def transform(self, x) -> np.ndarray:
        """``(zeta, eta)`` of a state ``x``.

        Examples
        --------
        >>> from adaptctl.analysis.dae import cartesian_pendulum, standardize
        >>> std = standardize(cartesian_pendulum(), point=[0.0, -1.0, 0.0, 0.0])
        >>> std.transform([0.6, -0.8, 0.8, 0.6]).tolist()
        [0.6, 0.8]
        """
        k = len(self.zeta_names) + len(self.eta_names)
        return self._num["T"](x).ravel()[:k]

    def inverse_transform(self, zeta_eta, tol: float = 1e-13) -> np.ndarray:
        """State ``x`` on the consistent manifold with the given ``(zeta, eta)``.

        Newton iterations on ``(zeta(x), eta(x), mu(x)) = (zeta, eta, 0)`` started at the
        operating point, with continuation along the straight line from the point's
        coordinates for distant targets, so the solution stays on the branch of the operating
        point (a pure function of its argument).  NaN in every entry if a coordinate is not
        finite (a diverging simulation).

        Examples
        --------
        >>> from adaptctl.analysis.dae import cartesian_pendulum, standardize
        >>> std = standardize(cartesian_pendulum(), point=[0.0, -1.0, 0.0, 0.0])
        >>> np.round(std.inverse_transform([0.6, 0.8]), 6).tolist()
        [0.6, -0.8, 0.8, 0.6]
        """
        target = np.concatenate([np.asarray(zeta_eta, dtype=float).ravel(),
                                 np.zeros(self.hidden.shape[0])])
        T, J = self._num["T"], self._num["J"]
        start = T(self._x0).ravel()
        if target.size != start.size:
            raise ValueError(f"expected {start.size - self.hidden.shape[0]} coordinates "
                             f"({self.zeta_names + self.eta_names}); got {target.size}")
        if not np.all(np.isfinite(target)):
            # a diverged state: every entry of x depends on every coordinate (one Newton solve)
            return np.full(self._x0.size, np.nan)
        steps = max(1, int(np.ceil(np.linalg.norm(target - start) / CONTINUATION_STEP)))
        x = self._x0
        for k in range(1, steps + 1):
            goal = start + (target - start) * (k / steps)
            x = gauss_newton_project(lambda xx, goal=goal: T(xx).ravel() - goal, J, x,
                                     tol=tol if k == steps else 1e-8)
        return x

    @cached_property
    def _lower_triangular_fn(self):
        """:attr:`lower_triangular` lambdified over ``(x, zeta, v, theta, w)``."""
        dae = self.dae
        zeta = [sp.Symbol(name) for name in self.zeta_names]
        v = [sp.Symbol(f"v{i + 1}") for i in range(len(self.chains))]
        return lambdify_matrix(self.lower_triangular,
                               [list(dae.x), zeta, v, list(dae.theta), list(dae.w)])

    def _zeta_rhs(self, x, coords, v, theta, w) -> np.ndarray:
        phis, psis = self.triangular_entries(x)
        out, pos = [], 0
        for i, c in enumerate(self.chains):
            rho = c.number
            nxt = np.concatenate([coords[pos + 1:pos + rho], [v[i]]])
            out.append(nxt + phis[i] @ theta + psis[i] @ w)
            pos += rho
        chains = np.concatenate(out)
        if not np.all(np.isfinite(chains)):
            # an entry made non-finite by a non-finite value is evaluated by the symbolic form
            # (the compiled kernel's): the products above multiply it by structural zeros too
            # (zeta1_1' = zeta1_2 would be NaN for a NaN disturbance through 0 * NaN)
            symbolic = self._lower_triangular_fn(x, coords[:pos], v, theta, w).ravel()
            chains = np.where(np.isfinite(chains), chains, symbolic)
        if self.eta_index:
            return np.concatenate([chains,
                                   self.closed_loop_xdot(x, v, theta, w)[self.eta_index]])
        return chains

    def to_iosystem(self, theta=None, coordinates: str = "zeta", name: str | None = None
                    ) -> control.NonlinearIOSystem:
        """The standardized system as a :class:`control.NonlinearIOSystem`.

        Parameters
        ----------
        theta : array_like or mapping, optional
            Parameter values (defaults of the ``params`` keyed by name).
        coordinates : {'zeta', 'x'}
            ``'zeta'``: states ``zeta`` then ``eta``, right-hand side the lower-triangular form
            (eq. (2-46)) with ``x`` recovered by :meth:`inverse_transform`; ``'x'``: the regular
            DAE in the original states under the regular feedback.

        Inputs are ``v[i]`` then the disturbances; outputs are the DAE outputs.

        Examples
        --------
        >>> from adaptctl.analysis.dae import cartesian_pendulum, standardize
        >>> std = standardize(cartesian_pendulum(), point=[0.0, -1.0, 0.0, 0.0])
        >>> sys = std.to_iosystem(theta=[0.0])
        >>> sys.state_labels, sys.input_labels
        (['zeta1_1', 'zeta1_2'], ['v[0]', 'w'])
        >>> resp = control.input_output_response(sys, [0.0, 1.0], [[1.0, 1.0], [0.0, 0.0]],
        ...                                      [0.0, 0.0])
        >>> float(np.round(np.ravel(resp.outputs)[-1], 6))  # px'' = v = 1
        0.5
        """
        dae = self.dae
        M = len(self.chains)
        defaults = dict(zip(dae.parameter_names, parameter_vector(dae, theta), strict=True)) \
            if dae.theta else {}
        nw = len(dae.w)

        def split(u, params):
            u = np.asarray(u, dtype=float).ravel()
            th = parameter_vector(dae, defaults, params) if dae.theta else np.zeros(0)
            return u[:M], u[M:M + nw], th

        reg = self._regnum
        inputs = [f"v[{i}]" for i in range(M)] + list(dae.disturbance_names)
        if coordinates == "x":
            def upd_x(t, x, u, params):
                v, w, th = split(u, params)
                return self.closed_loop_xdot(x, v, th, w)

            def out_x(t, x, u, params):
                return reg.output(x)

            sys = control.nlsys(upd_x, out_x, name=name or f"{dae.name}_standard_x",
                                states=list(dae.state_names), inputs=inputs,
                                outputs=list(dae.output_names), params=defaults)
            theta_vec = np.array([float(defaults[nm]) for nm in dae.parameter_names])
            return attach_kernel(sys, lazy_kernel("adaptctl.analysis.dae.kernels",
                                                  "standard_x_kernel",
                                                  self, theta_vec))
        if coordinates != "zeta":
            raise ValueError(f"coordinates must be 'zeta' or 'x'; got {coordinates!r}")

        def upd(t, s, u, params):
            v, w, th = split(u, params)
            s = np.asarray(s, dtype=float)
            return self._zeta_rhs(self.inverse_transform(s), s, v, th, w)

        def out(t, s, u, params):
            return reg.output(self.inverse_transform(s))

        sys = control.nlsys(upd, out, name=name or f"{dae.name}_standard",
                            states=self.zeta_names + self.eta_names, inputs=inputs,
                            outputs=list(dae.output_names), params=defaults)
        theta_vec = np.array([float(defaults[nm]) for nm in dae.parameter_names])
        return attach_kernel(sys, lazy_kernel("adaptctl.analysis.dae.kernels",
                                              "standard_zeta_kernel",
                                              self, theta_vec))

    # ------------------------------------------------------------ structure check
    def _allowed(self, i: int, j: int) -> set[str]:
        allowed = set()
        for k, c in enumerate(self.chains):
            for level in range(c.number):
                ok = {
                    "level": level <= j,
                    "sequential": k < i or (k == i and level <= j),
                    "decoupled": k == i and level <= j,
                }[self.structure]
                if ok:
                    allowed.add(f"zeta{k + 1}_{level + 1}")
        return allowed

    def sample_states(self, count: int = 3, radius: float = 0.05, seed: int = 7) -> list:
        """Consistent states near the operating point (the point and projected perturbations)."""
        rng = np.random.default_rng(seed)
        reg = self.regularization
        pts = [self._x0.copy()]
        for _ in range(count):
            guess = self._x0 + radius * rng.standard_normal(self._x0.size)
            pts.append(reg.consistent_state(guess) if self.hidden.shape[0] else guess)
        return pts

    def check_triangular(self, states=None, tol: float = 1e-6, step: float = 1e-6
                         ) -> list[TriangularViolation]:
        """Every entry of the lower-triangular form that depends on a forbidden coordinate.

        The sensitivities ``d entry / d(zeta, eta)`` are evaluated by central differences in
        ``x`` composed with the inverse Jacobian of the coordinate map, at ``states`` (default:
        :meth:`sample_states`).  Returns an empty list when the structure holds.

        Examples
        --------
        >>> import sympy as sp
        >>> from adaptctl.analysis.dae import SemiExplicitDAE, standardize
        >>> a, b, u, th = sp.symbols("a b u th")
        >>> std = standardize(SemiExplicitDAE([a, b], [], [b + th * b, u], [], u=[u], y=[a],
        ...                                   theta=[th]), point=[0.0, 0.0])
        >>> [str(v).split(" (")[0] for v in std.check_triangular()]
        ['theta entry th of d/dt zeta1_1 depends on zeta1_2']
        """
        dae = self.dae
        names = self.zeta_names + self.eta_names
        nc = len(names)
        pts = self.sample_states() if states is None else [np.asarray(s, float) for s in states]
        worst: dict[tuple, tuple[float, tuple]] = {}
        for x in pts:
            Jinv = np.linalg.inv(self._num["J"](x))
            grads_t, grads_w = [], []
            for k in range(dae.n):
                e = np.zeros(dae.n)
                e[k] = step
                pp, pw = self.triangular_entries(x + e)
                mp, mw = self.triangular_entries(x - e)
                grads_t.append([(a - b) / (2 * step) for a, b in zip(pp, mp, strict=True)])
                grads_w.append([(a - b) / (2 * step) for a, b in zip(pw, mw, strict=True)])
            pos = 0
            for i, c in enumerate(self.chains):
                for j in range(c.number):
                    allowed = self._allowed(i, j)
                    for kind, grads, syms in (("theta", grads_t, dae.theta),
                                              ("w", grads_w, dae.w)):
                        for q, sym in enumerate(syms):
                            dx = np.array([grads[k][i][j, q] for k in range(dae.n)])
                            dcoord = dx @ Jinv[:, :nc]
                            for col, cname in enumerate(names):
                                if cname in allowed:
                                    continue
                                val = abs(dcoord[col])
                                key = (self.zeta_names[pos + j], kind, str(sym), cname)
                                if val > tol * max(1.0, np.abs(dx).max()) and (
                                        key not in worst or val > worst[key][0]):
                                    worst[key] = (val, tuple(x))
                pos += c.number
        return [TriangularViolation(k[0], k[1], k[2], k[3], v[0], v[1])
                for k, v in sorted(worst.items())]

    @property
    def is_triangular(self) -> bool:
        """True if :meth:`check_triangular` finds no violation."""
        return not self.check_triangular()


def standardize(dae: SemiExplicitDAE | Regularization, point: Mapping | None = None, *,
                structure: str = "level") -> Standardization:
    """Standardize a DAE into the lower-triangular form (Abareghi (2015), Algorithm 3).

    Parameters
    ----------
    dae : SemiExplicitDAE or Regularization
        The system (regularized first with :func:`regularize` if needed).
    point : mapping or array, optional
        Operating point (values of ``x``).  It is projected onto the consistent manifold
        (closest point); the complementary coordinates are chosen there and the rank
        conditions are checked there.  Default: a generic sample point, projected.
    structure : {'level', 'sequential', 'decoupled'}
        Triangular pattern checked by :meth:`Standardization.check_triangular`.

    Returns
    -------
    Standardization

    Raises
    ------
    SingularDecouplingError
        If the decoupling matrix is not square, or singular generically or at the point.
    RankDropError
        If ``H`` is singular (the closed loop is not regular) or the output and hidden
        constraint differentials are dependent at the point (Lemma 1).

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2, x3, z, u = sp.symbols("x1 x2 x3 z u")
    >>> dae = SemiExplicitDAE([x1, x2, x3], [z], [x2, x3 + z, -x3 + u + x1*z],
    ...                       [z - x2 + u], u=[u], y=[x1])
    >>> std = standardize(dae, point=[0.0, 0.0, 0.0])
    >>> std.characteristic_numbers, list(std.zeta), list(std.eta)
    ([2], [x1, x2], [x3])
    >>> sp.simplify(std.alpha[0]), sp.simplify(std.beta[0, 0])
    (x2 + x3, -1)
    """
    if not isinstance(dae, Regularization):
        check_dae(dae, "a SemiExplicitDAE or a Regularization")
    if structure not in _STRUCTURES:
        raise InvalidValueError(f"structure must be one of {_STRUCTURES}; got {structure!r}")
    reg = dae if isinstance(dae, Regularization) else regularize(dae, point=point)
    R = reg.regular
    M = R.h.shape[0]
    if M == 0:
        raise ValueError("the DAE has no outputs y = h(x) to standardize")
    if point is None:
        guess = sampler_for(R).values[0]
    else:
        p = as_point(R, point)
        guess = np.array([p[s] for s in R.x])
    x0 = reg.consistent_state(guess) if reg.hidden_constraints.shape[0] else guess
    pt = dict(zip(R.x, x0.tolist(), strict=True))
    sampler = sampler_for(R, pt)
    chains = [characteristic_number(R, R.h[i], rows=list(range(R.m)), sampler=sampler,
                                    label=f"output {R.output_names[i]} = {R.h[i]}")
              for i in range(M)]
    D = sp.Matrix.vstack(*[c.last_row for c in chains], R.E) if R.m else sp.Matrix.vstack(
        *[c.last_row for c in chains])
    nxi = len(R.u) + len(R.z)
    if D.shape != (nxi, nxi):
        raise SingularDecouplingError(
            f"the decoupling matrix [a_1; ...; a_{M}; E] is {D.shape[0]}x{D.shape[1]}: it must "
            f"be square ({M} outputs + {R.m} algebraic equations = {len(R.u)} inputs + "
            f"{len(R.z)} algebraic variables)")
    if sampler.rank(D, "the decoupling matrix") < nxi:
        raise SingularDecouplingError(
            "the decoupling matrix is singular at every sample point (Assumption 1 of "
            "Algorithm 3 fails)")
    sampler.check_rank_at_point(D, nxi, "the decoupling matrix", error=SingularDecouplingError)
    if R.z:
        if sampler.rank(R.H, "H of the regular algebraic equation") < len(R.z):
            raise RankDropError(
                "H of the regular algebraic equation is singular generically: with the "
                "regular feedback the algebraic variables are not determined")
        sampler.check_rank_at_point(R.H, len(R.z), "H of the regular algebraic equation")
    coords = sp.Matrix.vstack(*[sp.Matrix(c.functions) for c in chains])
    if reg.hidden_constraints.shape[0]:
        coords = coords.col_join(reg.hidden_constraints)
    J0 = lambdify_matrix(coords.jacobian(sp.Matrix(R.x)), [list(R.x)])(x0)
    if numeric_rank(J0) < J0.shape[0]:
        raise RankDropError(
            f"the differentials of the output functions and hidden constraints are dependent "
            f"at the point {format_point(pt)} (rank {numeric_rank(J0)} < {J0.shape[0]}); "
            "Lemma 1 of Algorithm 3 fails there")
    k = R.n - J0.shape[0]
    eta_idx: list[int] = []
    if k > 0:
        null = scipy.linalg.null_space(J0)
        _, _, piv = scipy.linalg.qr(null.T, pivoting=True)
        eta_idx = sorted(int(i) for i in piv[:k])
    return Standardization(reg, chains, D, eta_idx, pt, structure)
