"""Five-bar (2-DOF planar parallel) robot of Abareghi (2015), Chapter 4.

Geometry
--------
Two motors sit on a horizontal base at ``(0, 0)`` and ``(d, 0)`` in a vertical plane (gravity
``-g`` along the second axis).  The left arm has the active joint ``q1`` (absolute angle of link 1)
and the passive joint ``q3`` (angle of link 3 *relative to* link 1); the right arm has the active
``q2`` (link 2) and the passive ``q4`` (link 4 relative to link 2).  Links 3 and 4 meet at the end
effector, which is the closed-chain constraint, Abareghi (2015), eqs. (4-2)-(4-4)::

    Phi(q) = [ l1 cos q1 + l3 cos(q1+q3) - d - l2 cos q2 - l4 cos(q2+q4),
               l1 sin q1 + l3 sin(q1+q3)     - l2 sin q2 - l4 sin(q2+q4) ] = 0.

Dynamics
--------
Each arm is a two-link serial arm.  With the ten base parameters (eq. (4-1) and the list below it)

``Theta = [I1 + m1 lc1^2 + m3 l1^2, I2 + m2 lc2^2 + m4 l2^2, I3 + m3 lc3^2, I4 + m4 lc4^2,
m3 l1 lc3, m4 l2 lc4, g (m1 lc1 + m3 l1), g (m2 lc2 + m4 l2), g m3 lc3, g m4 lc4]``

the dynamics in ``q = [q1, q2, q3, q4]`` read ``M(q) q'' + C(q, q') q' + G(q) = tau + Phi_q^T lam
+ d`` with ``tau = [tau1, tau2, 0, 0]``, ``lam`` the two Lagrange multipliers (the algebraic
variables of the DAE) and ``d`` a disturbance torque on every joint.  For the left arm (the right
arm follows with 1->2, 3->4, 5->6, 7->8, 9->10)::

    M11 = T1 + T3 + 2 T5 cos q3,  M13 = M31 = T3 + T5 cos q3,  M33 = T3,
    h = T5 sin q3:  C11 = -h q3',  C13 = -h (q1' + q3'),  C31 = h q1',  C33 = 0,
    G1 = T7 cos q1 + T9 cos(q1 + q3),  G3 = T9 cos(q1 + q3).

``M' - 2 C`` is skew-symmetric.

Reduced model
-------------
The passive angles follow from the active ones in closed form as the intersection of two circles
(eqs. (4-13)-(4-14)): with elbows ``A = l1 (cos q1, sin q1)`` and ``B = (d, 0) + l2 (cos q2,
sin q2)`` the end effector is ``P = A + a e + b h n``, ``e = (B - A)/|B - A|``, ``n`` the unit
normal to the left of ``e``, ``a = (l3^2 - l4^2 + |B - A|^2) / (2 |B - A|)``, ``h = sqrt(l3^2 -
a^2)`` and the branch ``b = +1`` (the working mode of the thesis's poses: the end effector lies to
the left of the ray from the left to the right elbow).  Velocities follow from ``Phi_q q' = 0``
(eqs. (4-7), (4-15)-(4-16)): ``q' = W q_a'`` with ``W = [I; -Phi_p^-1 Phi_a]``, and
``Wdot = [0; -Phi_p^-1 (Phi_a' + Phi_p' W_p)]``.  Premultiplying the dynamics by ``W^T``
eliminates the multipliers because ``Phi_q W = 0``::

    M_r q_a'' + C_r q_a' + G_r = tau_a + W^T d,
    M_r = W^T M W,  C_r = W^T (M Wdot + C W),  G_r = W^T G,

which is linear in ``Theta``: ``M_r a + C_r b + G_r = Y(q_a, q_a', a, b) Theta`` with
``Y = W^T Y_4(q, q', W a + Wdot b, W b)`` and ``Y_4`` the regressor of the four-joint model
(``M A + C(q, q') B + G = Y_4 Theta``).  ``M_r' - 2 C_r = W'^T M W - W^T M W' + W^T (M' - 2C) W``
is skew-symmetric too.  ``det Phi_p = l3 l4 sin(q1 + q3 - q2 - q4)``: the reduced model is
singular where links 3 and 4 are aligned, which every function here detects and reports with a
``ValueError``.

Parameters
----------
Table 4-1 of the thesis (column assignment reconstructed so that the thesis's initial estimate
``Theta(0)`` equals the nominal values rounded and the thesis's poses close the loop).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import control
import numpy as np
from numpy.typing import ArrayLike

from analysis.errors import SingularConfigurationError

if TYPE_CHECKING:
    from analysis.dae import SemiExplicitDAE

__all__ = [
    "FiveBarParameters",
    "FiveBarModel",
    "THETA0_THESIS",
    "Q0_THESIS",
    "QD_THESIS",
    "FIVE_BAR_STATES",
    "FIVE_BAR_INPUTS",
    "FIVE_BAR_OUTPUTS",
    "five_bar_robot",
    "five_bar_dae",
    "constraint",
    "constraint_jacobian",
    "constraint_jacobian_rate",
    "passive_angles",
    "full_state",
    "inertia_matrix",
    "coriolis_matrix",
    "gravity_vector",
    "velocity_map",
    "velocity_map_rate",
    "reduced_dynamics",
    "reduced_terms",
    "RobotTerms",
    "full_regressor",
    "regressor",
]

#: Thesis initial estimate of Theta, Abareghi (2015), Section 4.6.
THETA0_THESIS = np.array([0.08, 0.08, 0.02, 0.02, 0.03, 0.03, 1.8, 1.8, 0.6, 0.6])
#: Thesis initial pose (q1, q2, q3, q4) in rad (Section 4.6; q3, q4 closed to 1e-4 deg).
Q0_THESIS = np.deg2rad([0.0, 0.0, 62.5568, 117.4432])
#: Thesis desired pose (only q1, q2 are commanded).
QD_THESIS = np.deg2rad([90.0, 90.0, -27.44, 27.44])

FIVE_BAR_STATES = ("q1", "q2", "dq1", "dq2")
FIVE_BAR_INPUTS = ("tau1", "tau2", "d1", "d2", "d3", "d4")
FIVE_BAR_OUTPUTS = ("q1", "q2", "q3", "q4", "dq1", "dq2", "dq3", "dq4")

#: |sin(q1 + q3 - q2 - q4)| below this is treated as links 3 and 4 aligned.
SINGULAR_TOL = 1e-6


def _positive_vector(value: ArrayLike, name: str, length: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (length,):
        raise ValueError(f"{name} must have length {length}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be finite and positive, got {arr.tolist()}")
    return arr


@dataclass(frozen=True)
class FiveBarParameters:
    """Link parameters of the five-bar robot, Abareghi (2015), Table 4-1.

    Attributes
    ----------
    m, l, lc, inertia : tuple of 4 floats
        Mass (kg), length (m), distance from the lower joint to the centre of mass (m) and
        inertia about the centre of mass (kg m^2) of links 1..4.
    d : float
        Distance between the motor shafts (m).
    g : float
        Gravitational acceleration (m/s^2).

    Examples
    --------
    >>> p = FiveBarParameters()
    >>> np.round(p.theta, 4)
    array([0.0804, 0.0804, 0.0232, 0.0232, 0.028 , 0.028 , 1.7894, 1.7894,
           0.5975, 0.5975])
    """

    m: tuple[float, ...] = (0.1950, 0.1950, 0.2538, 0.2538)
    l: tuple[float, ...] = (0.4600, 0.4600, 0.4600, 0.4600)
    lc: tuple[float, ...] = (0.3367, 0.3367, 0.2400, 0.2400)
    inertia: tuple[float, ...] = (4.5667e-3, 4.5667e-3, 8.626e-3, 8.626e-3)
    d: float = 0.4240
    g: float = 9.81

    def __post_init__(self) -> None:
        for name in ("m", "l", "lc", "inertia"):
            arr = _positive_vector(getattr(self, name), name, 4)
            object.__setattr__(self, name, tuple(float(v) for v in arr))
        for name in ("d", "g"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and positive, got {value}")

    @property
    def theta(self) -> np.ndarray:
        """The ten base parameters Theta (eq. (4-1)), shape (10,)."""
        m1, m2, m3, m4 = self.m
        l1, l2, _, _ = self.l
        c1, c2, c3, c4 = self.lc
        i1, i2, i3, i4 = self.inertia
        g = self.g
        return np.array([
            i1 + m1 * c1**2 + m3 * l1**2,
            i2 + m2 * c2**2 + m4 * l2**2,
            i3 + m3 * c3**2,
            i4 + m4 * c4**2,
            m3 * l1 * c3,
            m4 * l2 * c4,
            g * (m1 * c1 + m3 * l1),
            g * (m2 * c2 + m4 * l2),
            g * m3 * c3,
            g * m4 * c4,
        ])


_DEFAULT_PARAMS: FiveBarParameters | None = None


def _params(params: FiveBarParameters | None) -> FiveBarParameters:
    global _DEFAULT_PARAMS
    if params is None:
        if _DEFAULT_PARAMS is None:  # immutable (frozen) Table 4-1 values, built once
            _DEFAULT_PARAMS = FiveBarParameters()
        return _DEFAULT_PARAMS
    if not isinstance(params, FiveBarParameters):
        raise ValueError(f"params must be a FiveBarParameters, got {type(params).__name__}")
    return params


def _theta(theta: ArrayLike | None, params: FiveBarParameters | None) -> np.ndarray:
    if theta is None:
        return _params(params).theta
    arr = np.asarray(theta, dtype=float)
    if arr.shape != (10,):
        raise ValueError(f"theta must have length 10, got shape {arr.shape}")
    return arr


def _q4(q: ArrayLike) -> np.ndarray:
    arr = np.asarray(q, dtype=float)
    if arr.shape != (4,):
        raise ValueError(f"q must have length 4 (q1, q2, q3, q4), got shape {arr.shape}")
    return arr


# --------------------------------------------------------------------------- kinematics


def constraint(q: ArrayLike, params: FiveBarParameters | None = None) -> np.ndarray:
    """Loop-closure residual Phi(q), Abareghi (2015), eqs. (4-3)-(4-4).

    Examples
    --------
    >>> bool(np.all(np.abs(constraint(Q0_THESIS)) < 1e-6))
    True
    """
    p = _params(params)
    q1, q2, q3, q4 = _q4(q)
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
        ``q3`` (relative to link 1) and ``q4`` (relative to link 2), wrapped to (-pi, pi].

    Raises
    ------
    SingularConfigurationError
        If the loop cannot close or links 3 and 4 are aligned (the circles are tangent).

    Examples
    --------
    >>> np.round(np.rad2deg(passive_angles(np.deg2rad([0.0, 0.0]))), 4)
    array([ 62.5568, 117.4432])
    """
    p = _params(params)
    qa = np.asarray(qa, dtype=float)
    if qa.shape != (2,):
        raise ValueError(f"qa must have length 2 (q1, q2), got shape {qa.shape}")
    if branch not in (1, -1):
        raise ValueError(f"branch must be 1 or -1, got {branch!r}")
    return np.array(_passive(float(qa[0]), float(qa[1]), p, branch))


