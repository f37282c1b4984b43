"""Dead-zone actuator characteristic, its inverse and their linear parametrizations.

The dead-zone of Tao & Kokotović (1994), used channel-wise by Tao & Burkholder (2011),
eqs. (5)-(6), is

.. math::

    u = N(v) = \\begin{cases} m_r (v - b_r) & v \\ge b_r \\\\ 0 & b_l < v < b_r \\\\
    m_l (v - b_l) & v \\le b_l \\end{cases}

with slopes ``m_r, m_l > 0`` and break points ``b_r >= 0 >= b_l``.  It is linear in
``theta* = [m_r, m_r b_r, m_l, m_l b_l]``: ``u = theta*^T omega* + a*`` with
``omega* = [chi_r v, -chi_r, chi_l v, -chi_l]`` (``chi_r = 1`` iff ``v >= b_r``, ``chi_l = 1`` iff
``v <= b_l``) and ``a* = 0``.

The inverse built from an estimate ``theta = [theta_1, ..., theta_4]`` is (eqs. (7)-(9))

``v = (u_d + theta_2)/theta_1`` if ``u_d > 0``, ``0`` if ``u_d = 0``,
``v = (u_d + theta_4)/theta_3`` if ``u_d < 0``,

with ``omega = [chi_hat_r v, -chi_hat_r, chi_hat_l v, -chi_hat_l]`` (``chi_hat_r = 1`` iff
``u_d > 0``, ``chi_hat_l = 1`` iff ``u_d < 0``) so that ``u_d = theta^T omega + a``.

Projection floor: slope estimates ``theta_1, theta_3`` at or below ``m_min > 0`` are replaced by
``m_min`` when computing ``v`` (never a division by zero, never an exception).  The difference is
carried by the known signal ``a = (theta_bar - theta)^T omega`` (``theta_bar`` the floored
estimate), so ``u_d = theta^T omega + a`` holds exactly for *every* estimate; ``a = 0`` whenever
both slope estimates are above the floor.

Control error (Tao & Burkholder (2011), eqs. (10)-(11)):
``u - u_d = -(theta - theta*)^T omega + d_N`` with ``d_N = theta*^T (omega* - omega) + a* - a``.
``d_N = 0`` when ``theta = theta*`` (then ``a = 0`` as ``m_r, m_l`` exceed any valid floor below
them).  Bound (derived in :func:`deadzone_disturbance_bound`): with ``b_hat_r = theta_2 /
theta_bar_1`` and ``b_hat_l = theta_4 / theta_bar_3``,

``|d_N| <= max(m_r (b_r - b_hat_r)^+ + m_l (b_l - b_hat_r)^+,
m_l (b_hat_l - b_l)^+ + m_r (b_hat_l - b_r)^+) + |a|``,

which reduces to ``max(m_r b_r, -m_l b_l)`` whenever the estimated break points have the right
signs (``theta_2 >= 0 >= theta_4``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.validation import checked_signal
from adaptctl.blocks._params import (
    DEFAULT_M_MIN,
    channel_arrays,
    check_m_min,
    check_positive,
    check_scalars,
    stack_last,
)

__all__ = [
    "DeadZone",
    "deadzone_characteristic",
    "deadzone_model_regressor",
    "deadzone_inverse_regressor",
    "deadzone_disturbance_bound",
    "validate_deadzone",
]

#: Number of parameters per channel.
N_PARAMS = 4


def validate_deadzone(mr, ml, br, bl, channels: int | None = None):
    """Check dead-zone parameters; return them as float arrays of shape ``(M,)``.

    Raises
    ------
    ValueError
        If a slope is not positive (``mr``, ``ml``), ``br < 0``, ``bl > 0`` or the per-channel
        lengths disagree.  The message names the offending parameter and value.

    Examples
    --------
    >>> validate_deadzone([1.0, 2.0], 1.0, 0.1, -0.1)[0]
    array([1., 2.])
    >>> validate_deadzone(1.0, 1.0, -0.1, -0.1)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: parameter br (right break point) must be >= 0, got
    [-0.1]
    """
    mr_a, ml_a, br_a, bl_a = channel_arrays(channels, mr=mr, ml=ml, br=br, bl=bl)
    check_positive("mr", mr_a)
    check_positive("ml", ml_a)
    if np.any(br_a < 0):
        raise InvalidValueError(
            f"parameter br (right break point) must be >= 0, got {br_a.tolist()}")
    if np.any(bl_a > 0):
        raise InvalidValueError(
            f"parameter bl (left break point) must be <= 0, got {bl_a.tolist()}")
    return mr_a, ml_a, br_a, bl_a


def deadzone_characteristic(v: ArrayLike, mr, ml, br, bl) -> np.ndarray:
    """Dead-zone output ``u = N(v)`` (vectorised, parameters broadcast against ``v``).

    Examples
    --------
    >>> deadzone_characteristic([-2.0, 0.1, 2.0], 1.0, 2.0, 0.5, -0.5)
    array([-3. ,  0. ,  1.5])
    """
    v = checked_signal(v, "v")
    # a NaN input stays NaN (both comparisons are False for NaN, which would give 0 and hide
    # a diverging signal)
    inside = np.where(np.isnan(v), v, 0.0)
    return np.where(v >= br, mr * (v - br), np.where(v <= bl, ml * (v - bl), inside))


def deadzone_model_regressor(v: ArrayLike, br, bl) -> tuple[np.ndarray, np.ndarray]:
    """Model regressor ``(omega*, a*)`` with ``N(v) = theta*^T omega* + a*``.

    ``omega*`` has shape ``v.shape + (4,)``; ``a*`` is identically zero.

    Examples
    --------
    >>> omega, a = deadzone_model_regressor([2.0, 0.0], 0.5, -0.5)
    >>> omega @ [1.0, 0.5, 1.0, -0.5] + a  # = N(v) for mr = ml = 1
    array([1.5, 0. ])
    """
    v = checked_signal(v, "v")
    chi_r = (v >= br).astype(float)
    chi_l = (v <= bl).astype(float) * (1.0 - chi_r)
    omega = stack_last(chi_r * v, -chi_r, chi_l * v, -chi_l)
    return omega, np.zeros_like(v)


def deadzone_inverse_regressor(
    ud: ArrayLike, theta: ArrayLike, m_min: float = DEFAULT_M_MIN
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Adaptive dead-zone inverse: ``(v, omega, a)`` for desired ``ud`` and estimate ``theta``.

    ``theta`` has shape ``(..., 4)`` broadcastable against ``ud``; slope estimates
    ``theta[..., 0]`` and ``theta[..., 2]`` below ``m_min`` are replaced by ``m_min`` (projection
    floor) and the difference is carried by ``a`` so that ``ud = theta^T omega + a`` exactly.

    Examples
    --------
    >>> v, omega, a = deadzone_inverse_regressor([1.0, 0.0, -1.0], [2.0, 1.0, 1.0, -0.5])
    >>> v
    array([ 1. ,  0. , -1.5])
    >>> omega @ [2.0, 1.0, 1.0, -0.5] + a
    array([ 1.,  0., -1.])
    """
    ud = checked_signal(ud, "ud")
    theta = checked_signal(theta, "theta")
    t1 = np.maximum(theta[..., 0], m_min)
    t3 = np.maximum(theta[..., 2], m_min)
    chi_r = (ud > 0).astype(float)
    chi_l = (ud < 0).astype(float)
    v = chi_r * (ud + theta[..., 1]) / t1 + chi_l * (ud + theta[..., 3]) / t3
    omega = stack_last(chi_r * v, -chi_r, chi_l * v, -chi_l)
    a = (t1 - theta[..., 0]) * omega[..., 0] + (t3 - theta[..., 2]) * omega[..., 2]
    return v, omega, a


