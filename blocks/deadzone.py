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

Layout of the module: the vectorised numpy functions (:func:`deadzone_characteristic`,
:func:`deadzone_inverse_regressor`, ...) and :class:`DeadZone` are the reference; the law the
blocks evaluate is written once, channel by channel, as numba-compatible Python
(:func:`deadzone_output_into`, :func:`deadzone_inverse_into`): the python-control systems
(:func:`deadzone`, :func:`deadzone_inverse`, :func:`adaptive_deadzone_inverse`) call it on
floats and their numba kernels are the same functions compiled
(:func:`adaptctl.analysis.simulation.kernels.compile_laws`). Kernel parameter vectors:

* dead-zone ``N(v)`` (eq. (5)): ``p = [m_r, m_l, b_r, b_l]`` per channel;
* fixed inverse (eqs. (7)-(8)): ``p = [m_min, theta]`` with ``theta`` channel-major, 4 per
  channel ``[m_r, m_r b_r, m_l, m_l b_l]``;
* adaptive inverse (eqs. (7)-(9)): ``p = [m_min]``, the estimates are the inputs ``thetaN``.

The family's description, :data:`FAMILY` (:class:`adaptctl.blocks.NonlinearityFamily`), is what
the designs, the ``design`` command and the scenarios use (:mod:`adaptctl.blocks.registry`).
"""

from __future__ import annotations

import functools

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.simulation.kernels import Kernel, attach_kernel, compile_laws, lazy_kernel
from adaptctl.analysis.validation import checked_signal
from adaptctl.blocks._params import (
    DEFAULT_M_MIN,
    channel_arrays,
    check_m_min,
    check_positive,
    check_scalars,
    stack_last,
)
from adaptctl.blocks._systems import _TINY, _input_values, _inverse_signals, _static
from adaptctl.blocks.adaptive_signals import _check_channels
from adaptctl.blocks.family import (
    BREAK,
    NEGATIVE,
    POSITIVE,
    SLOPE,
    NonlinearityFamily,
    Parameter,
    ThetaEntry,
)

__all__ = [
    "FAMILY",
    "DeadZone",
    "adaptive_deadzone_inverse",
    "adaptive_deadzone_inverse_kernel",
    "deadzone",
    "deadzone_characteristic",
    "deadzone_disturbance_bound",
    "deadzone_inverse",
    "deadzone_inverse_kernel",
    "deadzone_inverse_regressor",
    "deadzone_kernel",
    "deadzone_model_regressor",
    "deadzone_params",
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


# -- the law, written once: numba-compatible Python on floats (lists or float64 arrays) --------


def deadzone_output_into(t, x, u, p, out, work) -> None:
    """Dead-zone characteristic channel by channel (eq. (5)), written into ``out``.

    ``p`` holds ``[m_r, m_l, b_r, b_l]`` per channel; the values are those of
    :func:`deadzone_characteristic` term by term, a NaN input staying NaN (inside the band
    ``0.0`` would hide a diverging signal).
    """
    for i in range(len(u)):
        v = u[i]
        m_r, m_l, b_r, b_l = p[4 * i], p[4 * i + 1], p[4 * i + 2], p[4 * i + 3]
        if v >= b_r:
            out[i] = m_r * (v - b_r)
        elif v <= b_l:
            out[i] = m_l * (v - b_l)
        elif v != v:                                       # NaN
            out[i] = v
        else:
            out[i] = 0.0


def deadzone_output(t, x, u, p) -> np.ndarray:
    """:func:`deadzone_output_into` into a new array."""
    y = np.empty(len(u))
    deadzone_output_into(t, x, u, p, y, y)
    return y


def deadzone_inverse_into(ud, theta, m_min, full, out) -> None:
    """Inverse ``v`` (eqs. (7)-(8)) of each channel of ``ud`` for the estimate ``theta``.

    ``theta`` is channel-major, 4 per channel; slope estimates below ``m_min`` are used as
    ``m_min`` (a NaN estimate stays NaN). With ``full`` the outputs of the adaptive inverse
    follow ``v``: ``omega`` (channel-major) and ``a`` (eq. (9)), as
    :func:`deadzone_inverse_regressor` computes them.
    """
    M = len(ud)
    for i in range(M):
        u = ud[i]
        th0, th1, th2, th3 = theta[4 * i], theta[4 * i + 1], theta[4 * i + 2], theta[4 * i + 3]
        t1 = m_min if th0 < m_min else th0
        t3 = m_min if th2 < m_min else th2
        chi_r = 1.0 if u > 0 else 0.0
        chi_l = 1.0 if u < 0 else 0.0
        v = chi_r * (u + th1) / t1 + chi_l * (u + th3) / t3
        out[i] = v
        if full:
            w0, w2 = chi_r * v, chi_l * v
            out[M + 4 * i] = w0
            out[M + 4 * i + 1] = -chi_r
            out[M + 4 * i + 2] = w2
            out[M + 4 * i + 3] = -chi_l
            out[5 * M + i] = (t1 - th0) * w0 + (t3 - th2) * w2


def deadzone_inverse_output_into(t, x, u, p, out, work) -> None:
    """Fixed dead-zone inverse ``v`` (eqs. (7)-(8)) with ``theta = p[1:]``, into ``out``."""
    deadzone_inverse_into(u, p[1:], p[0], False, out)


def deadzone_inverse_output(t, x, u, p) -> np.ndarray:
    """:func:`deadzone_inverse_output_into` into a new array."""
    out = np.empty(len(u))
    deadzone_inverse_into(u, p[1:], p[0], False, out)
    return out


def adaptive_deadzone_inverse_output_into(t, x, u, p, out, work) -> None:
    """Adaptive inverse outputs ``[v, omegaN, aN]`` from ``u = [ud, thetaN]`` (eqs. (7)-(9))."""
    M = len(u) // 5
    deadzone_inverse_into(u[:M], u[M:], p[0], True, out)


def adaptive_deadzone_inverse_output(t, x, u, p) -> np.ndarray:
    """:func:`adaptive_deadzone_inverse_output_into` into a new array."""
    out = np.empty(6 * (len(u) // 5))
    adaptive_deadzone_inverse_output_into(t, x, u, p, out, out)
    return out


@functools.cache
def _compiled() -> dict[str, object]:
    """The law's functions compiled (numba is imported on the first kernel)."""
    laws = (deadzone_output, deadzone_output_into, deadzone_inverse_output,
            deadzone_inverse_output_into, adaptive_deadzone_inverse_output,
            adaptive_deadzone_inverse_output_into)
    compiled = compile_laws(*laws, helpers=(deadzone_output_into, deadzone_inverse_into,
                                            adaptive_deadzone_inverse_output_into))
    return {law.__name__: fn for law, fn in zip(laws, compiled, strict=True)}