def _passive(q1: float, q2: float, p: FiveBarParameters, branch: int) -> tuple[float, float]:
    """:func:`passive_angles` on Python floats (no validation of ``branch``): the hot path."""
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


def _check_regular(q: np.ndarray, params: FiveBarParameters) -> float:
    l3, l4 = params.l[2], params.l[3]
    s = float(np.sin(q[0] + q[2] - q[1] - q[3]))
    if abs(s) < SINGULAR_TOL:
        raise SingularConfigurationError(
            f"links 3 and 4 are aligned at q={q.tolist()} (sin(q1+q3-q2-q4) = {s:.3g}): "
            "Phi_p is singular and the reduced model is undefined"
        )
    return l3 * l4 * s


def velocity_map(q: ArrayLike, params: FiveBarParameters | None = None) -> np.ndarray:
    """W = dq/dq_a = [I; -Phi_p^-1 Phi_a] (4 x 2), eqs. (4-15)-(4-16).

    Raises
    ------
    SingularConfigurationError
        If links 3 and 4 are aligned.

    Examples
    --------
    >>> W = velocity_map(Q0_THESIS)
    >>> bool(np.allclose(constraint_jacobian(Q0_THESIS) @ W, 0.0))
    True
    """
    p = _params(params)
    q = _q4(q)
    _check_regular(q, p)
    jac = constraint_jacobian(q, p)
    wp = -np.linalg.solve(jac[:, 2:], jac[:, :2])
    return np.vstack([np.eye(2), wp])


