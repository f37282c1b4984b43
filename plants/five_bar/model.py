"""The five-bar robot as the reduced constrained-robot model the robot controllers use."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adaptctl.plants.five_bar.dynamics import RobotTerms, reduced_dynamics, reduced_terms, regressor
from adaptctl.plants.five_bar.kinematics import _passive, velocity_map
from adaptctl.plants.five_bar.parameters import (
    THETA0_THESIS,
    FiveBarParameters,
    _branch,
    _params,
    _qa,
)

__all__ = ["FiveBarModel"]


class FiveBarModel:
    """The five-bar robot as a reduced constrained-robot model (known kinematics, unknown Theta).

    The interface the robot controllers of :mod:`adaptctl.mrac.disturbance_decoupling.robot` use:
    the kinematics are known exactly, the dynamics only through the regressor ``Y`` (linear in
    ``Theta``).

    Parameters
    ----------
    params : FiveBarParameters, optional
        Link parameters (default: Table 4-1); only the lengths and ``d`` enter the kinematics.
    branch : {1, -1}
        Working mode (see :func:`~adaptctl.plants.five_bar.kinematics.passive_angles`).

    Examples
    --------
    >>> from adaptctl.plants.five_bar.parameters import Q0_THESIS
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
        self.branch = _branch(branch)

    def full_configuration(self, qa: ArrayLike) -> np.ndarray:
        """``q`` (4,) from the active angles (closed form)."""
        q1, q2 = _qa(qa).tolist()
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

    def numba_terms(self):
        """The compiled :meth:`terms` for the numba kernels of the robot controllers.

        Returns ``(fn, p)``: ``fn(qa, dqa, a, b, theta, p)`` (numba-compiled, ``theta`` zeros
        when the true parameters are not needed) gives ``(q, W, Y, M_r, C_r, G_r)`` as arrays,
        all NaN (but ``q_a``) at a pose where :meth:`terms` raises and, as :meth:`terms`, NaN
        where a term depends on a non-finite argument
        (:func:`adaptctl.plants.five_bar.kernels.model_terms`).
        """
        from adaptctl.plants.five_bar.kernels import model_terms, model_terms_params

        return model_terms, model_terms_params(self.params, self.branch)

    def numba_terms_into(self):
        """:meth:`numba_terms` in the form writing into scratch: ``(fn, p, nwork)``,
        ``fn(qa, dqa, a, b, theta, p, w)`` (the matrices flat, row-major) with ``w`` of at
        least ``nwork`` float64 entries
        (:func:`adaptctl.plants.five_bar.kernels.model_terms_into`).
        """
        from adaptctl.plants.five_bar.kernels import (
            MODEL_TERMS_WORK,
            model_terms_into,
            model_terms_params,
        )

        return model_terms_into, model_terms_params(self.params, self.branch), MODEL_TERMS_WORK

    def terms(
        self, qa: ArrayLike, dqa: ArrayLike, a: ArrayLike, b: ArrayLike,
        theta: ArrayLike | None = None,
    ) -> RobotTerms:
        """:func:`reduced_terms` at the active state ``(qa, dqa)`` (passive angles closed form)."""
        return reduced_terms(self.full_configuration(qa), dqa, a, b, theta, self.params)
