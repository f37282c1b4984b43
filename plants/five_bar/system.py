"""The five-bar robot as a python-control ``NonlinearIOSystem`` in the active coordinates."""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.plants.five_bar.kinematics import _angles, _passive
from adaptctl.plants.five_bar.parameters import FiveBarParameters, _branch, _params
from adaptctl.plants.five_bar.symbolic import _TERMS, _terms_function, _velocity_function

__all__ = ["FIVE_BAR_STATES", "FIVE_BAR_INPUTS", "FIVE_BAR_OUTPUTS", "five_bar_robot"]

FIVE_BAR_STATES = ("q1", "q2", "dq1", "dq2")
FIVE_BAR_INPUTS = ("tau1", "tau2", "d1", "d2", "d3", "d4")
FIVE_BAR_OUTPUTS = ("q1", "q2", "q3", "q4", "dq1", "dq2", "dq3", "dq4")


def five_bar_robot(
    params: FiveBarParameters | None = None,
    name: str = "five_bar",
    branch: int = 1,
    disturbance: str | ArrayLike = "all",
) -> control.NonlinearIOSystem:
    """Five-bar robot as a ``NonlinearIOSystem`` in the active coordinates (Abareghi (2015), Ch. 4).

    The reduced model ``M_r q_a'' + C_r q_a' + G_r = tau_a + W^T B d`` (see
    :mod:`adaptctl.plants.five_bar.dynamics`) with the passive angles computed in closed form at
    every evaluation, so the position constraint holds to round-off and the velocity constraint
    ``Phi_q q' = 0`` by construction.

    Parameters
    ----------
    params : FiveBarParameters, optional
        Link parameters (default: Table 4-1).  The true ``Theta`` is ``params.theta``.
    name : str, default "five_bar"
    branch : {1, -1}
        Working mode of the passive angles (see
        :func:`~adaptctl.plants.five_bar.kinematics.passive_angles`).
    disturbance : {"all", "active"} or array_like, default "all"
        Disturbance input matrix ``B`` (4 x m): the joint torques are ``B d``.  ``"all"``
        (``B = I``, a torque on every joint), ``"active"`` (``B = [I; 0]``, the actuated joints
        only: the thesis's ``d = [d1, d2, 0, 0]``), or the matrix.

    Returns
    -------
    control.NonlinearIOSystem
        States ``q1, q2, dq1, dq2``; inputs ``tau1, tau2`` (motor torques) and ``d1..dm``
        (the disturbance channels, ``d1..d4`` on the four joints by default); outputs
        ``q1..q4, dq1..dq4``.

    Raises
    ------
    ValueError
        If ``branch`` is not 1 or -1, or the disturbance matrix is not 4 x m.
    SingularConfigurationError
        During simulation, if the motion reaches a pose with links 3 and 4 aligned.

    Examples
    --------
    >>> robot = five_bar_robot()
    >>> robot.nstates, robot.ninputs, robot.noutputs
    (4, 6, 8)
    >>> five_bar_robot(disturbance="active").input_labels
    ['tau1', 'tau2', 'd1', 'd2']
    >>> x0 = [0.0, 0.0, 0.0, 0.0]
    >>> np.round(np.rad2deg(robot.output(0.0, x0, np.zeros(6))[2:4]), 3)
    array([ 62.557, 117.443])
    """
    p = _params(params)
    branch = _branch(branch)
    B = _disturbance_matrix(disturbance)
    everywhere = B.shape == (4, 4) and np.array_equal(B, np.eye(4))
    constants = (*p.theta.tolist(), *p.l)
    terms, velocities = _terms_function(), _velocity_function()

    def updfcn(t, x, u, prm):
        q1, q2, w1, w2 = np.asarray(x, dtype=float).tolist()
        u = np.asarray(u, dtype=float)
        d = u.tolist() if everywhere else [u[0], u[1], *(B @ u[2:]).tolist()]
        f = terms(*_angles(q1, q2, *_passive(q1, q2, p, branch)), w1, w2, 0.0, 0.0, 0.0, 0.0,
                  *constants)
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
        wp = velocities(*_angles(q1, q2, q3, q4), *p.l)
        return np.array([q1, q2, q3, q4, w1, w2, wp[0] * w1 + wp[1] * w2,
                         wp[2] * w1 + wp[3] * w2])

    sys = control.nlsys(
        updfcn, outfcn, name=name, states=list(FIVE_BAR_STATES),
        inputs=["tau1", "tau2"] + [f"d{k + 1}" for k in range(B.shape[1])],
        outputs=list(FIVE_BAR_OUTPUTS),
    )
    return attach_kernel(sys, lazy_kernel("adaptctl.plants.five_bar.kernels", "five_bar_kernel", p,
                                          branch, B))


def _disturbance_matrix(disturbance: str | ArrayLike) -> np.ndarray:
    if isinstance(disturbance, str):
        if disturbance == "all":
            return np.eye(4)
        if disturbance == "active":
            return np.eye(4, 2)
        raise ValueError(f"disturbance must be 'all', 'active' or a 4 x m matrix, got "
                         f"{disturbance!r}")
    arr = np.asarray(disturbance, dtype=float)
    if arr.ndim != 2 or arr.shape[0] != 4 or arr.shape[1] == 0 or not np.all(np.isfinite(arr)):
        raise ValueError(f"disturbance matrix must be finite with shape (4, m), m >= 1, got "
                         f"{arr.tolist()}")
    return arr

