"""Generalized characteristic number of a function under the algebraic equation.

Abareghi (2015), Section 2.2.1, Algorithm 1.  For the DAE

    x' = f + g u + p z + phi theta + psi w,    0 = F + G u + H z + Phi theta + Psi w

and a function ``lam(x)``, set ``lam_0 = lam``.  At step ``k`` the time derivative is

    d/dt lam_k = L_f lam_k + [L_g lam_k, L_p lam_k] (u, z) + L_phi lam_k theta + L_psi lam_k w.

If the row ``a_k = [L_g lam_k, L_p lam_k]`` lies in the row space of ``E = [G, H]`` (constant
rank), write ``a_k = c_k(x) E`` and use the algebraic equation to eliminate ``(u, z)``:

    d/dt lam_k = lam_(k+1) + phi_k theta + psi_k w,
    lam_(k+1) = L_f lam_k - c_k F,  phi_k = L_phi lam_k - c_k Phi,  psi_k = L_psi lam_k - c_k Psi.

Otherwise the algorithm stops and the generalized characteristic number is ``rho = k + 1``; the
last derivative involves the unknowns through ``a_(rho-1)``.  The functions ``lam_k`` are free
of ``theta`` and ``w`` by construction as long as ``lam`` is (the thesis's Assumption 1 is
checked for the input ``lam``); the coefficients ``phi_k, psi_k`` are returned so that callers
can require them to vanish (hidden constraints, Algorithm 2) or keep them (outputs, Algorithm 3).

When ``E`` does not have full row rank, a maximal set of generically independent rows is used
(the combination ``c_k`` is then unique).  A finite characteristic number never exceeds ``n``
(the differentials ``d lam_0, ..., d lam_(rho-1)`` are independent), so the algorithm reports an
infinite number after ``n`` steps.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import sympy as sp

from adaptctl.analysis.dae.linalg import Sampler, lambdify_matrix
from adaptctl.analysis.dae.model import SemiExplicitDAE
from adaptctl.analysis.dae.points import as_point, sampler_for
from adaptctl.analysis.errors import DAEAssumptionError, InfiniteCharacteristicNumber

__all__ = ["CharacteristicNumber", "characteristic_number"]


@dataclass
class CharacteristicNumber:
    """Result of Algorithm 1 (Abareghi (2015), Section 2.2.1).

    Attributes
    ----------
    number : int
        The generalized characteristic number ``rho``.
    functions : list of sympy.Expr
        ``lam_0, ..., lam_(rho-1)`` (functions of ``x``).
    multipliers : list of sympy.Matrix
        ``c_0, ..., c_(rho-2)``: rows with ``[L_g lam_k, L_p lam_k] = c_k E_rows``.
    theta_coeffs, w_coeffs : list of sympy.Matrix
        Rows ``phi_k``, ``psi_k`` (``k < rho - 1``) with ``d/dt lam_k = lam_(k+1) + phi_k theta +
        psi_k w`` along solutions.
    last_drift : sympy.Expr
        ``L_f lam_(rho-1)``.
    last_row : sympy.Matrix
        ``[L_g lam_(rho-1), L_p lam_(rho-1)]``, the coefficient of ``(u, z)`` in the last
        derivative (not in the row space of ``E``).
    last_theta, last_w : sympy.Matrix
        ``L_phi lam_(rho-1)``, ``L_psi lam_(rho-1)``.
    rows : list of int
        Indices of the algebraic-equation rows used for the elimination.
    """

    number: int
    functions: list
    multipliers: list
    theta_coeffs: list
    w_coeffs: list
    last_drift: sp.Expr
    last_row: sp.Matrix
    last_theta: sp.Matrix
    last_w: sp.Matrix
    rows: list = field(default_factory=list)

    def __int__(self) -> int:
        return self.number

    def lambdify(self, dae: SemiExplicitDAE):
        """Numeric ``x -> [lam_0(x), ..., lam_(rho-1)(x)]``.

        Examples
        --------
        >>> import sympy as sp
        >>> x1, x2, u = sp.symbols("x1 x2 u")
        >>> dae = SemiExplicitDAE([x1, x2], [], [x2, -x1 + u], [], u=[u])
        >>> characteristic_number(dae, x1**2).lambdify(dae)([3.0, 2.0]).tolist()
        [9.0, 12.0]
        """
        fun = lambdify_matrix(sp.Matrix(self.functions), [list(dae.x)])
        return lambda x: fun(x).ravel()

    def last_equation(self, dae: SemiExplicitDAE) -> sp.Expr:
        """``d/dt lam_(rho-1)`` as an expression in ``x, u, z, theta, w``.

        Examples
        --------
        >>> import sympy as sp
        >>> x1, x2, u = sp.symbols("x1 x2 u")
        >>> dae = SemiExplicitDAE([x1, x2], [], [x2, -x1 + u], [], u=[u])
        >>> characteristic_number(dae, x1).last_equation(dae)
        u - x1
        """
        xi = sp.Matrix(dae.u + dae.z)
        expr = self.last_drift + (self.last_row * xi)[0] if xi.shape[0] else self.last_drift
        if dae.theta:
            expr += (self.last_theta * sp.Matrix(dae.theta))[0]
        if dae.w:
            expr += (self.last_w * sp.Matrix(dae.w))[0]
        return expr


def _lie_row(dae: SemiExplicitDAE, grad: sp.Matrix, field_: sp.Matrix) -> sp.Matrix:
    if field_.shape[1] == 0:
        return sp.zeros(1, 0)
    return grad * field_


def characteristic_number(
    dae: SemiExplicitDAE,
    lam,
    point: Mapping | None = None,
    *,
    rows: list[int] | None = None,
    sampler: Sampler | None = None,
    label: str | None = None,
) -> CharacteristicNumber:
    """Generalized characteristic number of ``lam(x)`` under the algebraic equation.

    Abareghi (2015), Algorithm 1 (Section 2.2.1).

    Parameters
    ----------
    dae : SemiExplicitDAE
        The system.
    lam : sympy expression
        A function of the differential variables ``x``.
    point : mapping or array, optional
        Operating point (values of ``x``); rank decisions are re-checked there.
    rows : list of int, optional
        Algebraic-equation rows to use (default: a maximal generically independent set).
    sampler : Sampler, optional
        Sample points for generic-rank decisions (internal reuse).
    label : str, optional
        Name of ``lam`` in error messages.

    Returns
    -------
    CharacteristicNumber

    Raises
    ------
    DAEAssumptionError
        If ``lam`` depends on ``theta`` or ``w`` (Assumption 1).
    InfiniteCharacteristicNumber
        If no derivative up to order ``n`` involves ``(u, z)`` beyond the algebraic equation.
    RankDropError
        If the membership test changes between points (non-constant rank).

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2, z, u = sp.symbols("x1 x2 z u")
    >>> dae = SemiExplicitDAE([x1, x2], [z], [x2, z + u], [z - x1], u=[u])
    >>> cn = characteristic_number(dae, x1)
    >>> cn.number, cn.functions, cn.last_row
    (2, [x1, x2], Matrix([[1, 1]]))
    """
    label = label or f"lambda = {lam}"
    lam = sp.sympify(lam)
    bad = lam.free_symbols & set(dae.theta + dae.w)
    if bad:
        raise DAEAssumptionError(
            f"{label} depends on {', '.join(sorted(map(str, bad)))}: Algorithm 1 needs "
            "functions free of the unknown parameters and disturbances (Assumption 1)")
    bad = lam.free_symbols - set(dae.x)
    if bad:
        raise ValueError(f"{label} depends on {', '.join(sorted(map(str, bad)))}; it must be "
                         "a function of x only")
    if sampler is None:
        sampler = sampler_for(dae, as_point(dae, point))
    if rows is None:
        rows = sampler.independent_rows(dae.E, "[G, H]") if dae.m else []
    E = dae.E.extract(rows, list(range(dae.E.shape[1]))) if rows else sp.zeros(
        0, dae.E.shape[1])
    F = dae.F.extract(rows, [0]) if rows else sp.zeros(0, 1)
    Phi = dae.Phi.extract(rows, list(range(len(dae.theta)))) if rows else sp.zeros(
        0, len(dae.theta))
    Psi = dae.Psi.extract(rows, list(range(len(dae.w)))) if rows else sp.zeros(0, len(dae.w))
    X = sp.Matrix(dae.x)
    funcs, mults, thetas, ws = [lam], [], [], []
    for k in range(dae.n + 1):
        lk = funcs[-1]
        grad = sp.Matrix([lk]).jacobian(X)
        a = _lie_row(dae, grad, dae.g).row_join(_lie_row(dae, grad, dae.p))
        lf = (grad * dae.f)[0]
        lphi = _lie_row(dae, grad, dae.phi)
        lpsi = _lie_row(dae, grad, dae.psi)
        c = sampler.row_combination(a, E, f"{label}, step {k}") if a.shape[1] else sp.zeros(
            1, E.shape[0])
        if c is None:
            sampler.check_rank_at_point(
                E.col_join(a), E.shape[0] + 1,
                f"{label}: [E; coefficient of (u, z) in d/dt lam_{k}]")
            return CharacteristicNumber(k + 1, funcs, mults, thetas, ws, lf, a, lphi, lpsi,
                                        list(rows))
        if k == dae.n:
            break
        nxt = lf - (c * F)[0] if F.shape[0] else lf
        mults.append(c)
        thetas.append(lphi - c * Phi if Phi.shape[0] else lphi)
        ws.append(lpsi - c * Psi if Psi.shape[0] else lpsi)
        funcs.append(nxt)
    raise InfiniteCharacteristicNumber(
        f"{label}: no time derivative up to order {dae.n} involves (u, z) outside the "
        "algebraic equation; the generalized characteristic number is infinite")