def velocity_map_rate(
    q: ArrayLike, dq: ArrayLike, params: FiveBarParameters | None = None
) -> np.ndarray:
    """Time derivative of W along the motion (4 x 2), eqs. (4-17)-(4-18).

    Examples
    --------
    >>> velocity_map_rate(Q0_THESIS, np.zeros(4)).shape
    (4, 2)
    """
    p = _params(params)
    q = _q4(q)
    _check_regular(q, p)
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


# --------------------------------------------------------------------------- dynamics


def inertia_matrix(q: ArrayLike, theta: ArrayLike | None = None) -> np.ndarray:
    """Inertia matrix M(q) (4 x 4) of eq. (4-1), linear in Theta.

    Examples
    --------
    >>> bool(np.all(np.linalg.eigvalsh(inertia_matrix(Q0_THESIS)) > 0))
    True
    """
    t = _theta(theta, None)
    q = _q4(q)
    mat = np.zeros((4, 4))
    for a, p, k in ((0, 2, 0), (1, 3, 1)):  # (active, passive, parameter offset)
        c = np.cos(q[p])
        mat[a, a] = t[k] + t[k + 2] + 2 * t[k + 4] * c
        mat[a, p] = mat[p, a] = t[k + 2] + t[k + 4] * c
        mat[p, p] = t[k + 2]
    return mat


