"""Kinematics of the five-bar robot: loop closure, passive joints and the velocity map.

Two motors sit on a horizontal base at ``(0, 0)`` and ``(d, 0)`` in a vertical plane (gravity
``-g`` along the second axis).  The left arm has the active joint ``q1`` (absolute angle of link 1)
and the passive joint ``q3`` (angle of link 3 *relative to* link 1); the right arm has the active
``q2`` (link 2) and the passive ``q4`` (link 4 relative to link 2).  Links 3 and 4 meet at the end
effector, which is the closed-chain constraint, Abareghi (2015), eqs. (4-2)-(4-4)::

    Phi(q) = [ l1 cos q1 + l3 cos(q1+q3) - d - l2 cos q2 - l4 cos(q2+q4),
               l1 sin q1 + l3 sin(q1+q3)     - l2 sin q2 - l4 sin(q2+q4) ] = 0.

The passive angles follow from the active ones in closed form as the intersection of two circles
(eqs. (4-13)-(4-14)): with elbows ``A = l1 (cos q1, sin q1)`` and ``B = (d, 0) + l2 (cos q2,
sin q2)`` the end effector is ``P = A + a e + b h n``, ``e = (B - A)/|B - A|``, ``n`` the unit
normal to the left of ``e``, ``a = (l3^2 - l4^2 + |B - A|^2) / (2 |B - A|)``, ``h = sqrt(l3^2 -
a^2)`` and the branch ``b = +1`` (the working mode of the thesis's poses: the end effector lies to
the left of the ray from the left to the right elbow).  Velocities follow from ``Phi_q q' = 0``
(eqs. (4-7), (4-15)-(4-16)): ``q' = W q_a'`` with ``W = [I; -Phi_p^-1 Phi_a]``, and
``Wdot = [0; -Phi_p^-1 (Phi_a' + Phi_p' W_p)]``.  ``det Phi_p = l3 l4 sin(q1 + q3 - q2 - q4)``:
the velocity map is singular where links 3 and 4 are aligned, which every function here detects
and reports with a :class:`~adaptctl.analysis.errors.SingularConfigurationError`.

The functions here are hand-written numeric code (the fast path); the single symbolic statement
of ``Phi`` is :func:`adaptctl.plants.five_bar.symbolic.symbolic_constraint`, against which they are
tested.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError, SingularConfigurationError
from adaptctl.plants.five_bar.parameters import FiveBarParameters, _branch, _params, _q4, _qa

__all__ = [
    "constraint",
    "constraint_jacobian",
    "constraint_jacobian_rate",
    "passive_angles",
    "full_state",
    "velocity_map",
    "velocity_map_rate",
]

#: |sin(q1 + q3 - q2 - q4)| below this is treated as links 3 and 4 aligned.
SINGULAR_TOL = 1e-6



def constraint(q: ArrayLike, params: FiveBarParameters | None = None) -> np.ndarray:
    """Loop-closure residual Phi(q), Abareghi (2015), eqs. (4-3)-(4-4).

    Examples
    --------
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
    >>> bool(np.all(np.abs(constraint(Q0_THESIS)) < 1e-6))
    True
    """
    p = _params(params)
    q = _q4(q)
    if not np.all(np.isfinite(q)):
        raise InvalidValueError(f"q must be finite, got {q.tolist()}")
    q1, q2, q3, q4 = q
    l1, l2, l3, l4 = p.l
    return np.array([
        l1 * np.cos(q1) + l3 * np.cos(q1 + q3) - p.d - l2 * np.cos(q2) - l4 * np.cos(q2 + q4),
        l1 * np.sin(q1) + l3 * np.sin(q1 + q3) - l2 * np.sin(q2) - l4 * np.sin(q2 + q4),
    ])


def constraint_jacobian(q: ArrayLike, params: FiveBarParameters | None = None) -> np.ndarray:
    """Phi_q = dPhi/dq (2 x 4), eqs. (4-7)-(4-9).

    Examples
    --------
    >>> constraint_jacobian(np.zeros(4)).shape
    (2, 4)
    """
    p = _params(params)
    q1, q2, q3, q4 = _q4(q)
    l1, l2, l3, l4 = p.l
    s1, c1, s13, c13 = np.sin(q1), np.cos(q1), np.sin(q1 + q3), np.cos(q1 + q3)
    s2, c2, s24, c24 = np.sin(q2), np.cos(q2), np.sin(q2 + q4), np.cos(q2 + q4)
    return np.array([
        [-l1 * s1 - l3 * s13, l2 * s2 + l4 * s24, -l3 * s13, l4 * s24],
        [l1 * c1 + l3 * c13, -l2 * c2 - l4 * c24, l3 * c13, -l4 * c24],
    ])


def constraint_jacobian_rate(
    q: ArrayLike, dq: ArrayLike, params: FiveBarParameters | None = None
) -> np.ndarray:
    """Time derivative of Phi_q along the motion (2 x 4), eqs. (4-10)-(4-12).

    Examples
    --------
    >>> float(np.abs(constraint_jacobian_rate(np.zeros(4), np.zeros(4))).max())
    0.0
    """
    p = _params(params)
    q1, q2, q3, q4 = _q4(q)
    w1, w2, w3, w4 = _q4(dq)
    l1, l2, l3, l4 = p.l
    s1, c1, s13, c13 = np.sin(q1), np.cos(q1), np.sin(q1 + q3), np.cos(q1 + q3)
    s2, c2, s24, c24 = np.sin(q2), np.cos(q2), np.sin(q2 + q4), np.cos(q2 + q4)
    w13, w24 = w1 + w3, w2 + w4
    return np.array([
        [-l1 * c1 * w1 - l3 * c13 * w13, l2 * c2 * w2 + l4 * c24 * w24,
         -l3 * c13 * w13, l4 * c24 * w24],
        [-l1 * s1 * w1 - l3 * s13 * w13, l2 * s2 * w2 + l4 * s24 * w24,
         -l3 * s13 * w13, l4 * s24 * w24],
    ])


def _angles(*q: float) -> tuple[float, ...]:
    """Joint angles as the closed-form terms of :mod:`~adaptctl.plants.five_bar.symbolic` take
    them: an infinite angle as NaN.

    The terms are lambdified with ``math`` and hold the angles only in sines and cosines, which
    are NaN at +-inf in numpy and in the numba kernels but raise ``ValueError`` in ``math``; a
    non-finite angle (a diverging simulation) then gives NaN wherever a term depends on it.

    Examples
    --------
    >>> _angles(0.5, float("inf"), float("nan"))
    (0.5, nan, nan)
    """
    return tuple(a if math.isfinite(a) else math.nan for a in q)


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def passive_angles(
    qa: ArrayLike, params: FiveBarParameters | None = None, branch: int = 1
) -> np.ndarray:
    """Passive angles (q3, q4) closing the loop, in closed form, eqs. (4-13)-(4-14).

    Parameters
    ----------
    qa : array_like, shape (2,)
        Active angles (q1, q2) in rad.
    params : FiveBarParameters, optional
        Link parameters (default: Table 4-1).
    branch : {1, -1}
        Working mode: ``1`` puts the end effector to the left of the ray from the left elbow to
        the right elbow (the thesis's poses), ``-1`` the mirror solution.

    Returns
    -------
    ndarray, shape (2,)
        ``q3`` (relative to link 1) and ``q4`` (relative to link 2), wrapped to (-pi, pi];
        both NaN if an active angle is not finite (a diverging simulation: the passive angles
        depend on both active ones).

    Raises
    ------
    SingularConfigurationError
        If the loop cannot close or links 3 and 4 are aligned (the circles are tangent).

    Examples
    --------
    >>> np.round(np.rad2deg(passive_angles(np.deg2rad([0.0, 0.0]))), 4)
    array([ 62.5568, 117.4432])
    """
    qa = _qa(qa)
    return np.array(_passive(float(qa[0]), float(qa[1]), _params(params), _branch(branch)))


def _passive(q1: float, q2: float, p: FiveBarParameters, branch: int) -> tuple[float, float]:
    """:func:`passive_angles` on Python floats (no validation of ``branch``): the hot path."""
    if not (math.isfinite(q1) and math.isfinite(q2)):
        # a diverged state: both passive angles depend on both active ones (NaN, as numpy's
        # and numba's cos of +-inf; math.cos raises ValueError there)
        return math.nan, math.nan
    l1, l2, l3, l4 = p.l
    ax, ay = l1 * math.cos(q1), l1 * math.sin(q1)
    bx, by = p.d + l2 * math.cos(q2), l2 * math.sin(q2)
    ex, ey = bx - ax, by - ay
    dist = math.hypot(ex, ey)
    if dist == 0.0:
        raise SingularConfigurationError(
            f"elbows coincide at qa={[q1, q2]}: the passive angles are undetermined"
        )
    a = (l3**2 - l4**2 + dist**2) / (2.0 * dist)
    h2 = l3**2 - a**2
    if h2 < 0:
        raise SingularConfigurationError(
            f"the loop cannot close at qa={[q1, q2]}: elbow distance {dist:.6g} m outside "
            f"[{abs(l3 - l4):.6g}, {l3 + l4:.6g}]"
        )
    h = math.sqrt(h2)
    # sin of the angle between links 3 and 4 is h * dist / (l3 * l4)
    if h * dist / (l3 * l4) < SINGULAR_TOL:
        raise SingularConfigurationError(
            f"links 3 and 4 are aligned at qa={[q1, q2]} "
            f"(|sin(q1+q3-q2-q4)| = {h * dist / (l3 * l4):.3g}): the reduced model is singular"
        )
    ux, uy = ex / dist, ey / dist
    px = ax + a * ux - branch * h * uy
    py = ay + a * uy + branch * h * ux
    q13 = math.atan2(py - ay, px - ax)
    q24 = math.atan2(py - by, px - bx)
    return _wrap(q13 - q1), _wrap(q24 - q2)


def _check_regular(q: np.ndarray) -> None:
    """Raise unless ``det Phi_p = l3 l4 sin(q1 + q3 - q2 - q4)`` is safely nonzero.

    A non-finite angle is not a pose: it passes, and the terms are NaN where they depend on it.
    """
    angle = q[0] + q[2] - q[1] - q[3]
    s = math.sin(angle) if math.isfinite(angle) else math.nan
    if abs(s) < SINGULAR_TOL:
        raise SingularConfigurationError(
            f"links 3 and 4 are aligned at q={q.tolist()} (sin(q1+q3-q2-q4) = {s:.3g}): "
            "Phi_p is singular and the reduced model is undefined"
        )


def velocity_map(q: ArrayLike, params: FiveBarParameters | None = None) -> np.ndarray:
    """W = dq/dq_a = [I; -Phi_p^-1 Phi_a] (4 x 2), eqs. (4-15)-(4-16).

    Raises
    ------
    SingularConfigurationError
        If links 3 and 4 are aligned.

    Examples
    --------
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
    >>> W = velocity_map(Q0_THESIS)
    >>> bool(np.allclose(constraint_jacobian(Q0_THESIS) @ W, 0.0))
    True
    """
    p = _params(params)
    q = _q4(q)
    _check_regular(q)
    jac = constraint_jacobian(q, p)
    wp = -np.linalg.solve(jac[:, 2:], jac[:, :2])
    return np.vstack([np.eye(2), wp])


def velocity_map_rate(
    q: ArrayLike, dq: ArrayLike, params: FiveBarParameters | None = None
) -> np.ndarray:
    """Time derivative of W along the motion (4 x 2), eqs. (4-17)-(4-18).

    Examples
    --------
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
    >>> velocity_map_rate(Q0_THESIS, np.zeros(4)).shape
    (4, 2)
    """
    p = _params(params)
    q = _q4(q)
    _check_regular(q)
    jac = constraint_jacobian(q, p)
    rate = constraint_jacobian_rate(q, dq, p)
    wp = -np.linalg.solve(jac[:, 2:], jac[:, :2])
    wp_dot = -np.linalg.solve(jac[:, 2:], rate[:, :2] + rate[:, 2:] @ wp)
    return np.vstack([np.zeros((2, 2)), wp_dot])


def full_state(
    qa: ArrayLike, dqa: ArrayLike, params: FiveBarParameters | None = None, branch: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Full coordinates ``q`` (4,) and velocities ``q'`` (4,) from the active ones.

    Examples
    --------
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
    >>> q, dq = full_state([0.0, 0.0], [0.0, 0.0])
    >>> bool(np.allclose(q, Q0_THESIS, atol=1e-5)), dq.tolist()
    (True, [0.0, 0.0, 0.0, 0.0])
    """
    p = _params(params)
    qa = np.asarray(qa, dtype=float)
    dqa = np.asarray(dqa, dtype=float)
    if dqa.shape != (2,):
        raise ValueError(f"dqa must have length 2 (dq1, dq2), got shape {dqa.shape}")
    q = np.concatenate([qa, passive_angles(qa, p, branch)])
    return q, velocity_map(q, p) @ dqa