def _characteristic_values(v: list[float], channel_params: list[tuple]) -> list[float]:
    """:func:`deadzone_characteristic` of one input vector, channel by channel on floats.

    ``channel_params`` holds one ``(mr, ml, br, bl)`` tuple of floats per channel (ValueError
    from ``zip`` unless ``v`` has one entry per channel); the arithmetic is the vectorised one
    term by term (same values), without per-call array overhead.
    """
    # ``x != x`` is NaN: it stays NaN (inside the band 0.0 would hide a diverging input)
    return [m_r * (x - b_r) if x >= b_r else (m_l * (x - b_l) if x <= b_l else
                                              (x if x != x else 0.0))
            for x, (m_r, m_l, b_r, b_l) in zip(v, channel_params, strict=True)]


def _inverse_values(ud: list[float], theta: list[float], m_min: float, full: bool) -> list[float]:
    """:func:`deadzone_inverse_regressor` of one input vector, channel by channel on floats.

    ``theta`` is the channel-major flat estimate (4 per channel; the systems of
    :mod:`adaptctl.blocks.deadzone_systems` check the lengths before the call).  Returns ``v``
    (``full`` False) or ``v`` followed by ``omega`` (channel-major) and ``a``, the outputs of the
    adaptive inverse system, with the same arithmetic as the vectorised function.
    """
    vs, omega, a = [], [], []
    for i, u in enumerate(ud):
        th0, th1, th2, th3 = theta[4 * i:4 * i + 4]
        t1 = m_min if th0 < m_min else th0          # np.maximum: a NaN estimate stays NaN
        t3 = m_min if th2 < m_min else th2
        chi_r = 1.0 if u > 0 else 0.0
        chi_l = 1.0 if u < 0 else 0.0
        v = chi_r * (u + th1) / t1 + chi_l * (u + th3) / t3
        vs.append(v)
        if full:
            w0, w2 = chi_r * v, chi_l * v
            omega += (w0, -chi_r, w2, -chi_l)
            a.append((t1 - th0) * w0 + (t3 - th2) * w2)
    return vs + omega + a if full else vs