def coriolis_matrix(q: ArrayLike, dq: ArrayLike, theta: ArrayLike | None = None) -> np.ndarray:
    """Coriolis/centrifugal matrix C(q, q') (4 x 4) of eq. (4-1); M' - 2C is skew-symmetric.

    Examples
    --------
    >>> float(np.abs(coriolis_matrix(Q0_THESIS, np.zeros(4))).max())
    0.0
    """
    t = _theta(theta, None)
    q = _q4(q)
    dq = _q4(dq)
    mat = np.zeros((4, 4))
    for a, p, k in ((0, 2, 0), (1, 3, 1)):
        h = t[k + 4] * np.sin(q[p])
        mat[a, a] = -h * dq[p]
        mat[a, p] = -h * (dq[a] + dq[p])
        mat[p, a] = h * dq[a]
    return mat


def gravity_vector(q: ArrayLike, theta: ArrayLike | None = None) -> np.ndarray:
    """Gravity torques G(q) (4,) of eq. (4-1).

    Examples
    --------
    >>> np.round(gravity_vector(np.zeros(4)), 4)
    array([2.3869, 2.3869, 0.5975, 0.5975])
    """
    t = _theta(theta, None)
    q = _q4(q)
    vec = np.zeros(4)
    for a, p, k in ((0, 2, 0), (1, 3, 1)):
        ct = np.cos(q[a] + q[p])
        vec[a] = t[k + 6] * np.cos(q[a]) + t[k + 8] * ct
        vec[p] = t[k + 8] * ct
    return vec


def full_regressor(q: ArrayLike, dq: ArrayLike, acc: ArrayLike, vel: ArrayLike) -> np.ndarray:
    """Regressor Y_4 (4 x 10) with ``M(q) acc + C(q, dq) vel + G(q) = Y_4 Theta``.

    Examples
    --------
    >>> q, dq, a, b = Q0_THESIS, np.ones(4), np.ones(4), np.ones(4)
    >>> lhs = inertia_matrix(q) @ a + coriolis_matrix(q, dq) @ b + gravity_vector(q)
    >>> theta = FiveBarParameters().theta
    >>> bool(np.allclose(full_regressor(q, dq, a, b) @ theta, lhs))
    True
    """
    q, dq, acc, vel = (_q4(v) for v in (q, dq, acc, vel))
    y = np.zeros((4, 10))
    for a, p, k in ((0, 2, 0), (1, 3, 1)):
        c, s = np.cos(q[p]), np.sin(q[p])
        ct = np.cos(q[a] + q[p])
        y[a, k] = acc[a]
        y[a, k + 2] = acc[a] + acc[p]
        y[a, k + 4] = (2 * c * acc[a] + c * acc[p] - s * dq[p] * vel[a]
                       - s * (dq[a] + dq[p]) * vel[p])
        y[a, k + 6] = np.cos(q[a])
        y[a, k + 8] = ct
        y[p, k + 2] = acc[a] + acc[p]
        y[p, k + 4] = c * acc[a] + s * dq[a] * vel[a]
        y[p, k + 8] = ct
    return y


