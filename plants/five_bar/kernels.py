"""numba kernels of the five-bar robot: :func:`five_bar_robot`'s update and output, the terms of
:class:`~adaptctl.plants.five_bar.FiveBarModel` for the compiled robot controllers.

The closed-form reduced terms (``W_p``, ``Wdot_p``, ``Y``, ``M_r``, ``C_r``, ``G_r`` of
:func:`adaptctl.plants.five_bar.symbolic._symbolic_terms`, the expressions the Python path
lambdifies) are compiled by :func:`adaptctl.analysis.simulation.sympy_kernels.keyed_sympy_function`,
keyed by the source of :mod:`adaptctl.plants.five_bar.symbolic`; the passive angles (Abareghi
(2015), eqs. (4-13)-(4-14)) are :func:`adaptctl.plants.five_bar.kinematics._passive` written for
numba.

A kernel cannot raise :class:`~adaptctl.analysis.errors.SingularConfigurationError` with its
message: where the Python functions raise it (the loop cannot close, links 3 and 4 aligned) the
kernels return NaN in every entry, and the numba engine evaluates the block's Python function
at that point to raise the named error
(:class:`adaptctl.analysis.simulation.numba_codegen.NumbaSystem`). A non-finite angle is not
such a pose but a diverging simulation: there the kernels, like the Python functions, give NaN
exactly where a value depends on it (the rates stay copies of the state).
"""

from __future__ import annotations

import functools
import inspect
import math

import numpy as np
from numba import njit

from adaptctl.analysis.simulation.kernels import Kernel, pack_params
from adaptctl.analysis.simulation.numba_params import matrix, scalar, vector
from adaptctl.analysis.simulation.sympy_kernels import keyed_sympy_function
from adaptctl.plants.five_bar import symbolic
from adaptctl.plants.five_bar.kinematics import SINGULAR_TOL
from adaptctl.plants.five_bar.parameters import FiveBarParameters

__all__ = ["MODEL_TERMS_WORK", "five_bar_kernel", "model_terms", "model_terms_into",
           "model_terms_params", "passive", "terms"]


@functools.lru_cache(maxsize=1)
def _terms_key() -> str:
    return inspect.getsource(symbolic)


def _build_terms():
    args, out = symbolic._symbolic_terms()
    groups = [list(args[0:4]), list(args[4:6]), list(args[6:8]), list(args[8:10]),
              list(args[10:20]), list(args[20:24])]
    return groups, out


def _build_velocities():
    args, out = symbolic._symbolic_terms()
    return [list(args[0:4]), list(args[20:24])], out[symbolic._TERMS["W_p"]]


#: ``terms(q, w, a, b, theta, l)``: the 38 values of :func:`adaptctl.plants.five_bar.symbolic.
#: _terms_function` (``W_p, Wdot_p, Y, M_r, C_r, G_r``, row-major), compiled.
terms = keyed_sympy_function(_build_terms, "five_bar_terms", _terms_key())
#: ``velocities(q, l)``: ``W_p`` (row-major), compiled.
velocities = keyed_sympy_function(_build_velocities, "five_bar_velocities", _terms_key())


@njit(cache=True)
def _wrap(angle):
    return math.atan2(math.sin(angle), math.cos(angle))


@njit(cache=True)
def passive(q1, q2, lengths, d, branch):
    """Passive angles ``(q3, q4)`` closing the loop, or NaN where the Python function raises.

    :func:`adaptctl.plants.five_bar.kinematics._passive` (eqs. (4-13)-(4-14)) operation for
    operation.
    """
    if not (math.isfinite(q1) and math.isfinite(q2)):
        return np.nan, np.nan                    # a diverged state, not a refused pose
    l1, l2, l3, l4 = lengths[0], lengths[1], lengths[2], lengths[3]
    ax, ay = l1 * math.cos(q1), l1 * math.sin(q1)
    bx, by = d + l2 * math.cos(q2), l2 * math.sin(q2)
    ex, ey = bx - ax, by - ay
    dist = math.hypot(ex, ey)
    if dist == 0.0:
        return np.nan, np.nan
    a = (l3**2 - l4**2 + dist**2) / (2.0 * dist)
    h2 = l3**2 - a**2
    if h2 < 0:
        return np.nan, np.nan
    h = math.sqrt(h2)
    if h * dist / (l3 * l4) < SINGULAR_TOL:
        return np.nan, np.nan
    ux, uy = ex / dist, ey / dist
    px = ax + a * ux - branch * h * uy
    py = ay + a * uy + branch * h * ux
    q13 = math.atan2(py - ay, px - ax)
    q24 = math.atan2(py - by, px - bx)
    return _wrap(q13 - q1), _wrap(q24 - q2)


# --------------------------------------------------------------------------------------------
# the robot as a block (five_bar_robot): p = pack_params(theta, l, d, branch, B)
# --------------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _refused(q1, q2, q3):
    """Whether the pose ``(q1, q2)`` is one the Python functions refuse with a
    :class:`~adaptctl.analysis.errors.SingularConfigurationError`: finite angles whose passive
    angle is NaN (a non-finite angle is a diverged state, whose NaN propagates)."""
    return q3 != q3 and math.isfinite(q1) and math.isfinite(q2)