def deadzone_kernel(mr, ml, br, bl) -> Kernel:
    """Kernel of :func:`deadzone` with per-channel parameters (arrays of shape (M,)).

    Examples
    --------
    >>> k = deadzone_kernel(np.ones(1), np.ones(1), np.full(1, 0.5), np.full(1, -0.5))
    >>> k.output(0.0, np.zeros(0), np.array([1.5]), k.params)
    array([1.])
    """
    c = _compiled()
    return Kernel(c["deadzone_output"], None, deadzone_params(mr, ml, br, bl),
                  output_into=c["deadzone_output_into"])


def deadzone_params(mr, ml, br, bl) -> np.ndarray:
    """The kernel parameter vector of :func:`deadzone`: ``[m_r, m_l, b_r, b_l]`` per channel.

    The parameters of a batch of dead-zones for
    :func:`adaptctl.analysis.simulation.batch.simulate_batch`.

    Examples
    --------
    >>> deadzone_params([1.0, 2.0], 1.0, 0.5, -0.5).tolist()
    [1.0, 1.0, 0.5, -0.5, 2.0, 1.0, 0.5, -0.5]
    """
    return np.column_stack(validate_deadzone(mr, ml, br, bl)).reshape(-1)


def deadzone_inverse_kernel(theta, m_min: float) -> Kernel:
    """Kernel of :func:`deadzone_inverse` (``theta`` of shape (M, 4)).

    Examples
    --------
    >>> k = deadzone_inverse_kernel(np.array([[2.0, 1.0, 1.0, -0.5]]), 1e-300)
    >>> k.output(0.0, np.zeros(0), np.array([1.0]), k.params)
    array([1.])
    """
    c = _compiled()
    return Kernel(c["deadzone_inverse_output"], None,
                  np.concatenate([[m_min], np.asarray(theta, dtype=float).reshape(-1)]),
                  output_into=c["deadzone_inverse_output_into"])


