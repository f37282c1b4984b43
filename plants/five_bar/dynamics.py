"""Dynamics of the five-bar robot: the four-joint model, its reduction and the regressors.

Each arm is a two-link serial arm.  With the ten base parameters (Abareghi (2015), eq. (4-1) and
the list below it)

``Theta = [I1 + m1 lc1^2 + m3 l1^2, I2 + m2 lc2^2 + m4 l2^2, I3 + m3 lc3^2, I4 + m4 lc4^2,
m3 l1 lc3, m4 l2 lc4, g (m1 lc1 + m3 l1), g (m2 lc2 + m4 l2), g m3 lc3, g m4 lc4]``

the dynamics in ``q = [q1, q2, q3, q4]`` read ``M(q) q'' + C(q, q') q' + G(q) = tau + Phi_q^T lam
+ d`` with ``tau = [tau1, tau2, 0, 0]``, ``lam`` the two Lagrange multipliers and ``d`` a
disturbance torque on every joint.  For the left arm (the right arm follows with 1->2, 3->4,
5->6, 7->8, 9->10)::

    M11 = T1 + T3 + 2 T5 cos q3,  M13 = M31 = T3 + T5 cos q3,  M33 = T3,
    h = T5 sin q3:  C11 = -h q3',  C13 = -h (q1' + q3'),  C31 = h q1',  C33 = 0,
    G1 = T7 cos q1 + T9 cos(q1 + q3),  G3 = T9 cos(q1 + q3).

``M' - 2 C`` is skew-symmetric.  Premultiplying the dynamics by ``W^T`` (the velocity map of
:mod:`adaptctl.plants.five_bar.kinematics`) eliminates the multipliers because ``Phi_q W = 0``::

    M_r q_a'' + C_r q_a' + G_r = tau_a + W^T d,
    M_r = W^T M W,  C_r = W^T (M Wdot + C W),  G_r = W^T G,

which is linear in ``Theta``: ``M_r a + C_r b + G_r = Y(q_a, q_a', a, b) Theta`` with
``Y = W^T Y_4(q, q', W a + Wdot b, W b)`` and ``Y_4`` the regressor of the four-joint model
(``M A + C(q, q') B + G = Y_4 Theta``).  ``M_r' - 2 C_r = W'^T M W - W^T M W' + W^T (M' - 2C) W``
is skew-symmetric too.  The reduced model is singular where links 3 and 4 are aligned.

The functions here are the numeric reference implementation; :func:`reduced_terms` evaluates the
same quantities from the closed form of :mod:`adaptctl.plants.five_bar.symbolic` (the fast path).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from adaptctl.plants.five_bar.kinematics import (
    _angles,
    _check_regular,
    velocity_map,
    velocity_map_rate,
)
from adaptctl.plants.five_bar.parameters import FiveBarParameters, _params, _q4, _theta
from adaptctl.plants.five_bar.symbolic import _terms_function

__all__ = [
    "inertia_matrix",
    "coriolis_matrix",
    "gravity_vector",
    "full_regressor",
    "reduced_dynamics",
    "regressor",
    "RobotTerms",
    "reduced_terms",
]


def inertia_matrix(q: ArrayLike, theta: ArrayLike | None = None) -> np.ndarray:
    """Inertia matrix M(q) (4 x 4) of eq. (4-1), linear in Theta.

    Examples
    --------
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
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
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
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
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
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
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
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
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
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
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
    >>> q = Q0_THESIS
    >>> t = reduced_terms(q, [0.3, -0.2], [1.0, 2.0], [0.5, 0.1], FiveBarParameters().theta)
    >>> bool(np.allclose(t.Y, regressor(q, [0.3, -0.2], [1.0, 2.0], [0.5, 0.1])))
    True
    >>> bool(np.allclose(t.Mr, reduced_dynamics(q, [0.3, -0.2])[0]))
    True
    """
    p = _params(params)
    q = _q4(q)
    _check_regular(q)
    dqa = np.asarray(dqa, dtype=float)
    t = (0.0,) * 10 if theta is None else _theta(theta, p).tolist()
    f = _terms_function()(*_angles(*q.tolist()), *dqa.tolist(), *np.asarray(a, float).tolist(),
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


