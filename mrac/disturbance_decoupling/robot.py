r"""Adaptive backstepping for constrained (parallel) robots, Abareghi (2015), Section 4.5.

Controllers (4-36) (adaptive almost disturbance decoupling, ADD) and (4-38) (plain adaptive
backstepping) for a robot whose closed-chain dynamics, reduced to the active coordinates
``q_a`` (for the five-bar robot see :mod:`adaptctl.plants.five_bar`), read

    M_r(q) q_a'' + C_r(q, q_a') q_a' + G_r(q) = tau_a + W(q)^T B d,              (4-27)-(4-28)

with ``W = dq/dq_a``, ``B`` the disturbance input matrix (``n_joints x m``: the joint torques
``B d`` of the disturbance ``d`` with ``m`` channels), ``M_r = M_r^T > 0``, ``M_r' - 2 C_r``
skew-symmetric and the left side linear in the unknown parameters:
``M_r a + C_r b + G_r = Y(q, q_a', a, b) Theta``.  The kinematics
(``W`` and the passive angles) are known; ``Theta`` is not.

Derivation
----------
Set point ``q_d`` (constant).  Step 1 (eqs. (4-29)-(4-31)): ``z_1 = q_a - q_d``,
``V_1 = z_1^T z_1 / 2``, ``V_1' = z_1^T q_a'``.  With the virtual control ``alpha = -c_1 z_1`` and
``z_2 = q_a' - alpha``: ``V_1' = -z_1^T c_1 z_1 + z_1^T z_2``.

Step 2 (eqs. (4-32)-(4-35)): ``V = V_1 + z_2^T M_r z_2 / 2 + Theta~^T Gamma^-1 Theta~ / 2`` with
``Theta~ = Theta - Theta^``.  Since ``alpha' = -c_1 q_a'`` and ``q_a' = z_2 + alpha``,

    M_r z_2' = tau_a + W^T B d - C_r z_2 - (M_r alpha' + C_r alpha + G_r)
             = tau_a + W^T B d - C_r z_2 - Y_alpha Theta,     Y_alpha = Y(q, q_a', alpha', alpha),

and the skew-symmetry of ``M_r' - 2 C_r`` removes ``z_2^T (M_r'/2 - C_r) z_2``:

    V' = -z_1^T c_1 z_1 + z_2^T (z_1 + tau_a - Y_alpha Theta + W^T B d) - Theta~^T Gamma^-1 Theta^'.

Young's inequality (eq. (3-5)) bounds the disturbance term,
``z_2^T W^T B d <= gamma^2 |d|^2 + |B^T W z_2|^2 / (4 gamma^2)``, and the control and the update
law (4-36)

    tau_a = Y_alpha Theta^ - z_1 - c_2 z_2 - W^T B B^T W z_2 / (4 gamma^2),
    Theta^' = -Gamma Y_alpha^T z_2

(the sign of the update follows from ``Theta~ = Theta - Theta^``: it cancels
``-z_2^T Y_alpha Theta~``) give the exact identity

    V' = -z_1^T c_1 z_1 - z_2^T c_2 z_2 + gamma^2 |d|^2 - |gamma d - B^T W z_2 / (2 gamma)|^2
                                                                                       (4-37)

Hence ``V' + |z_1|^2 - gamma^2 |d|^2 <= 0`` whenever ``c_1 >= I``, and integrating from a state
with ``V = 0`` (set point reached, ``Theta^ = Theta``) gives ``int |z_1|^2 <= gamma^2 int |d|^2``:
the L2 gain from ``d`` to ``z_1`` is at most ``gamma`` (for ``c_1 >= c I``, ``0 < c < 1``, the bound
is ``gamma / sqrt(c)``).  With ``d = 0``, ``V' <= -z_1^T c_1 z_1 - z_2^T c_2 z_2`` and Barbalat's
lemma gives ``z_1, z_2 -> 0``.  The plain controller (4-38) drops the term
``W^T B B^T W z_2 / (4 gamma^2)``: ``V' = -z_1^T c_1 z_1 - z_2^T c_2 z_2 + z_2^T W^T B d`` has
no disturbance-attenuation guarantee.

Disturbance channels
--------------------
The thesis writes the disturbance in the same pattern as the input, ``tau = [tau_1, tau_2, 0,
0]^T``, and shows two disturbance signals: it acts on the *actuated* joints, ``d = [d_1, d_2, 0,
0]^T``, i.e. ``B = [I; 0]`` (``disturbance="active"``, the default here).  Since
``W = [I; W_p]``, ``W^T B = I`` and the ADD term is ``z_2 / (4 gamma^2)``.  A disturbance torque
on every joint (``disturbance="all"``, ``B = I``) enters the reduced model through ``W^T`` and
needs the larger term ``W^T W z_2 / (4 gamma^2)``; any other ``B`` (an ``n_joints x m`` array)
is accepted as well (:func:`disturbance_matrix`).  The L2 bound holds for the channels the law
was derived for: a design for ``"active"`` promises nothing about torques on the passive joints.

The default gains are the thesis's, :data:`THESIS_ROBOT_GAINS` (Section 4.6); in code the
adaptation gain ``Gamma`` is ``adaptation_gain``.  The attenuation level ``gamma`` is accepted in
:data:`GAMMA_RANGE` (``[1e-4, 1e3]``), checked by :func:`check_gamma`, the one check every
function here and the ``robot-add`` scenario use.

Robot models
------------
The functions take a *model* object (this package does not import the plant library) with
attributes ``n_active``, ``n_joints``, ``n_params`` and a method ``terms(qa, dqa, a, b,
theta=None)`` returning an object with attributes ``q`` (full configuration), ``W``, ``Y`` (the
regressor ``Y(q, q_a', a, b)``) and, when ``theta`` is given, ``Mr``, ``Cr``, ``Gr``; an
optional attribute ``theta0`` supplies the default initial estimate.
:class:`adaptctl.plants.five_bar.FiveBarModel` is one (its terms are a
:class:`adaptctl.plants.five_bar.RobotTerms`); :class:`SingleLinkModel` (one link in a vertical
plane, terms :class:`ModelTerms`) is the smallest one and serves the examples.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import GammaRangeError
from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.simulation import AdaptiveIOSystem, JointIOSystem, joint_nlsys
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.analysis.validation import checked_vector

__all__ = [
    "THESIS_ROBOT_GAINS",
    "GAMMA_RANGE",
    "GammaRangeError",
    "check_gamma",
    "disturbance_matrix",
    "ModelTerms",
    "SingleLinkModel",
    "RobotGains",
    "RobotLawValues",
    "robot_backstepping_law",
    "robot_add_controller",
    "robot_plain_controller",
    "robot_closed_loop",
    "robot_storage",
    "robot_dissipation_identity",
]

#: Thesis gains, Abareghi (2015), Section 4.6: diagonals of ``c_1``, ``c_2`` and of the
#: adaptation gain ``Gamma`` (the ten parameters of the five-bar robot), attenuation ``gamma``.
THESIS_ROBOT_GAINS: dict[str, Any] = {
    "c1": (5.0, 5.0),
    "c2": (15.0, 15.0),
    "adaptation_gain": (30.0, 30.0, 30.0, 30.0, 30.0, 30.0, 30.0, 60.0, 150.0, 150.0),
    "gamma": 0.1,
}


#: Accepted attenuation levels ``gamma`` of (4-36), a closed interval.  Below ``1e-4`` the ADD
#: gain ``1/(4 gamma^2) > 2.5e7`` resolves ``z_2`` below the round-off of ``q_a' + c_1 z_1`` and
#: the torques lose their meaning; above ``1e3`` the term ``1/(4 gamma^2) < 2.5e-7`` is
#: negligible beside ``c_2`` and ADD is, in effect, the plain design (4-38).
GAMMA_RANGE = (1e-4, 1e3)


def check_gamma(gamma: float) -> float:
    """``gamma`` as a float, validated against :data:`GAMMA_RANGE`.

    The one check of the attenuation level of the ADD controller (4-36) and of the dissipation
    identity (4-37), used by the controllers, :class:`RobotGains` and the ``robot-add``
    scenario and its ``--gamma`` option alike.

    Parameters
    ----------
    gamma : float
        Attenuation level, ``1e-4 <= gamma <= 1e3`` (:data:`GAMMA_RANGE`).

    Returns
    -------
    float

    Raises
    ------
    GammaRangeError
        If ``gamma`` is not a real number, not finite and positive, or outside ``GAMMA_RANGE``;
        the message names the value.

    Examples
    --------
    >>> check_gamma(0.1)
    0.1
    >>> check_gamma(1e-5)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.GammaRangeError: gamma = 1e-05 is outside the range [0.0001, 1000] ...
    """
    try:
        value = float(gamma)
    except (TypeError, ValueError):
        raise GammaRangeError(f"gamma must be a real number, got {gamma!r}") from None
    if not (np.isfinite(value) and value > 0):
        raise GammaRangeError(f"gamma must be finite and positive, got {value}")
    lo, hi = GAMMA_RANGE
    if not lo <= value <= hi:
        raise GammaRangeError(f"gamma = {value:g} is outside the range [{lo:g}, {hi:g}] of the "
                              "ADD controller (4-36)")
    return value


def disturbance_matrix(model: Any, disturbance: str | ArrayLike = "active") -> np.ndarray:
    """Disturbance input matrix ``B`` (``n_joints x m``): the joint torques are ``B d``.

    Parameters
    ----------
    model : robot model (see the module docstring)
    disturbance : {"active", "all"} or array_like
        ``"active"``: the actuated joints, ``B = [I; 0]`` (the thesis's ``d = [d1, d2, 0, 0]``;
        the model's first ``n_active`` joints are its actuated ones); ``"all"``: every joint,
        ``B = I``; or the matrix itself, shape ``(n_joints, m)``.

    Returns
    -------
    ndarray, shape (n_joints, m)

    Examples
    --------
    >>> class Robot:
    ...     n_active, n_joints = 2, 4
    >>> disturbance_matrix(Robot()).tolist()
    [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]]
    >>> disturbance_matrix(Robot(), "all").shape
    (4, 4)
    """
    na, nj = model.n_active, model.n_joints
    if isinstance(disturbance, str):
        if disturbance == "active":
            return np.eye(nj, na)
        if disturbance == "all":
            return np.eye(nj)
        raise ValueError(f"disturbance must be 'active', 'all' or an {nj} x m matrix, "
                         f"got {disturbance!r}")
    arr = np.asarray(disturbance, dtype=float)
    if arr.ndim != 2 or arr.shape[0] != nj or arr.shape[1] == 0:
        raise ValueError(f"disturbance matrix must have shape ({nj}, m) with m >= 1, got shape "
                         f"{arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"disturbance matrix must be finite, got {arr.tolist()}")
    return arr


def _positive_diag(value: ArrayLike, name: str, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.ndim == 2:
        if arr.shape != (n, n) or not np.allclose(arr, np.diag(np.diag(arr))):
            raise ValueError(f"{name} must be a diagonal {n}x{n} matrix, got {arr.tolist()}")
        arr = np.diag(arr).copy()
    return checked_vector(arr, name, n, positive=True)


@dataclass(frozen=True)
class RobotGains:
    """Validated gains of (4-36)/(4-38); build them with :meth:`build`.

    Attributes
    ----------
    c1, c2 : ndarray, shape (n_active,)
        Diagonals of the step gains ``c_1`` and ``c_2``.
    adaptation_gain : ndarray, shape (n_params,)
        Diagonal of the adaptation gain ``Gamma``.
    gamma : float or None
        Attenuation level of (4-36); None selects the plain controller (4-38).

    Examples
    --------
    >>> g = RobotGains.build(2, 10)
    >>> g.c1.tolist() == list(THESIS_ROBOT_GAINS["c1"]), g.gamma == THESIS_ROBOT_GAINS["gamma"]
    (True, True)
    >>> RobotGains.build(2, 10, gamma=-1.0)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.GammaRangeError: gamma must be finite and positive, got -1.0
    """

    c1: np.ndarray
    c2: np.ndarray
    adaptation_gain: np.ndarray
    gamma: float | None

    @classmethod
    def build(
        cls,
        n_active: int,
        n_params: int,
        c1: ArrayLike | None = None,
        c2: ArrayLike | None = None,
        adaptation_gain: ArrayLike | None = None,
        gamma: float | None = THESIS_ROBOT_GAINS["gamma"],
    ) -> RobotGains:
        """Validate and broadcast the gains (thesis values where ``None``).

        Parameters
        ----------
        n_active, n_params : int
            Number of active joints and of unknown parameters of the robot model.
        c1, c2 : float or array_like, optional
            Positive diagonal step gains (scalars are broadcast).
        adaptation_gain : float or array_like, optional
            Positive diagonal adaptation gain ``Gamma``; required unless the model has the
            thesis's ten parameters.
        gamma : float or None
            Attenuation level (None: plain controller).

        Returns
        -------
        RobotGains
        """
        # the thesis's c1 and c2 (equal diagonal entries) broadcast to any number of joints;
        # its adaptation gain belongs to the ten parameters of the five-bar robot
        c1 = THESIS_ROBOT_GAINS["c1"][0] if c1 is None else c1
        c2 = THESIS_ROBOT_GAINS["c2"][0] if c2 is None else c2
        if adaptation_gain is None:
            thesis = THESIS_ROBOT_GAINS["adaptation_gain"]
            if n_params != len(thesis):
                raise ValueError(f"adaptation_gain is required for a model with {n_params} "
                                 f"parameters (the default is the thesis's {len(thesis)}-"
                                 "parameter gain)")
            adaptation_gain = thesis
        if gamma is not None:
            gamma = check_gamma(gamma)
        c1 = _positive_diag(c1, "c1", n_active)
        if gamma is not None and c1.min() < 1.0:
            warnings.warn(f"c1 = {c1.tolist()} has entries below 1: the L2-gain bound from d to "
                          f"z_1 is gamma / sqrt({c1.min()}) instead of gamma", stacklevel=2)
        return cls(
            c1,
            _positive_diag(c2, "c2", n_active),
            _positive_diag(adaptation_gain, "adaptation_gain", n_params),
            gamma,
        )


@dataclass(frozen=True)
class ModelTerms:
    """Terms of a reduced robot model at one state, as :meth:`SingleLinkModel.terms` returns.

    Attributes
    ----------
    q : ndarray, shape (n_joints,)
        Full configuration.
    W : ndarray, shape (n_joints, n_active)
        Velocity map ``dq/dq_a``.
    Y : ndarray, shape (n_active, n_params)
        Regressor ``Y(q, q_a', a, b)``.
    Mr, Cr, Gr : ndarray or None
        Reduced inertia, Coriolis matrix and gravity vector (None when no ``theta`` is given).
    """

    q: np.ndarray
    W: np.ndarray
    Y: np.ndarray
    Mr: np.ndarray | None
    Cr: np.ndarray | None
    Gr: np.ndarray | None


class SingleLinkModel:
    """One rigid link rotating in a vertical plane: the smallest robot model of this module.

    ``J q'' + m g l_c cos q = tau + d`` with ``Theta = [J, m g l_c]`` unknown: ``M_r = J``,
    ``C_r = 0``, ``G_r = Theta_2 cos q``, ``W = [1]`` and ``Y(q, q', a, b) = [a, cos q]``.

    Parameters
    ----------
    inertia, gravity_torque : float
        Nominal ``J`` (kg m^2) and ``m g l_c`` (N m), also the default initial estimate.

    Examples
    --------
    >>> model = SingleLinkModel(inertia=0.5, gravity_torque=2.0)
    >>> t = model.terms([0.0], [0.0], [1.0], [0.0], model.theta_nominal)
    >>> t.Y.tolist(), t.Mr.tolist(), t.Gr.tolist()
    ([[1.0, 1.0]], [[0.5]], [2.0])
    """

    n_active = 1
    n_joints = 1
    n_params = 2

    def __init__(self, inertia: float = 0.2, gravity_torque: float = 1.5) -> None:
        self.theta_nominal = _positive_diag([inertia, gravity_torque], "(inertia, gravity_torque)",
                                            2)
        self.theta0 = self.theta_nominal.copy()

    def terms(self, qa: ArrayLike, dqa: ArrayLike, a: ArrayLike, b: ArrayLike,
              theta: ArrayLike | None = None) -> ModelTerms:
        """``q``, ``W``, ``Y`` and (with ``theta``) ``M_r, C_r, G_r`` at ``(qa, dqa)``."""
        q = np.asarray(qa, dtype=float).reshape(1)
        Y = np.array([[float(np.asarray(a, dtype=float).reshape(1)[0]), float(np.cos(q[0]))]])
        W = np.ones((1, 1))
        if theta is None:
            return ModelTerms(q, W, Y, None, None, None)
        th = checked_vector(theta, "theta", 2)
        return ModelTerms(q, W, Y, np.array([[th[0]]]), np.zeros((1, 1)),
                          np.array([th[1] * np.cos(q[0])]))


@dataclass(frozen=True)
class RobotLawValues:
    """Values of the control and update laws (4-36)/(4-38) at one state.

    Attributes
    ----------
    tau : ndarray, shape (n_active,)
        Motor torques ``tau_a``.
    theta_hat_rate : ndarray, shape (n_params,)
        Update ``Theta^' = -Gamma Y_alpha^T z_2``.
    z1, z2 : ndarray, shape (n_active,)
        Error coordinates ``z_1 = q_a - q_d`` and ``z_2 = q_a' + c_1 z_1``.
    terms : object
        The model's terms at this state (``q``, ``W``, ``Y = Y_alpha``, and ``Mr, Cr, Gr``
        when the true parameters were given).
    """

    tau: np.ndarray
    theta_hat_rate: np.ndarray
    z1: np.ndarray
    z2: np.ndarray
    terms: Any


def robot_backstepping_law(
    model: Any,
    qa: ArrayLike,
    dqa: ArrayLike,
    theta_hat: ArrayLike,
    q_d: ArrayLike,
    gains: RobotGains,
    theta: ArrayLike | None = None,
    disturbance: str | ArrayLike = "active",
) -> RobotLawValues:
    """Evaluate control (4-36) (or (4-38) when ``gains.gamma`` is None) and the update law.

    Parameters
    ----------
    model : robot model (see the module docstring)
    qa, dqa : array_like, shape (n_active,)
        Active joint angles and velocities.
    theta_hat : array_like, shape (n_params,)
        Current estimate of Theta.
    q_d : array_like, shape (n_active,)
        Set point of the active joints.
    gains : RobotGains
    theta : array_like, optional
        True parameters; when given, the returned terms also hold ``M_r, C_r, G_r`` (used to
        simulate the plant in the same pass).
    disturbance : {"active", "all"} or array_like
        Disturbance channels ``B`` the ADD term is derived for (:func:`disturbance_matrix`):
        the term is ``W^T B B^T W z_2 / (4 gamma^2)``, ``z_2 / (4 gamma^2)`` for ``"active"``.

    Returns
    -------
    RobotLawValues
        Torques, estimate rate, error coordinates and the model's terms.

    Examples
    --------
    >>> model = SingleLinkModel()
    >>> theta = model.theta_nominal
    >>> law = robot_backstepping_law(
    ...     model, [0.3], [0.0], theta, [0.3], RobotGains.build(1, 2, 5.0, 15.0, 1.0), theta)
    >>> bool(np.allclose(law.tau, law.terms.Gr))  # at rest at the set point: gravity
    True
    >>> bool(np.allclose(law.theta_hat_rate, 0.0))
    True
    """
    qa = np.asarray(qa, dtype=float)
    dqa = np.asarray(dqa, dtype=float)
    theta_hat = np.asarray(theta_hat, dtype=float)
    z1 = qa - np.asarray(q_d, dtype=float)
    alpha = -gains.c1 * z1
    alpha_dot = -gains.c1 * dqa
    z2 = dqa - alpha
    terms = model.terms(qa, dqa, alpha_dot, alpha, theta)
    Y = terms.Y
    tau = Y @ theta_hat - z1 - gains.c2 * z2
    if gains.gamma is not None:
        BtW = _channels(model, disturbance).T @ terms.W
        tau = tau - (BtW.T @ (BtW @ z2)) / (4.0 * gains.gamma**2)
    theta_hat_rate = -gains.adaptation_gain * (Y.T @ z2)
    return RobotLawValues(tau, theta_hat_rate, z1, z2, terms)


def _channels(model: Any, disturbance: str | ArrayLike) -> np.ndarray:
    if isinstance(disturbance, np.ndarray) and disturbance.ndim == 2 and \
            disturbance.shape[0] == model.n_joints:
        return disturbance                    # already resolved (the hot path)
    return disturbance_matrix(model, disturbance)


def _signal_names(model: Any) -> tuple[list[str], list[str], list[str]]:
    na, nj = model.n_active, model.n_joints
    q_names = [f"q{k + 1}" for k in range(nj)]
    dq_names = [f"dq{k + 1}" for k in range(na)]
    tau_names = [f"tau{k + 1}" for k in range(na)]
    return q_names, dq_names, tau_names


def _controller(model, q_d, gains, theta0, name, disturbance="active"):
    na, npar = model.n_active, model.n_params
    B = disturbance_matrix(model, disturbance)
    q_d = checked_vector(q_d, "q_d", na)
    theta0 = checked_vector(theta0, "theta0", npar)
    q_names, dq_names, tau_names = _signal_names(model)

    def law(t, x, u, prm):
        values = robot_backstepping_law(model, u[:na], u[na:], x, q_d, gains, None, B)
        return values.theta_hat_rate, values.tau

    sys = joint_nlsys(
        law, name=name, states=vector_names("theta_hat", npar),
        inputs=q_names[:na] + dq_names, outputs=tau_names, x0=theta0,
    )
    return _with_kernel(sys, model, "controller_kernel", model, q_d, gains, B)


def _with_kernel(sys, model, factory: str, *args):
    """``sys`` with the numba kernel ``factory`` when the model has compiled terms
    (:mod:`adaptctl.mrac.disturbance_decoupling.kernels`)."""
    if callable(getattr(model, "numba_terms", None)):
        attach_kernel(sys, lazy_kernel("adaptctl.mrac.disturbance_decoupling.kernels",
                                       factory, *args))
    return sys


def robot_add_controller(
    model: Any,
    q_d: ArrayLike,
    gamma: float = THESIS_ROBOT_GAINS["gamma"],
    c1: ArrayLike | None = None,
    c2: ArrayLike | None = None,
    adaptation_gain: ArrayLike | None = None,
    theta0: ArrayLike | None = None,
    name: str = "add_controller",
    disturbance: str | ArrayLike = "active",
) -> JointIOSystem:
    """Adaptive almost-disturbance-decoupling controller, Abareghi (2015), eq. (4-36).

    ``tau_a = Y_alpha Theta^ - z_1 - c_2 z_2 - W^T B B^T W z_2 / (4 gamma^2)``,
    ``Theta^' = -Gamma Y_alpha^T z_2`` (derivation in the module docstring); for the thesis's
    disturbance on the actuated joints (``B = [I; 0]``) the ADD term is ``z_2 / (4 gamma^2)``.

    Parameters
    ----------
    model : robot model (module docstring), e.g. ``adaptctl.plants.five_bar.FiveBarModel()``
    q_d : array_like, shape (n_active,)
        Set point of the active joints (rad).
    gamma : float, optional
        Attenuation level: L2 gain from ``d`` to ``z_1 = q_a - q_d`` at most ``gamma`` (c1 >= 1);
        default the thesis's (:data:`THESIS_ROBOT_GAINS`).
    c1, c2 : array_like, optional
        Positive diagonal gains (default the thesis's).
    adaptation_gain : array_like, optional
        Positive diagonal adaptation gain ``Gamma`` (default the thesis's).
    theta0 : array_like, optional
        Initial estimate, stored as ``sys.x0`` (default ``model.theta0``; for the five-bar robot
        the thesis's ``Theta(0)``).
    name : str
    disturbance : {"active", "all"} or array_like
        Disturbance channels the ADD term is derived for (:func:`disturbance_matrix`; default
        the thesis's actuated joints).

    Returns
    -------
    JointIOSystem
        States ``theta_hat[0..p-1]``, starting at ``theta0``; inputs ``q1..q{n_active},
        dq1..dq{n_active}`` (the passive angles follow from the known kinematics inside
        ``model.terms``); outputs ``tau1..tau{n_active}``.

    Examples
    --------
    For the five-bar robot, ``robot_add_controller(adaptctl.plants.five_bar.FiveBarModel(), q_d)``
    with the thesis gains; on the single-link arm:

    >>> ctrl = robot_add_controller(SingleLinkModel(), [0.5], c1=5.0, c2=15.0,
    ...                             adaptation_gain=1.0)
    >>> ctrl.input_labels, ctrl.output_labels, ctrl.nstates
    (['q1', 'dq1'], ['tau1'], 2)
    """
    gains = RobotGains.build(model.n_active, model.n_params, c1, c2, adaptation_gain, gamma)
    return _controller(model, q_d, gains, _theta0(model, theta0), name, disturbance)


def robot_plain_controller(
    model: Any,
    q_d: ArrayLike,
    c1: ArrayLike | None = None,
    c2: ArrayLike | None = None,
    adaptation_gain: ArrayLike | None = None,
    theta0: ArrayLike | None = None,
    name: str = "plain_controller",
) -> JointIOSystem:
    """Plain adaptive backstepping controller, Abareghi (2015), eq. (4-38).

    (4-36) without the disturbance-attenuation term:
    ``tau_a = Y_alpha Theta^ - z_1 - c_2 z_2``, ``Theta^' = -Gamma Y_alpha^T z_2``.
    Same parameters (without ``gamma``) and signals as :func:`robot_add_controller`.

    Examples
    --------
    >>> robot_plain_controller(SingleLinkModel(), [0.5], adaptation_gain=1.0).output_labels
    ['tau1']
    """
    gains = RobotGains.build(model.n_active, model.n_params, c1, c2, adaptation_gain, None)
    return _controller(model, q_d, gains, _theta0(model, theta0), name)


def _theta0(model: Any, theta0: ArrayLike | None) -> np.ndarray:
    if theta0 is None:
        theta0 = getattr(model, "theta0", None)
        if theta0 is None:
            raise ValueError("theta0 is required: the model has no default initial estimate "
                             "(attribute theta0)")
    return checked_vector(theta0, "theta0", model.n_params)


def robot_closed_loop(
    model: Any,
    theta: ArrayLike,
    q_d: ArrayLike,
    design: str = "add",
    gamma: float = THESIS_ROBOT_GAINS["gamma"],
    c1: ArrayLike | None = None,
    c2: ArrayLike | None = None,
    adaptation_gain: ArrayLike | None = None,
    theta0: ArrayLike | None = None,
    name: str | None = None,
    disturbance: str | ArrayLike = "active",
) -> AdaptiveIOSystem:
    """Robot (reduced model, true ``theta``) in closed loop with (4-36) or (4-38), one system.

    The same dynamics and initial state as ``control.interconnect`` of the plant (at rest at
    ``q_a = 0``) and the controller, evaluated in one right-hand side (no signal routing), for
    fast simulation.

    Parameters
    ----------
    model : robot model (module docstring)
    theta : array_like
        True parameters of the simulated robot.
    q_d : array_like
        Set point.
    design : {"add", "plain"}
        Controller (4-36) or (4-38).
    gamma, c1, c2, adaptation_gain :
        Gains (thesis values by default); ``gamma`` is ignored by ``"plain"``.
    theta0 : array_like, optional
        Initial estimate (default ``model.theta0``).
    name : str, optional
        Default ``"robot_<design>"``.
    disturbance : {"active", "all"} or array_like
        Disturbance input matrix ``B`` (:func:`disturbance_matrix`): the robot receives the joint
        torques ``B d`` and the ADD law is derived for these channels (default the thesis's
        actuated joints).

    Returns
    -------
    AdaptiveIOSystem
        States ``q1..q{na}, dq1..dq{na}, theta_hat[0..p-1]``, starting at
        ``x0 = (0, 0, theta0)``; inputs ``d1..d{m}`` (the columns of ``B``);
        outputs ``q1..q{n_joints}, dq1..dq{na}, tau1..tau{na}, z1_1..z1_{na}`` (joint errors
        ``z_1 = q_a - q_d``).

    Examples
    --------
    >>> model = SingleLinkModel()
    >>> loop = robot_closed_loop(model, model.theta_nominal, [0.5], adaptation_gain=1.0,
    ...                          theta0=[0.05, 0.4])
    >>> loop.state_labels, loop.input_labels, loop.x0.tolist()
    (['q1', 'dq1', 'theta_hat[0]', 'theta_hat[1]'], ['d1'], [0.0, 0.0, 0.05, 0.4])
    >>> from adaptctl.analysis.simulation import simulate
    >>> resp = simulate(loop, [0.0, 4.0], 0.0, loop.x0)
    >>> bool(abs(resp.outputs[-1, -1]) < 1e-2)   # z_1 = q - q_d -> 0
    True
    """
    if design not in ("add", "plain"):
        raise ValueError(f"design must be 'add' or 'plain', got {design!r}")
    na, npar = model.n_active, model.n_params
    gains = RobotGains.build(na, npar, c1, c2, adaptation_gain,
                             gamma if design == "add" else None)
    theta = checked_vector(theta, "theta", npar)
    q_d = checked_vector(q_d, "q_d", na)
    x0 = np.concatenate([np.zeros(2 * na), _theta0(model, theta0)])
    q_names, dq_names, tau_names = _signal_names(model)
    B = disturbance_matrix(model, disturbance)

    def updfcn(t, x, u, prm):
        dqa = x[na:2 * na]
        law = robot_backstepping_law(model, x[:na], dqa, x[2 * na:], q_d, gains, theta, B)
        tm = law.terms
        rhs = law.tau + tm.W.T @ (B @ u) - tm.Cr @ dqa - tm.Gr
        if np.all(np.isfinite(tm.Mr)):
            acc = np.linalg.solve(tm.Mr, rhs)
        else:
            # a diverged state (a NaN angle): the solve couples every acceleration, and
            # LAPACK may call a NaN matrix singular
            acc = np.full(na, np.nan)
        return np.concatenate([dqa, acc, law.theta_hat_rate])

    def outfcn(t, x, u, prm):
        dqa = x[na:2 * na]
        law = robot_backstepping_law(model, x[:na], dqa, x[2 * na:], q_d, gains, None, B)
        return np.concatenate([law.terms.q, dqa, law.tau, law.z1])

    sys = AdaptiveIOSystem(
        updfcn, outfcn, x0=x0, name=name or f"robot_{design}",
        states=q_names[:na] + dq_names + vector_names("theta_hat", npar),
        inputs=[f"d{k + 1}" for k in range(B.shape[1])],
        outputs=q_names + dq_names + tau_names + [f"z1_{k + 1}" for k in range(na)],
    )
    return _with_kernel(sys, model, "closed_loop_kernel", model, theta, q_d, gains, B)


def robot_storage(
    model: Any,
    qa: ArrayLike,
    dqa: ArrayLike,
    theta_hat: ArrayLike,
    theta: ArrayLike,
    q_d: ArrayLike,
    c1: ArrayLike | None = None,
    adaptation_gain: ArrayLike | None = None,
) -> float:
    """Storage function (4-32): ``V = |z_1|^2/2 + z_2^T M_r z_2 / 2 + Theta~^T Gamma^-1 Theta~/2``.

    ``Gamma`` is ``adaptation_gain`` (default the thesis's, as ``c1``).

    Examples
    --------
    >>> model = SingleLinkModel(); theta = model.theta_nominal
    >>> robot_storage(model, [0.1], [0.0], theta, theta, [0.1], c1=5.0, adaptation_gain=1.0)
    0.0
    """
    gains = RobotGains.build(model.n_active, model.n_params, c1, None, adaptation_gain, None)
    qa = np.asarray(qa, dtype=float)
    dqa = np.asarray(dqa, dtype=float)
    theta = checked_vector(theta, "theta", model.n_params)
    z1 = qa - np.asarray(q_d, dtype=float)
    z2 = dqa + gains.c1 * z1
    Mr = model.terms(qa, dqa, z2, z2, theta).Mr
    err = theta - np.asarray(theta_hat, dtype=float)
    return float(0.5 * z1 @ z1 + 0.5 * z2 @ Mr @ z2 + 0.5 * err @ (err / gains.adaptation_gain))


def robot_dissipation_identity(
    model: Any,
    qa: ArrayLike,
    dqa: ArrayLike,
    d: ArrayLike,
    q_d: ArrayLike,
    gamma: float = THESIS_ROBOT_GAINS["gamma"],
    c1: ArrayLike | None = None,
    c2: ArrayLike | None = None,
    disturbance: str | ArrayLike = "active",
) -> float:
    """Right side of the identity (4-37) for ``V'`` under the ADD controller.

    ``-z_1^T c_1 z_1 - z_2^T c_2 z_2 + gamma^2 |d|^2 - |gamma d - B^T W z_2 / (2 gamma)|^2``
    for the disturbance ``d`` (``m`` channels) entering as the joint torques ``B d``
    (:func:`disturbance_matrix`, default the actuated joints).

    Examples
    --------
    >>> robot_dissipation_identity(SingleLinkModel(), [0.1], [0.0], [0.0], [0.1], c1=5.0,
    ...                            c2=15.0)
    0.0
    """
    gains = RobotGains.build(model.n_active, model.n_params, c1, c2, np.ones(model.n_params),
                             gamma)  # the adaptation gain does not enter the identity
    qa = np.asarray(qa, dtype=float)
    dqa = np.asarray(dqa, dtype=float)
    B = disturbance_matrix(model, disturbance)
    d = checked_vector(d, "d", B.shape[1])
    z1 = qa - np.asarray(q_d, dtype=float)
    z2 = dqa + gains.c1 * z1
    W = model.terms(qa, dqa, z2, z2).W
    g = gains.gamma
    resid = g * d - B.T @ (W @ z2) / (2 * g)
    return float(-z1 @ (gains.c1 * z1) - z2 @ (gains.c2 * z2) + g**2 * d @ d - resid @ resid)