def adaptive_deadzone_inverse_kernel(m_min: float) -> Kernel:
    """Kernel of :func:`adaptive_deadzone_inverse`.

    Examples
    --------
    >>> k = adaptive_deadzone_inverse_kernel(1e-3)
    >>> k.output(0.0, np.zeros(0), np.array([1.0, 2.0, 1.0, 1.0, -0.5]), k.params)
    array([ 1.,  1., -1.,  0., -0.,  0.])
    """
    c = _compiled()
    return Kernel(c["adaptive_deadzone_inverse_output"], None, np.array([m_min], dtype=float),
                  output_into=c["adaptive_deadzone_inverse_output_into"])


# -- python-control systems -------------------------------------------------------------------


def deadzone(
    mr: ArrayLike, ml: ArrayLike, br: ArrayLike, bl: ArrayLike, *, dt: float | None = None,
    name: str = "deadzone",
) -> control.NonlinearIOSystem:
    """Dead-zone actuator ``u[i] = N_i(v[i])`` (Tao & Burkholder (2011), eq. (5)).

    Parameters
    ----------
    mr, ml, br, bl : float or sequence of float
        Per-channel slopes (``> 0``) and break points (``br >= 0 >= bl``); scalars are shared by
        all channels, the channel count is the common sequence length.
    dt : float or None, optional
        None (default): the block is memoryless, so it takes the time base of the loop it joins
        (python-control's unspecified time base); 0 for continuous time, a positive sampling
        time for discrete time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Memoryless system, inputs ``v[i]``, outputs ``u[i]``.

    Raises
    ------
    ValueError
        Invalid parameter (named in the message) or inconsistent lengths.

    Examples
    --------
    >>> sys = deadzone([1.0, 2.0], 1.0, 0.5, -0.5)
    >>> sys.input_labels, sys.output_labels
    (['v[0]', 'v[1]'], ['u[0]', 'u[1]'])
    >>> sys.output(0, [], [1.5, 1.5])
    array([1., 2.])
    """
    mr, ml, br, bl = validate_deadzone(mr, ml, br, bl)
    channels = mr.size
    p = deadzone_params(mr, ml, br, bl).tolist()

    def outfcn(t, x, u, params):
        out = [0.0] * channels
        deadzone_output_into(t, x, _input_values(u, channels, name), p, out, None)
        return np.array(out)

    return attach_kernel(
        _static(outfcn, vector_names("v", channels), vector_names("u", channels), dt, name),
        lazy_kernel(__name__, "deadzone_kernel", mr, ml, br, bl))


def _deadzone_inverse_system(channels, theta, m_min, dt, name) -> control.NonlinearIOSystem:
    """Shared body of the fixed and adaptive dead-zone inverses (see :func:`_inverse_signals`)."""
    inputs, outputs, _, _ = _inverse_signals(channels, N_PARAMS, theta)
    ninputs, noutputs = len(inputs), len(outputs)
    if theta is None:
        def outfcn(t, x, u, params):
            vals = _input_values(u, ninputs, name)
            out = [0.0] * noutputs
            deadzone_inverse_into(vals[:channels], vals[channels:], m_min, True, out)
            return np.array(out)
    else:
        fixed = np.asarray(theta, dtype=float).reshape(-1).tolist()

        def outfcn(t, x, u, params):
            out = [0.0] * noutputs
            deadzone_inverse_into(_input_values(u, ninputs, name), fixed, m_min, False, out)
            return np.array(out)

    kernel = (lazy_kernel(__name__, "adaptive_deadzone_inverse_kernel", m_min)
              if theta is None else
              lazy_kernel(__name__, "deadzone_inverse_kernel", theta, m_min))
    return attach_kernel(_static(outfcn, inputs, outputs, dt, name), kernel)