def deadzone_disturbance_bound(
    theta: ArrayLike, mr, ml, br, bl, m_min: float = DEFAULT_M_MIN
) -> np.ndarray:
    """Bound on ``|d_N| - |a|`` of the dead-zone inverse with estimate ``theta``.

    Derivation.  For ``u_d > 0`` the inverse gives ``v > b_hat_r = theta_2/theta_bar_1`` and
    ``theta*^T omega = m_r (v - b_r)``, so ``d_N + a = N(v) - m_r (v - b_r)`` is ``0`` for
    ``v >= b_r``, ``m_r (b_r - v) in (0, m_r (b_r - b_hat_r))`` for ``b_l < v < b_r`` and
    ``m_l (v - b_l) + m_r (b_r - v)``, of modulus below ``m_l (b_l - b_hat_r) + m_r (b_r -
    b_hat_r)``, for ``b_hat_r < v <= b_l``.  Hence ``|d_N + a| <= m_r (b_r - b_hat_r)^+ + m_l (b_l
    - b_hat_r)^+``; ``u_d < 0`` is the mirror image and ``u_d = 0`` gives ``d_N = N(0) = 0``.

    Examples
    --------
    >>> float(deadzone_disturbance_bound([1.0, 0.0, 1.0, 0.0], 1.0, 1.0, 0.3, -0.2))
    0.3
    >>> float(deadzone_disturbance_bound([1.0, 0.3, 1.0, -0.2], 1.0, 1.0, 0.3, -0.2))
    0.0
    """
    theta = checked_signal(theta, "theta")
    bhr = theta[..., 1] / np.maximum(theta[..., 0], m_min)
    bhl = theta[..., 3] / np.maximum(theta[..., 2], m_min)
    pos = np.maximum
    right = mr * pos(br - bhr, 0.0) + ml * pos(bl - bhr, 0.0)
    left = ml * pos(bhl - bl, 0.0) + mr * pos(bhl - br, 0.0)
    return np.maximum(right, left)


