"""Numeric (lambdified) forms of the symbolic DAE objects and python-control wrappers."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from adaptctl.analysis.dae.linalg import lambdify_matrix
from adaptctl.analysis.dae.model import SemiExplicitDAE
from adaptctl.analysis.errors import RankDropError

#: Largest step, in the standard coordinates, of the continuation that carries a consistent
#: point to new coordinates (the Python law and the compiled kernel take the same steps).
CONTINUATION_STEP = 0.5

__all__ = ["NumericDAE", "coupled_solve", "parameter_vector", "gauss_newton_project"]


def coupled_solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A^-1 B``, or NaN in every entry if ``A`` or ``B`` is not finite.

    A non-finite value is how a diverging simulation shows; every entry of a dense solve
    depends on every entry of ``A`` and ``B`` (and LAPACK may call a matrix with a NaN
    singular and raise), so the whole solution is NaN.

    Examples
    --------
    >>> coupled_solve(np.array([[2.0, 0.0], [0.0, 4.0]]), np.array([1.0, np.nan])).tolist()
    [nan, nan]
    """
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        return np.full(np.shape(B), np.nan)
    return np.linalg.solve(A, B)


def parameter_vector(dae: SemiExplicitDAE, theta, params: Mapping | None = None) -> np.ndarray:
    """Values of ``dae.theta``: ``params`` (python-control dict keyed by name) over ``theta``."""
    names = dae.parameter_names
    if theta is None:
        base = np.full(len(names), np.nan)
    elif isinstance(theta, Mapping):
        base = np.array([float(theta[n]) if n in theta else np.nan for n in names])
    else:
        base = np.asarray(theta, dtype=float).ravel()
        if base.size != len(names):
            raise ValueError(f"theta has {base.size} values for {len(names)} parameters")
    if params:
        for i, n in enumerate(names):
            if n in params:
                base[i] = float(params[n])
    if np.isnan(base).any():
        missing = [n for n, b in zip(names, base, strict=True) if np.isnan(b)]
        raise ValueError(f"no value given for the parameter(s) {', '.join(missing)}")
    return base