def deadzone_inverse(
    mr: ArrayLike, ml: ArrayLike, br: ArrayLike, bl: ArrayLike, *, dt: float | None = None,
    name: str = "deadzone_inverse",
) -> control.NonlinearIOSystem:
    """Dead-zone inverse with fixed parameters (Tao & Burkholder (2011), eqs. (7)-(8)).

    ``v = ud/mr + br`` for ``ud > 0``, ``0`` for ``ud = 0``, ``ud/ml + bl`` for ``ud < 0``;
    ``deadzone(p) (deadzone_inverse(p))`` is the identity.

    Parameters
    ----------
    mr, ml, br, bl : float or sequence of float
        The (believed) dead-zone parameters, validated as in :func:`deadzone`.
    dt : float or None, optional
        None (default, the time base of the loop it joins), 0 (continuous) or the sampling
        time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Memoryless system, inputs ``ud[i]``, outputs ``v[i]``.

    Examples
    --------
    >>> inv = deadzone_inverse(2.0, 1.0, 0.5, -0.5)
    >>> float(inv.output(0, [], [1.0])[0])
    1.0
    """
    mr, ml, br, bl = validate_deadzone(mr, ml, br, bl)
    theta = np.stack([mr, mr * br, ml, ml * bl], axis=-1)
    return _deadzone_inverse_system(mr.size, theta, _TINY, dt, name)


def adaptive_deadzone_inverse(
    channels: int = 1, *, m_min: float = DEFAULT_M_MIN, dt: float | None = None,
    name: str = "adaptive_deadzone_inverse",
) -> control.NonlinearIOSystem:
    """Adaptive dead-zone inverse driven by estimates ``thetaN`` (eqs. (7)-(9)).

    Per channel ``i`` the estimate is ``thetaN[4i:4i+4] = [m_r, m_r b_r, m_l, m_l b_l]`` (hat);
    the regressor is ``omegaN = [chi_r v, -chi_r, chi_l v, -chi_l]`` with ``chi_r = 1`` iff
    ``ud > 0`` and ``chi_l = 1`` iff ``ud < 0`` (see the module docstring).

    Parameters
    ----------
    channels : int, optional
        Number of channels ``M``.
    m_min : float, optional
        Projection floor for the slope estimates (``> 0``): an estimate ``<= m_min`` is used as
        ``m_min`` and the difference appears in ``aN`` so that ``ud = thetaN^T omegaN + aN``.
    dt : float or None, optional
        None (default, the time base of the loop it joins), 0 (continuous) or the sampling
        time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Memoryless system; inputs ``ud[i]``, ``thetaN[k]``; outputs ``v[i]``, ``omegaN[k]``,
        ``aN[i]``.

    Examples
    --------
    >>> inv = adaptive_deadzone_inverse(1)
    >>> inv.output(0, [], [1.0, 2.0, 1.0, 1.0, -0.5])  # v, omegaN[0..3], aN
    array([ 1.,  1., -1.,  0., -0.,  0.])
    """
    return _deadzone_inverse_system(_check_channels(channels), None, check_m_min(m_min), dt, name)


# -- the family's description (collected by adaptctl.blocks.registry) ------------------------


def _from_theta(theta: np.ndarray) -> dict[str, np.ndarray]:
    """Parameters of ``theta = [m_r, m_r b_r, m_l, m_l b_l]`` per channel (rows)."""
    t = np.asarray(theta, dtype=float)
    return dict(mr=t[:, 0], ml=t[:, 2], br=t[:, 1] / t[:, 0], bl=t[:, 3] / t[:, 2])


def _example(width: float) -> dict[str, float]:
    """A representative dead-zone of break points ``W`` and ``-0.8 W``."""
    return dict(mr=0.9, ml=1.1, br=width, bl=-0.8 * width)


#: The dead-zone family: ``theta* = [m_r, m_r b_r, m_l, m_l b_l]``, regressor ``omega =
#: [chi_r v, -chi_r, chi_l v, -chi_l]``, the identity as nominal inverse.
FAMILY = NonlinearityFamily(
    name="deadzone",
    parameters=(Parameter("mr", SLOPE, "right slope"), Parameter("ml", SLOPE, "left slope"),
                Parameter("br", BREAK, "right break point, >= 0"),
                Parameter("bl", BREAK, "left break point, <= 0")),
    theta_entries=(ThetaEntry("m_r", SLOPE, proportional=True),
                   ThetaEntry("m_r b_r", POSITIVE),
                   ThetaEntry("m_l", SLOPE, proportional=True),
                   ThetaEntry("m_l b_l", NEGATIVE)),
    nominal_theta=(1.0, 0.0, 1.0, 0.0),
    model=DeadZone, system=deadzone, inverse=deadzone_inverse,
    adaptive_inverse=adaptive_deadzone_inverse, kernel_params=deadzone_params,
    parameters_of=_from_theta, example=_example, memory=False,
    description="dead-zone: slopes m_r, m_l, break points b_r >= 0 >= b_l (eq. (5))",
)