class DeadZone:
    """Dead-zone characteristic ``u = N(v)`` of one actuator channel.

    Parameters
    ----------
    mr, ml : float
        Right and left slopes, positive.
    br, bl : float
        Right and left break points, ``br >= 0 >= bl``.

    Raises
    ------
    ValueError
        Non-positive slope, ``br < 0`` or ``bl > 0`` (the message names the parameter).

    Notes
    -----
    Tao & Burkholder (2011), eqs. (5)-(11); see the module docstring for the parametrization,
    the inverse, the projection floor and the bound on ``d_N``.

    Examples
    --------
    >>> dz = DeadZone(mr=1.0, ml=1.5, br=0.2, bl=-0.1)
    >>> dz.theta
    array([ 1.  ,  0.2 ,  1.5 , -0.15])
    >>> dz([0.0, 1.2, -1.1])
    array([ 0. ,  1. , -1.5])
    >>> dz(dz.inverse([1.0, -1.5]))
    array([ 1. , -1.5])
    """

    n_params = N_PARAMS

    def __init__(self, mr: float, ml: float, br: float, bl: float) -> None:
        check_scalars("DeadZone", mr=mr, ml=ml, br=br, bl=bl)
        mr_a, ml_a, br_a, bl_a = validate_deadzone(mr, ml, br, bl, channels=1)
        self.mr, self.ml, self.br, self.bl = (float(mr_a[0]), float(ml_a[0]), float(br_a[0]),
                                              float(bl_a[0]))

    def __repr__(self) -> str:
        return f"DeadZone(mr={self.mr!r}, ml={self.ml!r}, br={self.br!r}, bl={self.bl!r})"

    @property
    def params(self) -> dict[str, float]:
        """Keyword parameters, e.g. ``adaptctl.blocks.deadzone(**dz.params)``."""
        return {"mr": self.mr, "ml": self.ml, "br": self.br, "bl": self.bl}

    @property
    def theta(self) -> np.ndarray:
        """True parameter vector ``theta* = [m_r, m_r b_r, m_l, m_l b_l]``."""
        return np.array([self.mr, self.mr * self.br, self.ml, self.ml * self.bl])

    def __call__(self, v: ArrayLike) -> np.ndarray:
        """Characteristic ``u = N(v)``, vectorised."""
        return deadzone_characteristic(v, self.mr, self.ml, self.br, self.bl)

    def model_regressor(self, v: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``(omega*, a*)`` with ``N(v) = theta*^T omega* + a*``."""
        return deadzone_model_regressor(v, self.br, self.bl)

    def inverse(
        self, ud: ArrayLike, theta: ArrayLike | None = None, m_min: float = DEFAULT_M_MIN
    ) -> np.ndarray:
        """Inverse output ``v`` for desired ``ud`` (estimate ``theta``, default ``theta*``)."""
        return self.regressor(ud, theta, m_min)[0]

    def regressor(
        self, ud: ArrayLike, theta: ArrayLike | None = None, m_min: float = DEFAULT_M_MIN
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(v, omega, a)`` of the inverse with estimate ``theta`` (default ``theta*``)."""
        check_m_min(m_min)
        return deadzone_inverse_regressor(ud, self.theta if theta is None else theta, m_min)

    def disturbance(
        self, ud: ArrayLike, theta: ArrayLike, m_min: float = DEFAULT_M_MIN
    ) -> np.ndarray:
        """``d_N = theta*^T (omega* - omega) + a* - a`` for the inverse with estimate ``theta``."""
        v, omega, a = self.regressor(ud, theta, m_min)
        omega_s, a_s = self.model_regressor(v)
        return (omega_s - omega) @ self.theta + a_s - a

    def disturbance_bound(self, theta: ArrayLike, m_min: float = DEFAULT_M_MIN) -> np.ndarray:
        """Bound on ``|d_N| - |a|``, see :func:`deadzone_disturbance_bound`."""
        return deadzone_disturbance_bound(theta, self.mr, self.ml, self.br, self.bl, m_min)
