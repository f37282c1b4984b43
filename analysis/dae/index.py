"""Differential index of a semi-explicit DAE.

The differential index is the number of differentiations of the algebraic equations needed to
obtain an ODE for ``(x, z)`` (Abareghi (2015), Section 2.1.2).  Inputs ``u`` and disturbances
``w`` are treated as given, differentiable functions of time (their derivatives enter as new
symbols ``u__d1``, ``u__d2``, ...), ``theta`` as constants.  The procedure for the semi-explicit
form: take the current algebraic equations (affine in ``z``); if their ``z``-Jacobian has
generic rank ``n_z`` after ``k`` differentiations, ``z`` is an algebraic function of the
remaining quantities and one more differentiation gives ``z'``: the index is ``k + 1``.
Otherwise split the rows into a generically independent set (in ``z``) and the dependent rest,
eliminate ``z`` from the dependent rows with the combination coefficients (these are the hidden
constraints, free of ``z``) and differentiate them, substituting ``x'``.

Note the difference with :func:`adaptctl.analysis.dae.regularize`, which treats ``u`` as an unknown
to be designed (feedback regularization): the index here is the classical one with ``u(t)`` given.
"""

from __future__ import annotations

from collections.abc import Mapping

import sympy as sp

from adaptctl.analysis.dae.linalg import Sampler
from adaptctl.analysis.dae.model import SemiExplicitDAE, check_dae
from adaptctl.analysis.dae.points import as_point, sampler_for
from adaptctl.analysis.errors import IndexUndefinedError

__all__ = ["differential_index"]


def _dsym(s: sp.Symbol, k: int) -> sp.Symbol:
    return s if k == 0 else sp.Symbol(f"{s.name}__d{k}", real=True)


def _time_derivative(expr: sp.Expr, dae: SemiExplicitDAE, order: dict) -> sp.Expr:
    out = sp.S.Zero
    for xi, fi in zip(dae.x, dae.xdot, strict=True):
        d = sp.diff(expr, xi)
        if d != 0:
            out += d * fi
    for s in dae.u + dae.w:
        for k in range(order[s] + 1):
            ds = _dsym(s, k)
            d = sp.diff(expr, ds)
            if d != 0:
                out += d * _dsym(s, k + 1)
                order[s] = max(order[s], k + 1)
    return out


def differential_index(dae: SemiExplicitDAE, point: Mapping | None = None) -> int:
    """Differential index of ``dae`` (``u``, ``w`` given functions of time).

    Parameters
    ----------
    dae : SemiExplicitDAE
        The system.
    point : mapping or array, optional
        Values of ``x`` at which the rank decisions are re-checked (constant-rank assumption).

    Returns
    -------
    int
        ``0`` for an ODE, otherwise the number of differentiations of the algebraic equations
        needed to determine ``z'``.

    Raises
    ------
    IndexUndefinedError
        If the algebraic variables are not determined by the equations (the index is not
        defined) or the index exceeds ``n + 1``.

    Examples
    --------
    Cartesian pendulum:

    >>> import sympy as sp
    >>> px, py, vx, vy, lam = sp.symbols("px py vx vy lam")
    >>> dae = SemiExplicitDAE([px, py, vx, vy], [lam], [vx, vy, -lam*px, -lam*py - 9.81],
    ...                       [px**2 + py**2 - 1])
    >>> differential_index(dae)
    3
    """
    check_dae(dae)
    nz = len(dae.z)
    if dae.m == 0:
        if nz:
            raise IndexUndefinedError(
                f"the DAE has algebraic variables {dae.z} but no algebraic equations (the "
                "index is not defined)")
        return 0
    order = {s: 0 for s in dae.u + dae.w}
    rows = [sp.sympify(r) for r in dae.constraint]
    labels = [f"constraint[{i}]" for i in range(len(rows))]
    zvec = sp.Matrix(dae.z)
    zero_z = dict.fromkeys(dae.z, 0)
    pt = as_point(dae, point)
    for k in range(dae.n + 2):
        syms = list(dae.x) + list(dae.theta)
        for s in dae.u + dae.w:
            syms += [_dsym(s, j) for j in range(order[s] + 1)]
        sampler = Sampler(syms, domain=dae.domain, center=pt)
        if nz == 0:
            Hz = sp.zeros(len(rows), 0)
            indep: list[int] = []
        else:
            Hz = sp.Matrix(rows).jacobian(zvec)
            indep = sampler.independent_rows(Hz, "z-Jacobian of the algebraic equations")
        if len(indep) == nz:
            if pt is not None and nz:
                psampler = sampler_for(dae, pt)
                sub = Hz.extract(indep, list(range(nz)))
                rest = {s: sp.Float(0.5) for s in syms if s not in set(dae.x)}
                psampler.check_rank_at_point(
                    sub.xreplace(rest), nz,
                    f"z-Jacobian of {', '.join(labels[i] for i in indep)}")
            return k + 1
        dep = [i for i in range(len(rows)) if i not in indep]
        basis = Hz.extract(indep, list(range(nz))) if indep else sp.zeros(0, nz)
        new_rows, new_labels = [rows[i] for i in indep], [labels[i] for i in indep]
        for j in dep:
            if indep:
                c = sampler.row_combination(Hz[j, :], basis, labels[j])
                hidden = rows[j] - (c * sp.Matrix([rows[i] for i in indep]))[0]
            else:
                hidden = rows[j]
            hidden = hidden.xreplace(zero_z)
            if sampler.is_zero(sp.Matrix([hidden]), f"hidden constraint from {labels[j]}"):
                continue
            new_rows.append(_time_derivative(hidden, dae, order))
            new_labels.append(f"d/dt({labels[j]})")
        if len(new_rows) == len(indep):
            raise IndexUndefinedError(
                f"the algebraic variables {tuple(dae.z)} are not determined: the z-Jacobian of "
                f"the algebraic equations has generic rank {len(indep)} < {nz} and no hidden "
                "constraint remains to differentiate (the index is not defined)")
        rows, labels = new_rows, new_labels
    raise IndexUndefinedError(
        f"the differential index exceeds n + 1 = {dae.n + 1}; the DAE is ill-posed")