class NumericDAE:
    """Lambdified coefficient matrices of a :class:`SemiExplicitDAE` (all functions of ``x``).

    Examples
    --------
    >>> import sympy as sp
    >>> x, z, u = sp.symbols("x z u")
    >>> num = NumericDAE(SemiExplicitDAE([x], [z], [-x + z], [z - 2*u], u=[u]))
    >>> num.solve_z([1.0], [3.0], [], [])
    array([6.])
    >>> num.xdot([1.0], [3.0], [6.0], [], [])
    array([5.])
    """

    def __init__(self, dae: SemiExplicitDAE, F: sp.Matrix | None = None) -> None:
        self.dae = dae
        X = [list(dae.x)]
        self._f = lambdify_matrix(dae.f, X)
        self._xmats = [lambdify_matrix(m, X) for m in (dae.g, dae.p, dae.phi, dae.psi)]
        self._F = lambdify_matrix(dae.F if F is None else F, X)
        self._cmats = [lambdify_matrix(m, X) for m in (dae.G, dae.H, dae.Phi, dae.Psi)]
        self._h = lambdify_matrix(dae.h, X)
        self.nu, self.nz = len(dae.u), len(dae.z)
        self.ntheta, self.nw = len(dae.theta), len(dae.w)
        # fused forms for the simulation right-hand side: [H | residual at z = 0] and x'
        groups = [list(dae.x), list(dae.u), list(dae.z), list(dae.theta), list(dae.w)]
        no_z = dict.fromkeys(dae.z, 0)
        resid0 = (dae.F if F is None else F) + dae.G * sp.Matrix(dae.u) \
            if dae.u else (dae.F if F is None else F)
        if dae.theta:
            resid0 = resid0 + dae.Phi * sp.Matrix(dae.theta)
        if dae.w:
            resid0 = resid0 + dae.Psi * sp.Matrix(dae.w)
        #: the symbolic forms of the fused functions (for compiled kernels), over ``groups``
        self.groups = groups
        self.H_r0 = dae.H.row_join(sp.Matrix(resid0).xreplace(no_z))
        self._H_r0 = lambdify_matrix(self.H_r0, groups)
        self._xdot_all = lambdify_matrix(dae.xdot, groups)

    @staticmethod
    def _combo(x, mats, vecs):
        out = 0.0
        for fun, v in zip(mats, vecs, strict=True):
            v = np.asarray(v, dtype=float).ravel()
            if v.size:
                out = out + fun(x) @ v
        return out

    def xdot(self, x, u, z, theta, w) -> np.ndarray:
        """``f + g u + p z + phi theta + psi w`` at ``x``.

        An entry made non-finite by a non-finite value is evaluated by the fused form of
        ``x'`` instead (the expressions the compiled kernels evaluate): the products above
        multiply it by structural zeros too, and ``0 * NaN`` would make NaN an entry that does
        not depend on it (``px' = vx`` of a pendulum under a NaN force).
        """
        out = self._f(x).ravel() + self._combo(x, self._xmats, [u, z, theta, w])
        if not np.all(np.isfinite(out)):
            out = np.where(np.isfinite(out), out, self._xdot_all(x, u, z, theta, w).ravel())
        return out

    def residual(self, x, u, z, theta, w) -> np.ndarray:
        """``F + G u + H z + Phi theta + Psi w`` at ``x``."""
        return self._F(x).ravel() + self._combo(x, self._cmats, [u, z, theta, w])

    def solve_z(self, x, u, theta, w) -> np.ndarray:
        """Algebraic variables from the algebraic equation (needs ``H`` square, nonsingular).

        NaN if ``H`` or the rest of the equation is not finite (a diverging simulation; the
        solve couples every entry); an entry of ``F + G u + Phi theta + Psi w`` made
        non-finite by a non-finite value is evaluated by the fused form (as in :meth:`xdot`),
        so that a structural zero of ``G`` does not make ``z`` depend on ``u``.

        Raises
        ------
        RankDropError
            If ``H`` is singular (condition number above ``1e12``) at a finite point.
        """
        if self.nz == 0:
            return np.zeros(0)
        H = self._cmats[1](x)
        if H.shape[0] != H.shape[1]:
            raise ValueError(
                f"H is {H.shape[0]}x{H.shape[1]}: the algebraic variables cannot be solved from "
                "the algebraic equation (regularize the DAE first)")
        rhs = -(self._F(x).ravel() + self._combo(x, [self._cmats[0], self._cmats[2],
                                                      self._cmats[3]], [u, theta, w]))
        if not np.all(np.isfinite(rhs)):
            fused = -self._H_r0(x, u, np.zeros(self.nz), theta, w)[:, self.nz]
            rhs = np.where(np.isfinite(rhs), rhs, fused)
        if not (np.all(np.isfinite(H)) and np.all(np.isfinite(rhs))):
            return coupled_solve(H, rhs)
        cond = np.linalg.cond(H)
        if not np.isfinite(cond) or cond > 1e12:
            raise RankDropError(
                f"H is singular (condition number {cond:.3g}) at x = {np.asarray(x)}")
        return np.linalg.solve(H, rhs)

    def xdot_solved(self, x, u, theta, w) -> np.ndarray:
        """``x'`` with ``z`` solved from the algebraic equation (one evaluation of each part).

        Examples
        --------
        >>> import sympy as sp
        >>> x, z, u = sp.symbols("x z u")
        >>> NumericDAE(SemiExplicitDAE([x], [z], [-x + z], [z - 2*u], u=[u])).xdot_solved(
        ...     [1.0], [3.0], [], [])
        array([5.])
        """
        if self.nz == 0:
            return self._xdot_all(x, u, (), theta, w).ravel()
        Hr = self._H_r0(x, u, np.zeros(self.nz), theta, w)
        H, r0 = Hr[:, :self.nz], Hr[:, self.nz]
        if H.shape[0] != H.shape[1]:
            return self.xdot(x, u, self.solve_z(x, u, theta, w), theta, w)
        if not np.all(np.isfinite(Hr)):
            # a diverged state: z is NaN, and so is x' where it depends on z or on the
            # non-finite value; the divergence check of the simulation reports it
            z = coupled_solve(H, -r0)
        else:
            try:
                z = np.linalg.solve(H, -r0)
            except np.linalg.LinAlgError:
                z = np.full(self.nz, np.nan)
            if not np.all(np.isfinite(z)):
                z = self.solve_z(x, u, theta, w)       # raises with the condition number
        return self._xdot_all(x, u, z, theta, w).ravel()

    def output(self, x) -> np.ndarray:
        return self._h(x).ravel()


def gauss_newton_project(fun, jac, x0: Sequence[float], free: Sequence[int] | None = None,
                         tol: float = 1e-12, maxiter: int = 50) -> np.ndarray:
    """Minimum-norm Gauss-Newton projection of ``x0`` onto ``{x : fun(x) = 0}``.

    Only the coordinates in ``free`` are changed (default: all).
    """
    x = np.array(x0, dtype=float).ravel()
    free = np.arange(x.size) if free is None else np.asarray(list(free), dtype=int)
    for _ in range(maxiter):
        r = np.asarray(fun(x), dtype=float).ravel()
        if r.size == 0 or np.linalg.norm(r, np.inf) <= tol:
            return x
        J = np.asarray(jac(x), dtype=float)[:, free]
        step = None
        if J.shape[0] == J.shape[1]:
            try:
                step = np.linalg.solve(J, r)
            except np.linalg.LinAlgError:
                step = None
        if step is None:
            step, *_ = np.linalg.lstsq(J, r, rcond=None)
        x[free] -= step
    r = np.asarray(fun(x), dtype=float).ravel()
    if np.linalg.norm(r, np.inf) <= 1e3 * tol:
        return x
    raise ValueError(
        f"could not reach the constraint manifold from {np.asarray(x0)} (residual "
        f"{np.linalg.norm(r, np.inf):.3g} after {maxiter} Gauss-Newton steps)")