def reduced_dynamics(
    q: ArrayLike,
    dqa: ArrayLike,
    theta: ArrayLike | None = None,
    params: FiveBarParameters | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Reduced model ``M_r q_a'' + C_r q_a' + G_r = tau_a + W^T d`` in the active coordinates.

    Parameters
    ----------
    q : array_like, shape (4,)
        Full (loop-closing) configuration.
    dqa : array_like, shape (2,)
        Active velocities.
    theta : array_like, shape (10,), optional
        Base parameters (default: those of ``params``).
    params : FiveBarParameters, optional

    Returns
    -------
    M_r, C_r, G_r, W : ndarray
        (2 x 2), (2 x 2), (2,), (4 x 2).

    Examples
    --------
    >>> Mr, Cr, Gr, W = reduced_dynamics(Q0_THESIS, [0.0, 0.0])
    >>> bool(np.allclose(Mr, Mr.T)), bool(np.all(np.linalg.eigvalsh(Mr) > 0))
    (True, True)
    """
    p = _params(params)
    t = _theta(theta, p)
    q = _q4(q)
    dqa = np.asarray(dqa, dtype=float)
    W = velocity_map(q, p)
    dq = W @ dqa
    Wd = velocity_map_rate(q, dq, p)
    M = inertia_matrix(q, t)
    C = coriolis_matrix(q, dq, t)
    return W.T @ M @ W, W.T @ (M @ Wd + C @ W), W.T @ gravity_vector(q, t), W


def regressor(
    q: ArrayLike,
    dqa: ArrayLike,
    a: ArrayLike,
    b: ArrayLike,
    params: FiveBarParameters | None = None,
) -> np.ndarray:
    """Reduced regressor Y (2 x 10): ``M_r a + C_r(q, q_a') b + G_r = Y Theta``.

    ``Y = W^T Y_4(q, W q_a', W a + Wdot b, W b)`` (see the module docstring).

    Examples
    --------
    >>> q = Q0_THESIS
    >>> Mr, Cr, Gr, _ = reduced_dynamics(q, [0.3, -0.2])
    >>> Y = regressor(q, [0.3, -0.2], [1.0, 2.0], [0.5, 0.1])
    >>> lhs = Mr @ [1.0, 2.0] + Cr @ [0.5, 0.1] + Gr
    >>> bool(np.allclose(Y @ FiveBarParameters().theta, lhs))
    True
    """
    p = _params(params)
    q = _q4(q)
    W = velocity_map(q, p)
    dq = W @ np.asarray(dqa, dtype=float)
    Wd = velocity_map_rate(q, dq, p)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return W.T @ full_regressor(q, dq, W @ a + Wd @ b, W @ b)


# --------------------------------------------------------------------------- systems


def five_bar_robot(
    params: FiveBarParameters | None = None,
    name: str = "five_bar",
    branch: int = 1,
) -> control.NonlinearIOSystem:
    """Five-bar robot as a ``NonlinearIOSystem`` in the active coordinates (Abareghi (2015), Ch. 4).

    The reduced model ``M_r q_a'' + C_r q_a' + G_r = tau_a + W^T d`` (module docstring) with the
    passive angles computed in closed form at every evaluation, so the position constraint holds
    to round-off and the velocity constraint ``Phi_q q' = 0`` by construction.

    Parameters
    ----------
    params : FiveBarParameters, optional
        Link parameters (default: Table 4-1).  The true ``Theta`` is ``params.theta``.
    name : str, default "five_bar"
    branch : {1, -1}
        Working mode of the passive angles (see :func:`passive_angles`).

    Returns
    -------
    control.NonlinearIOSystem
        States ``q1, q2, dq1, dq2``; inputs ``tau1, tau2`` (motor torques) and ``d1..d4``
        (disturbance torques on the four joints); outputs ``q1..q4, dq1..dq4``.

    Raises
    ------
    ValueError
        If ``branch`` is not 1 or -1.
    SingularConfigurationError
        During simulation, if the motion reaches a pose with links 3 and 4 aligned.

    Examples
    --------
    >>> robot = five_bar_robot()
    >>> robot.nstates, robot.ninputs, robot.noutputs
    (4, 6, 8)
    >>> x0 = [0.0, 0.0, 0.0, 0.0]
    >>> np.round(np.rad2deg(robot.output(0.0, x0, np.zeros(6))[2:4]), 3)
    array([ 62.557, 117.443])
    """
    p = _params(params)
    if branch not in (1, -1):
        raise ValueError(f"branch must be 1 or -1, got {branch!r}")
    theta = p.theta

    constants = (*theta.tolist(), *p.l)
    terms, velocities = _terms_function(), _velocity_function()

    def updfcn(t, x, u, prm):
        q1, q2, w1, w2 = np.asarray(x, dtype=float).tolist()
        d = np.asarray(u, dtype=float).tolist()
        q = (q1, q2, *_passive(q1, q2, p, branch))
        f = terms(*q, w1, w2, 0.0, 0.0, 0.0, 0.0, *constants)
        wp = f[_TERMS["W_p"]]
        m11, m12, m21, m22 = f[_TERMS["M_r"]]
        c11, c12, c21, c22 = f[_TERMS["C_r"]]
        g1, g2 = f[_TERMS["G_r"]]
        # M_r q_a'' = tau + W^T d - C_r q_a' - G_r, with W^T d = d_a + W_p^T d_p
        r1 = d[0] + d[2] + wp[0] * d[4] + wp[2] * d[5] - c11 * w1 - c12 * w2 - g1
        r2 = d[1] + d[3] + wp[1] * d[4] + wp[3] * d[5] - c21 * w1 - c22 * w2 - g2
        det = m11 * m22 - m12 * m21
        return np.array([w1, w2, (m22 * r1 - m12 * r2) / det, (m11 * r2 - m21 * r1) / det])

    def outfcn(t, x, u, prm):
        q1, q2, w1, w2 = np.asarray(x, dtype=float).tolist()
        q3, q4 = _passive(q1, q2, p, branch)
        wp = velocities(q1, q2, q3, q4, *p.l)
        return np.array([q1, q2, q3, q4, w1, w2, wp[0] * w1 + wp[1] * w2,
                         wp[2] * w1 + wp[3] * w2])

    return control.nlsys(
        updfcn, outfcn, name=name, states=list(FIVE_BAR_STATES),
        inputs=list(FIVE_BAR_INPUTS), outputs=list(FIVE_BAR_OUTPUTS),
    )


def five_bar_dae(params: FiveBarParameters | None = None) -> SemiExplicitDAE:
    """The full five-bar DAE (index 3) as an ``analysis.dae.SemiExplicitDAE``.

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
    import sympy as sp

    from analysis.dae import SemiExplicitDAE  # noqa: F811 - runtime import of the toolkit

    p = _params(params)
    t = [float(v) for v in p.theta]
    l1, l2, l3, l4 = p.l
    q = sp.symbols("q1:5", real=True)
    dq = sp.symbols("dq1:5", real=True)
    lam = sp.symbols("lam1:3", real=True)
    tau = sp.symbols("tau1:3", real=True)
    dist = sp.symbols("d1:5", real=True)
    phi = sp.Matrix([
        l1 * sp.cos(q[0]) + l3 * sp.cos(q[0] + q[2]) - p.d - l2 * sp.cos(q[1])
        - l4 * sp.cos(q[1] + q[3]),
        l1 * sp.sin(q[0]) + l3 * sp.sin(q[0] + q[2]) - l2 * sp.sin(q[1]) - l4 * sp.sin(q[1] + q[3]),
    ])
    jac = phi.jacobian(sp.Matrix(q))
    force = sp.Matrix([tau[0], tau[1], 0, 0]) + jac.T * sp.Matrix(lam) + sp.Matrix(dist)
    acc = [sp.Integer(0)] * 4
    for a, j, k in ((0, 2, 0), (1, 3, 1)):
        c = sp.cos(q[j])
        m11, m13, m33 = t[k] + t[k + 2] + 2 * t[k + 4] * c, t[k + 2] + t[k + 4] * c, t[k + 2]
        h = t[k + 4] * sp.sin(q[j])
        ct = sp.cos(q[a] + q[j])
        # f = tau + Phi_q^T lam + d - C dq - G for the two joints of this arm
        fa = force[a] + h * dq[j] * dq[a] + h * (dq[a] + dq[j]) * dq[j] \
            - t[k + 6] * sp.cos(q[a]) - t[k + 8] * ct
        fj = force[j] - h * dq[a] ** 2 - t[k + 8] * ct
        det = m11 * m33 - m13**2
        acc[a] = (m33 * fa - m13 * fj) / det
        acc[j] = (m11 * fj - m13 * fa) / det
    return SemiExplicitDAE(
        list(q) + list(dq), list(lam), list(dq) + acc, list(phi), u=list(tau),
        y=[q[0], q[1], dq[0], dq[1]], w=list(dist), name="five_bar_dae",
        output_names=["q1", "q2", "dq1", "dq2"],
    )


class RobotTerms(NamedTuple):
    """Kinematic and dynamic terms of the reduced model at one state (see :func:`reduced_terms`).

    ``Mr``, ``Cr``, ``Gr`` are ``None`` when no parameters were given.
    """

    q: np.ndarray
    dq: np.ndarray
    W: np.ndarray
    Wdot: np.ndarray
    Y: np.ndarray
    Mr: np.ndarray | None
    Cr: np.ndarray | None
    Gr: np.ndarray | None


def reduced_terms(
    q: ArrayLike,
    dqa: ArrayLike,
    a: ArrayLike,
    b: ArrayLike,
    theta: ArrayLike | None = None,
    params: FiveBarParameters | None = None,
) -> RobotTerms:
    """Everything the reduced model and its controllers need at one state, in one pass.

    Equivalent to :func:`velocity_map`, :func:`velocity_map_rate`, :func:`regressor` and (with
    ``theta``) :func:`reduced_dynamics`, evaluated by one lambdified closed-form function
    (compiled once per process); this is the fast path used in simulation.

    Examples
    --------
    >>> q = Q0_THESIS
    >>> t = reduced_terms(q, [0.3, -0.2], [1.0, 2.0], [0.5, 0.1], FiveBarParameters().theta)
    >>> bool(np.allclose(t.Y, regressor(q, [0.3, -0.2], [1.0, 2.0], [0.5, 0.1])))
    True
    >>> bool(np.allclose(t.Mr, reduced_dynamics(q, [0.3, -0.2])[0]))
    True
    """
    p = _params(params)
    q = _q4(q)
    if abs(math.sin(q[0] + q[2] - q[1] - q[3])) < SINGULAR_TOL:
        _check_regular(q, p)
    dqa = np.asarray(dqa, dtype=float)
    t = (0.0,) * 10 if theta is None else _theta(theta, p).tolist()
    f = _terms_function()(*q.tolist(), *dqa.tolist(), *np.asarray(a, float).tolist(),
                          *np.asarray(b, float).tolist(), *t, *p.l)
    # one buffer: W = [I; W_p], Wdot = [0; Wdot_p], then Y, M_r, C_r, G_r
    flat = np.array([1.0, 0.0, 0.0, 1.0, *f[0:4], 0.0, 0.0, 0.0, 0.0, *f[4:]])
    W, Wd = flat[0:8].reshape(4, 2), flat[8:16].reshape(4, 2)
    Y = flat[16:36].reshape(2, 10)
    dq = W @ dqa
    if theta is None:
        return RobotTerms(q, dq, W, Wd, Y, None, None, None)
    return RobotTerms(q, dq, W, Wd, Y, flat[36:40].reshape(2, 2), flat[40:44].reshape(2, 2),
                      flat[44:46])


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
    import sympy as sp

    args, out = _symbolic_terms()
    return sp.lambdify(args, out, modules="math", cse=True)


@functools.lru_cache(maxsize=1)
def _velocity_function():
    """Lambdified ``W_p`` (4 values, row-major) from ``(q1..q4, l1..l4)``."""
    import sympy as sp

    args, out = _symbolic_terms()
    return sp.lambdify((*args[_Q_ARGS], *args[_L_ARGS]), out[_TERMS["W_p"]], modules="math",
                       cse=True)


@functools.lru_cache(maxsize=1)
def _symbolic_terms():
    """Closed-form ``W_p``, ``Wdot_p``, ``Y``, ``M_r``, ``C_r``, ``G_r`` as sympy expressions.

    Built from the same formulas as the reference functions above (``Phi_p^-1`` by its
    adjugate, ``Wdot`` by the chain rule).
    """
    import sympy as sp

    q = sp.symbols("q1:5")
    w = sp.Matrix(sp.symbols("w1:3"))
    a = sp.Matrix(sp.symbols("a1:3"))
    b = sp.Matrix(sp.symbols("b1:3"))
    th = sp.symbols("th1:11")
    l1, l2, l3, l4 = ls = sp.symbols("l1:5")
    phi = sp.Matrix([
        l1 * sp.cos(q[0]) + l3 * sp.cos(q[0] + q[2]) - l2 * sp.cos(q[1]) - l4 * sp.cos(q[1] + q[3]),
        l1 * sp.sin(q[0]) + l3 * sp.sin(q[0] + q[2]) - l2 * sp.sin(q[1]) - l4 * sp.sin(q[1] + q[3]),
    ])
    jac = phi.jacobian(q)
    jac_a, jac_p = jac[:, :2], jac[:, 2:]
    det = l3 * l4 * sp.sin(q[0] + q[2] - q[1] - q[3])
    inv = jac_p.adjugate() / det
    wp = -inv * jac_a
    W = sp.Matrix.vstack(sp.eye(2), wp)
    dq = W * w
    rate = sum((jac.diff(q[k]) * dq[k] for k in range(4)), sp.zeros(2, 4))
    wpd = -inv * (rate[:, :2] + rate[:, 2:] * wp)
    Wd = sp.Matrix.vstack(sp.zeros(2, 2), wpd)

    M = sp.zeros(4, 4)
    C = sp.zeros(4, 4)
    G = sp.zeros(4, 1)
    for i, j, k in ((0, 2, 0), (1, 3, 1)):
        c = sp.cos(q[j])
        M[i, i] = th[k] + th[k + 2] + 2 * th[k + 4] * c
        M[i, j] = M[j, i] = th[k + 2] + th[k + 4] * c
        M[j, j] = th[k + 2]
        h = th[k + 4] * sp.sin(q[j])
        C[i, i] = -h * dq[j]
        C[i, j] = -h * (dq[i] + dq[j])
        C[j, i] = h * dq[i]
        G[i] = th[k + 6] * sp.cos(q[i]) + th[k + 8] * sp.cos(q[i] + q[j])
        G[j] = th[k + 8] * sp.cos(q[i] + q[j])
    lhs = W.T * (M * (W * a + Wd * b) + C * (W * b) + G)
    Y = lhs.jacobian(th)  # lhs is linear in Theta: Y Theta = lhs
    Mr = W.T * M * W
    Cr = W.T * (M * Wd + C * W)
    Gr = W.T * G
    out = list(wp) + list(wpd) + list(Y) + list(Mr) + list(Cr) + list(Gr)
    return (*q, *w, *a, *b, *th, *ls), out


class FiveBarModel:
    """The five-bar robot as a reduced constrained-robot model (known kinematics, unknown Theta).

    The interface the robot controllers of :mod:`mrac.robot_control` use: the kinematics are
    known exactly, the dynamics only through the regressor ``Y`` (linear in ``Theta``).

    Parameters
    ----------
    params : FiveBarParameters, optional
        Link parameters (default: Table 4-1); only the lengths and ``d`` enter the kinematics.
    branch : {1, -1}
        Working mode (see :func:`passive_angles`).

    Examples
    --------
    >>> model = FiveBarModel()
    >>> model.n_active, model.n_joints, model.n_params
    (2, 4, 10)
    >>> bool(np.allclose(model.full_configuration([0.0, 0.0]), Q0_THESIS, atol=1e-5))
    True
    """

    n_active = 2
    n_joints = 4
    n_params = 10
    #: default initial estimate of Theta (Abareghi (2015), Section 4.6)
    theta0 = THETA0_THESIS

    def __init__(self, params: FiveBarParameters | None = None, branch: int = 1) -> None:
        self.params = _params(params)
        if branch not in (1, -1):
            raise ValueError(f"branch must be 1 or -1, got {branch!r}")
        self.branch = branch

    def full_configuration(self, qa: ArrayLike) -> np.ndarray:
        """``q`` (4,) from the active angles (closed form)."""
        qa = np.asarray(qa, dtype=float)
        if qa.shape != (2,):
            raise ValueError(f"qa must have length 2 (q1, q2), got shape {qa.shape}")
        q1, q2 = qa.tolist()
        return np.array([q1, q2, *_passive(q1, q2, self.params, self.branch)])

    def velocity_map(self, q: ArrayLike) -> np.ndarray:
        """``W(q)`` (4 x 2)."""
        return velocity_map(q, self.params)

    def regressor(self, q: ArrayLike, dqa: ArrayLike, a: ArrayLike, b: ArrayLike) -> np.ndarray:
        """``Y(q, q_a', a, b)`` (2 x 10) with ``M_r a + C_r b + G_r = Y Theta``."""
        return regressor(q, dqa, a, b, self.params)

    def reduced_dynamics(
        self, q: ArrayLike, dqa: ArrayLike, theta: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(M_r, C_r, G_r, W)`` at the true parameters ``theta``."""
        return reduced_dynamics(q, dqa, theta, self.params)

    def terms(
        self, qa: ArrayLike, dqa: ArrayLike, a: ArrayLike, b: ArrayLike,
        theta: ArrayLike | None = None,
    ) -> RobotTerms:
        """:func:`reduced_terms` at the active state ``(qa, dqa)`` (passive angles closed form)."""
        return reduced_terms(self.full_configuration(qa), dqa, a, b, theta, self.params)