@njit(cache=True)
def robot_update(t, x, u, p):
    """``M_r q_a'' = tau + W^T B d - C_r q_a' - G_r`` (:func:`five_bar_robot`'s ``updfcn``)."""
    theta, lengths, B = vector(p, 0), vector(p, 1), matrix(p, 4)
    q1, q2, w1, w2 = x[0], x[1], x[2], x[3]
    dx = np.empty(4)
    q3, q4 = passive(q1, q2, lengths, scalar(p, 2), scalar(p, 3))
    if _refused(q1, q2, q3):
        dx[:] = np.nan
        return dx
    q = np.array([q1, q2, q3, q4])
    zero = np.zeros(2)
    f = terms(q, np.array([w1, w2]), zero, zero, theta, lengths)
    d = np.zeros(4)                              # joint torques B d
    for i in range(4):
        for j in range(B.shape[1]):
            d[i] += B[i, j] * u[2 + j]
    r1 = u[0] + d[0] + f[0] * d[2] + f[2] * d[3] - f[32] * w1 - f[33] * w2 - f[36]
    r2 = u[1] + d[1] + f[1] * d[2] + f[3] * d[3] - f[34] * w1 - f[35] * w2 - f[37]
    m11, m12, m21, m22 = f[28], f[29], f[30], f[31]
    det = m11 * m22 - m12 * m21
    dx[0] = w1
    dx[1] = w2
    dx[2] = (m22 * r1 - m12 * r2) / det
    dx[3] = (m11 * r2 - m21 * r1) / det
    return dx


@njit(cache=True)
def robot_output(t, x, u, p):
    """``q1..q4, dq1..dq4`` (:func:`five_bar_robot`'s ``outfcn``)."""
    lengths = vector(p, 1)
    q1, q2, w1, w2 = x[0], x[1], x[2], x[3]
    q3, q4 = passive(q1, q2, lengths, scalar(p, 2), scalar(p, 3))
    y = np.empty(8)
    if _refused(q1, q2, q3):
        y[:] = np.nan
        return y
    wp = velocities(np.array([q1, q2, q3, q4]), lengths)
    y[0], y[1], y[2], y[3], y[4], y[5] = q1, q2, q3, q4, w1, w2
    y[6] = wp[0] * w1 + wp[1] * w2
    y[7] = wp[2] * w1 + wp[3] * w2
    return y


def five_bar_kernel(params: FiveBarParameters, branch: int, B: np.ndarray) -> Kernel:
    """Kernel of :func:`adaptctl.plants.five_bar.five_bar_robot` (link parameters, branch, ``B``).

    Examples
    --------
    >>> k = five_bar_kernel(FiveBarParameters(), 1, np.eye(4))
    >>> x = np.array([0.1, 0.2, 0.3, -0.4])
    >>> from adaptctl.plants.five_bar import five_bar_robot
    >>> u = np.array([1.0, -1.0, 0.1, 0.2, 0.3, 0.4])
    >>> bool(np.allclose(k.update(0.0, x, u, k.params), five_bar_robot().dynamics(0.0, x, u)))
    True
    """
    B = np.asarray(B, dtype=float)
    return Kernel(robot_output, robot_update,
                  pack_params(params.theta, params.l, params.d, float(branch), B),
                  feedthrough=False)


# --------------------------------------------------------------------------------------------
# the model of the robot controllers (FiveBarModel.numba_terms): p = pack_params(l, d, branch)
# --------------------------------------------------------------------------------------------

#: Scratch entries of :func:`model_terms_into` (``q`` and ``W``).
MODEL_TERMS_WORK = 12


@njit(cache=True, inline="always")
def model_terms_into(qa, dqa, a, b, theta, p, w):
    """``(q, W, Y, M_r, C_r, G_r)`` of :meth:`FiveBarModel.terms` (``theta`` zeros: ``M_r,
    C_r, G_r`` of zero parameters), the matrices flat (row-major); all NaN (but ``q_a``) at a
    pose where the Python method raises, NaN where a term depends on a non-finite argument
    otherwise. ``q`` and ``W`` are views of the scratch ``w[:12]`` (:data:`MODEL_TERMS_WORK`),
    the others views of the compiled terms' array."""
    lengths = vector(p, 0)
    q3, q4 = passive(qa[0], qa[1], lengths, scalar(p, 1), scalar(p, 2))
    if q3 == q3 and abs(math.sin(qa[0] + q3 - qa[1] - q4)) < SINGULAR_TOL:
        q3 = q4 = np.nan                         # reduced_terms' _check_regular
    q = w[0:4]
    q[0], q[1], q[2], q[3] = qa[0], qa[1], q3, q4
    f = terms(q, dqa, a, b, theta, lengths)
    W = w[4:12]
    if _refused(qa[0], qa[1], q3):
        f[:] = np.nan
        W[:] = np.nan
    else:
        W[0], W[1], W[2], W[3] = 1.0, 0.0, 0.0, 1.0
        W[4], W[5], W[6], W[7] = f[0], f[1], f[2], f[3]
    return q, W, f[8:28], f[28:32], f[32:36], f[36:38]


@njit(cache=True)
def model_terms(qa, dqa, a, b, theta, p):
    """:func:`model_terms_into` over new arrays, the matrices 2-D."""
    q, W, Y, Mr, Cr, Gr = model_terms_into(qa, dqa, a, b, theta, p, np.empty(MODEL_TERMS_WORK))
    return q, W.reshape((4, 2)), Y.reshape((2, 10)), Mr.reshape((2, 2)), Cr.reshape((2, 2)), Gr


def model_terms_params(params: FiveBarParameters, branch: int) -> np.ndarray:
    """Parameter vector of :func:`model_terms` for a :class:`FiveBarModel`.

    Examples
    --------
    >>> p = model_terms_params(FiveBarParameters(), 1)
    >>> q, W, Y, Mr, Cr, Gr = model_terms(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2),
    ...                                   FiveBarParameters().theta, p)
    >>> from adaptctl.plants.five_bar import FiveBarModel
    >>> bool(np.allclose(Gr, FiveBarModel().terms([0, 0], [0, 0], [0, 0], [0, 0],
    ...                                            FiveBarParameters().theta).Gr))
    True
    """
    return pack_params(params.l, params.d, float(branch))
