"""The symbolic five-bar model: loop-closure constraint, dynamics, closed forms and the DAE.

:func:`symbolic_constraint` is the one symbolic statement of the loop-closure constraint
``Phi(q) = 0`` (Abareghi (2015), eqs. (4-2)-(4-4)) and :func:`symbolic_dynamics` the one of
``M(q)``, ``C(q, q')``, ``G(q)`` (eq. (4-1)); both are written for symbols or numbers alike.  From
them come the full DAE :func:`five_bar_dae` and the closed-form reduced terms that
:func:`adaptctl.plants.five_bar.dynamics.reduced_terms` and
:func:`adaptctl.plants.five_bar.system.five_bar_robot`
evaluate (lambdified once per process).  The hand-written numeric functions of
:mod:`adaptctl.plants.five_bar.kinematics` and :mod:`adaptctl.plants.five_bar.dynamics` state the
same model and are tested against these expressions.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import sympy as sp

from adaptctl.analysis.dae import SemiExplicitDAE
from adaptctl.plants.five_bar.parameters import FiveBarParameters, _params

__all__ = ["symbolic_constraint", "symbolic_dynamics", "five_bar_dae"]


def symbolic_constraint(
    q: Sequence[sp.Expr], lengths: Sequence[sp.Expr | float], d: sp.Expr | float
) -> sp.Matrix:
    """Loop-closure residual ``Phi(q)`` (2 x 1) as a sympy matrix, eqs. (4-2)-(4-4).

    ``Phi = [l1 cos q1 + l3 cos(q1+q3) - d - l2 cos q2 - l4 cos(q2+q4),
    l1 sin q1 + l3 sin(q1+q3) - l2 sin q2 - l4 sin(q2+q4)]``: the end effector reached along the
    left arm minus the one reached along the right arm.  Its Jacobian is
    ``symbolic_constraint(q, lengths, d).jacobian(q)`` (eqs. (4-7)-(4-9)).

    Parameters
    ----------
    q : sequence of 4 sympy expressions
        Joint angles ``q1..q4`` (``q3``, ``q4`` relative to links 1, 2).
    lengths : sequence of 4 sympy expressions or floats
        Link lengths ``l1..l4``.
    d : sympy expression or float
        Distance between the motor shafts.

    Examples
    --------
    >>> q = sp.symbols("q1:5")
    >>> phi = symbolic_constraint(q, sp.symbols("l1:5"), sp.Symbol("d"))
    >>> phi.jacobian(q)[:, 2].T
    Matrix([[-l3*sin(q1 + q3), l3*cos(q1 + q3)]])
    """
    l1, l2, l3, l4 = lengths
    return sp.Matrix([
        l1 * sp.cos(q[0]) + l3 * sp.cos(q[0] + q[2]) - d - l2 * sp.cos(q[1])
        - l4 * sp.cos(q[1] + q[3]),
        l1 * sp.sin(q[0]) + l3 * sp.sin(q[0] + q[2]) - l2 * sp.sin(q[1]) - l4 * sp.sin(q[1] + q[3]),
    ])


def symbolic_dynamics(
    q: Sequence[sp.Expr], dq: Sequence[sp.Expr], theta: Sequence[sp.Expr | float]
) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """``M(q)``, ``C(q, q')`` (4 x 4) and ``G(q)`` (4 x 1) of eq. (4-1) as sympy matrices.

    Parameters
    ----------
    q, dq : sequence of 4 sympy expressions
        Joint angles and velocities.
    theta : sequence of 10 sympy expressions or floats
        Base parameters ``Theta`` (eq. (4-1)).

    Examples
    --------
    >>> q, dq = sp.symbols("q1:5"), sp.symbols("dq1:5")
    >>> M, C, G = symbolic_dynamics(q, dq, sp.symbols("T1:11"))
    >>> M[0, 2], G[2]
    (T3 + T5*cos(q3), T9*cos(q1 + q3))
    """
    M = sp.zeros(4, 4)
    C = sp.zeros(4, 4)
    G = sp.zeros(4, 1)
    for i, j, k in ((0, 2, 0), (1, 3, 1)):  # (active, passive, parameter offset)
        c = sp.cos(q[j])
        M[i, i] = theta[k] + theta[k + 2] + 2 * theta[k + 4] * c
        M[i, j] = M[j, i] = theta[k + 2] + theta[k + 4] * c
        M[j, j] = theta[k + 2]
        h = theta[k + 4] * sp.sin(q[j])
        C[i, i] = -h * dq[j]
        C[i, j] = -h * (dq[i] + dq[j])
        C[j, i] = h * dq[i]
        G[i] = theta[k + 6] * sp.cos(q[i]) + theta[k + 8] * sp.cos(q[i] + q[j])
        G[j] = theta[k + 8] * sp.cos(q[i] + q[j])
    return M, C, G


def five_bar_dae(params: FiveBarParameters | None = None) -> SemiExplicitDAE:
    """The full five-bar DAE (index 3) as an ``adaptctl.analysis.dae.SemiExplicitDAE``.

    Abareghi (2015), eqs. (4-1)-(4-4): differential variables ``q1..q4, dq1..dq4``, algebraic
    variables the Lagrange multipliers ``lam1, lam2``, inputs ``tau1, tau2``, disturbances
    ``d1..d4``, outputs ``q1, q2, dq1, dq2``::

        q' = dq,   dq' = M(q)^-1 (tau + Phi_q(q)^T lam + d - C(q, dq) dq - G(q)),   0 = Phi(q),

    with ``M^-1`` in closed form (``M`` is block diagonal over ``(q1, q3)`` and ``(q2, q4)``),
    so the model is affine in ``(tau, lam, d)`` as the toolkit requires.  ``Theta`` enters with
    the numeric values of ``params`` (it enters ``M^-1`` nonlinearly).

    Examples
    --------
    >>> dae = five_bar_dae()
    >>> len(dae.x), len(dae.z), len(dae.u), len(dae.w)
    (8, 2, 2, 4)
    """
    p = _params(params)
    q = sp.symbols("q1:5", real=True)
    dq = sp.symbols("dq1:5", real=True)
    lam = sp.symbols("lam1:3", real=True)
    tau = sp.symbols("tau1:3", real=True)
    dist = sp.symbols("d1:5", real=True)
    phi = symbolic_constraint(q, p.l, p.d)
    M, C, G = symbolic_dynamics(q, dq, [float(v) for v in p.theta])
    force = (sp.Matrix([tau[0], tau[1], 0, 0]) + phi.jacobian(q).T * sp.Matrix(lam)
             + sp.Matrix(dist) - C * sp.Matrix(dq) - G)
    acc = [sp.Integer(0)] * 4
    for a, j in ((0, 2), (1, 3)):
        det = M[a, a] * M[j, j] - M[a, j] ** 2
        acc[a] = (M[j, j] * force[a] - M[a, j] * force[j]) / det
        acc[j] = (M[a, a] * force[j] - M[a, j] * force[a]) / det
    return SemiExplicitDAE(
        list(q) + list(dq), list(lam), list(dq) + acc, list(phi), u=list(tau),
        y=[q[0], q[1], dq[0], dq[1]], w=list(dist), name="five_bar_dae",
        output_names=["q1", "q2", "dq1", "dq2"],
    )


#: Layout of the list :func:`_terms_function` returns (row-major blocks).
_TERMS = {"W_p": slice(0, 4), "Wdot_p": slice(4, 8), "Y": slice(8, 28), "M_r": slice(28, 32),
          "C_r": slice(32, 36), "G_r": slice(36, 38)}
#: Argument positions of :func:`_terms_function`: q1..q4, w1, w2, a1, a2, b1, b2, th1..th10,
#: l1..l4 (the velocity map needs only the configuration and the link lengths).
_Q_ARGS, _L_ARGS = slice(0, 4), slice(20, 24)


@functools.lru_cache(maxsize=1)
def _terms_function():
    """Lambdify (once per process) closed-form ``W``, ``Wdot``, ``Y``, ``M_r``, ``C_r``, ``G_r``.

    Straight-line ``math`` code with common-subexpression elimination, from
    :func:`_symbolic_terms`; arguments ``(q1..q4, w1, w2, a1, a2, b1, b2, th1..th10, l1..l4)``
    (Python floats), result the list ``W_p, Wdot_p, Y, M_r, C_r, G_r`` (row-major, 38 values).
    """
    args, out = _symbolic_terms()
    return sp.lambdify(args, out, modules="math", cse=True)


@functools.lru_cache(maxsize=1)
def _velocity_function():
    """Lambdified ``W_p`` (4 values, row-major) from ``(q1..q4, l1..l4)``."""
    args, out = _symbolic_terms()
    return sp.lambdify((*args[_Q_ARGS], *args[_L_ARGS]), out[_TERMS["W_p"]], modules="math",
                       cse=True)


@functools.lru_cache(maxsize=1)
def _symbolic_terms():
    """Closed-form ``W_p``, ``Wdot_p``, ``Y``, ``M_r``, ``C_r``, ``G_r`` as sympy expressions.

    From :func:`symbolic_constraint` and :func:`symbolic_dynamics` with symbolic parameters
    (``Phi_p^-1`` by its adjugate over ``det Phi_p = l3 l4 sin(q1 + q3 - q2 - q4)``, ``Wdot`` by
    the chain rule); the shaft distance ``d`` drops out of the Jacobian.
    """
    q = sp.symbols("q1:5")
    w = sp.Matrix(sp.symbols("w1:3"))
    a = sp.Matrix(sp.symbols("a1:3"))
    b = sp.Matrix(sp.symbols("b1:3"))
    th = sp.symbols("th1:11")
    _, _, l3, l4 = ls = sp.symbols("l1:5")
    jac = symbolic_constraint(q, ls, sp.Symbol("d")).jacobian(q)
    jac_a, jac_p = jac[:, :2], jac[:, 2:]
    det = l3 * l4 * sp.sin(q[0] + q[2] - q[1] - q[3])
    inv = jac_p.adjugate() / det
    wp = -inv * jac_a
    W = sp.Matrix.vstack(sp.eye(2), wp)
    dq = W * w
    rate = sum((jac.diff(q[k]) * dq[k] for k in range(4)), sp.zeros(2, 4))
    wpd = -inv * (rate[:, :2] + rate[:, 2:] * wp)
    Wd = sp.Matrix.vstack(sp.zeros(2, 2), wpd)
    M, C, G = symbolic_dynamics(q, dq, th)
    lhs = W.T * (M * (W * a + Wd * b) + C * (W * b) + G)
    Y = lhs.jacobian(th)  # lhs is linear in Theta: Y Theta = lhs
    Mr = W.T * M * W
    Cr = W.T * (M * Wd + C * W)
    Gr = W.T * G
    out = list(wp) + list(wpd) + list(Y) + list(Mr) + list(Cr) + list(Gr)
    return (*q, *w, *a, *b, *th, *ls), out
