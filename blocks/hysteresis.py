"""Piecewise-linear hysteresis actuator characteristic, its inverse, parametrizations and blocks.

Characteristic (a piecewise-linear hysteresis in the sense of Tao & Kokotović (1995), used
channel-wise by Tao & Burkholder (2011), eqs. (5)-(6)).  Parameters: outer slope ``m > 0``,
inner slope ``0 < m_t < m``, crossings ``c_r > c_l``.

* lower (ascending) line ``u = m (v - c_r)``, followed while ``v`` increases and pushes;
* upper (descending) line ``u = m (v - c_l)``, followed while ``v`` decreases and pushes;
* inside the band between them ``u`` moves along an inner segment of slope ``m_t``,
  ``u = m_t v + q``, whose offset ``q`` is the memory.

Reversing inside the band therefore gives a minor loop along inner segments, and the outer
loop is the parallelogram with sides on the two lines.  ``m_t -> 0`` is the backlash of
:mod:`adaptctl.blocks.backlash`.  Equivalently ``u = m_t v + P(v; q)``, ``P`` a play operator
of slope ``m - m_t`` on the memory ``q = u - m_t v``:

``q <- clip(q, (m - m_t) v - m c_r, (m - m_t) v - m c_l)``, ``u = m_t v + q``.

Discrete time (exact): state ``q[k-1]`` (explicit initial memory ``q0``; ``q0 = u0 - m_t v0``
for an initial output ``u0`` at input ``v0``).  Continuous time: ``dq/dt = (clip(q, band_q(v)) -
q)/tau``, output ``u = m_t v + clip(q, band_q(v))`` (always in the band; ``O(tau)`` from the
exact operator, which it approaches as ``tau -> 0``).

Parametrization: ``theta* = [m, m c_r, m c_l, m_t]``; ``u = theta*^T omega* + a*`` with
``omega* = [(chi_r + chi_l) v, -chi_r, -chi_l, chi_t v]``, ``a* = chi_t q`` (``chi_r``/``chi_l``
mark the pushed lower/upper line, ``chi_t = 1 - chi_r - chi_l`` the inner segment).

Inverse (eqs. (7)-(9)) with estimate ``theta`` and memory estimate ``q_hat``: the model with
memory ``q_hat`` is strictly increasing in ``v``, so it is inverted exactly by

``v = min(max(v_t, v_u), v_l)``, ``v_t = (u_d - q_hat)/theta_bar_4``,
``v_u = (u_d + theta_3)/theta_bar_1``, ``v_l = (u_d + theta_2)/theta_bar_1``

(``theta_bar_1 = max(theta_1, m_min)``, ``theta_bar_4 = max(theta_4, m_min)``, the projection
floor), with ``omega = [v, -1, 0, 0]`` on the lower line, ``[v, 0, -1, 0]`` on the upper line,
``[0, 0, 0, v]`` on an inner segment, ``a = chi_t q_hat + (theta_bar - theta)^T omega``, so
``u_d = theta^T omega + a`` exactly.  Memory update ``q_hat <- u_d - theta_bar_4 v`` (discrete)
or ``dq_hat/dt = (u_d - theta_bar_4 v - q_hat)/tau`` (continuous) -- the same equation as the
model's memory, so with ``theta = theta*``, equal ``tau`` and ``q_hat(0) = q(0)`` the series
inverse -> model is the identity and ``d_N = 0``.

Bound on ``d_N = theta*^T (omega* - omega) + a* - a`` (estimates above the floor): on a line
``|d_N| <= m (c_r - c_l)`` (the output lies in the true band); on an inner segment ``d_N = q -
q_hat`` with ``q`` in the true and ``q_hat`` in the estimated memory band, so
``|d_N| <= |Delta| |v| + max(|theta_2 - m c_l|, |m c_r - theta_3|)``,
``Delta = (m - m_t) - (theta_1 - theta_4)``.  Below the floor add ``|(theta_bar - theta)^T omega|``.

Anchored parametrization (used by the adaptive inverse).  The memory ``q_hat = (theta_1 -
theta_4) v_e - theta_2`` stored on leaving a line at ``v_e`` depends on the estimates of that
instant, so with adapting estimates ``d_N = q - q_hat`` holds a parameter error times the entry
point, ``[(m - m_t) - (theta_1 - theta_4)] v_e - (m c_r - theta_2)``, which the regressor
``[0, 0, 0, v]`` does not see (it biases the inner slope estimate) and which grows with ``|v|``.
Written from the point ``v_r`` where it left the line last pushed, an inner segment is exactly
linear in ``theta*`` with no remainder (``u = m v_r - m c_r + m_t (v - v_r)`` after the lower
line), so the memory is kept as the signal pair ``(v_r, lambda)`` -- the anchor and the side,
``lambda = 1`` after the lower and ``0`` after the upper line (fractions from the continuous-time
relaxation or an initial value interpolate the two) -- which no estimate enters:

``omega = [v_r, -lambda, -(1 - lambda), v - v_r]`` on an inner segment, ``[v, -1, 0, 0]`` /
``[v, 0, -1, 0]`` on the lower/upper line, ``a = (theta_bar - theta)^T omega``; the inverse is
the one above with ``q_hat = (theta_bar_1 - theta_bar_4) v_r - lambda theta_2 - (1 - lambda)
theta_3``, and the memory update is ``(v_r, lambda) <- (v, 1)`` / ``(v, 0)`` on the lower/upper
line, unchanged on an inner segment.  A true segment and the inverse's segment that left the
same line at the same ``v`` (the true hysteresis and its inverse leave a line together, when
``v`` reverses) then give ``d_N = 0`` for every estimate.  In general ``theta*^T omega`` is the
true characteristic's segment anchored at ``(v_r, lambda)``, and (estimates above the floor,
``theta_bar_1 > theta_bar_4``) ``|d_N| <= max(m (c_r - c_l), (m - m_t) w_hat)`` with ``w_hat =
(theta_2 - theta_3)/(theta_bar_1 - theta_bar_4)`` the estimated band's width in ``v`` (on an
inner segment ``-lambda w_hat <= v - v_r <= (1 - lambda) w_hat``), on a line ``|d_N| <= m (c_r -
c_l)``: bounded by the parameter set, independent of ``|v|``.

Layout of the module: the vectorised numpy functions (:func:`hysteresis_memory`,
:func:`hysteresis_inverse_regressor`, :func:`hysteresis_anchored_inverse_regressor`, ...) and
:class:`Hysteresis` are the reference; the law the blocks evaluate is written once, channel by
channel, as numba-compatible Python (:func:`hysteresis_output_into`,
:func:`hysteresis_update_into`, :func:`hysteresis_inverse_output_into`,
:func:`hysteresis_inverse_update_into`, :func:`anchored_inverse_output_into`,
:func:`anchored_inverse_update_into`): the python-control systems (:func:`hysteresis`,
:func:`hysteresis_inverse`, :func:`adaptive_hysteresis_inverse`) call it on floats and their
numba kernels are the same functions compiled
(:func:`adaptctl.analysis.simulation.kernels.compile_laws`).  As ``np.minimum`` and
``np.maximum`` of the reference, the law keeps NaN NaN: a NaN memory, input or estimate makes
its channel's output NaN, where comparisons alone would drop it (the anchored memory holds
through a NaN input, which reaches no line, as in the reference).  Kernel parameter vectors
(header first):

* hysteresis (eqs. (5)-(6)): ``p = [M, discrete, tau, m_i, mt_i, cr_i, cl_i ...]``
  (:func:`hysteresis_params`), the state is the memory ``q``;
* fixed inverse (eqs. (7)-(9)): ``p = [M, discrete, tau, m_min, 0, theta ...]``, ``theta``
  channel-major ``[m, m cr, m cl, mt]``; the state is the memory estimate ``q_hat``;
* adaptive (anchored) inverse: ``p = [M, discrete, tau, m_min]``, the estimates ``thetaN`` are
  its inputs; the states are the anchors ``v_r`` then the sides ``lambda``.

The family's description, :data:`FAMILY` (:class:`adaptctl.blocks.NonlinearityFamily`), is what
the designs, the ``design`` command and the scenarios use (:mod:`adaptctl.blocks.registry`).
"""

from __future__ import annotations

import functools

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.signals import sampling_time, vector_names
from adaptctl.analysis.simulation.kernels import Kernel, attach_kernel, compile_laws, lazy_kernel
from adaptctl.analysis.validation import checked_signal
from adaptctl.blocks._params import (
    DEFAULT_M_MIN,
    DEFAULT_TAU,
    channel_array,
    channel_arrays,
    check_crossings,
    check_m_min,
    check_positive,
    check_scalars,
    check_tau,
    stack_last,
)
from adaptctl.blocks._systems import (
    _TINY,
    _input_values,
    _inverse_signals,
    _nonlinear,
    _state_values,
)
from adaptctl.blocks.adaptive_signals import _check_channels
from adaptctl.blocks.family import (
    BREAK,
    INNER_SLOPE,
    NEGATIVE,
    POSITIVE,
    SLOPE,
    NonlinearityFamily,
    Parameter,
    ThetaEntry,
)

__all__ = [
    "FAMILY",
    "Hysteresis",
    "INNER_ACTIVITY",
    "adaptive_hysteresis_inverse",
    "adaptive_hysteresis_inverse_kernel",
    "hysteresis",
    "hysteresis_anchored_disturbance_bound",
    "hysteresis_anchored_inverse_regressor",
    "hysteresis_anchored_model_regressor",
    "hysteresis_disturbance_bound",
    "hysteresis_inverse",
    "hysteresis_inverse_kernel",
    "hysteresis_inverse_regressor",
    "hysteresis_kernel",
    "hysteresis_memory",
    "hysteresis_model_regressor",
    "hysteresis_params",
    "hysteresis_response",
    "validate_hysteresis",
]

#: Number of parameters per channel.
N_PARAMS = 4


def validate_hysteresis(m, mt, cr, cl, channels: int | None = None):
    """Check hysteresis parameters; return float arrays of shape ``(M,)``.

    Raises
    ------
    ValueError
        ``m <= 0``, ``mt <= 0``, ``mt >= m``, ``cr <= cl`` or inconsistent lengths (the message
        names the parameter).

    Examples
    --------
    >>> validate_hysteresis(1.0, 0.5, 0.1, -0.1)[1]
    array([0.5])
    """
    m_a, mt_a, cr_a, cl_a = channel_arrays(channels, m=m, mt=mt, cr=cr, cl=cl)
    check_positive("m", m_a)
    check_positive("mt", mt_a)
    if np.any(mt_a >= m_a):
        raise InvalidValueError(
            f"parameter mt (inner slope) must be below m, got mt={mt_a.tolist()}, m={m_a.tolist()}"
        )
    check_crossings(cr_a, cl_a)
    return m_a, mt_a, cr_a, cl_a


def hysteresis_memory(v: ArrayLike, q: ArrayLike, m, mt, cr, cl) -> np.ndarray:
    """New memory ``clip(q, (m - mt) v - m cr, (m - mt) v - m cl)``; the output is ``mt v + it``.

    Examples
    --------
    >>> v = np.array([0.0, 2.0, -2.0])
    >>> q = hysteresis_memory(v, 0.0, 1.0, 0.25, 0.5, -0.5)
    >>> 0.25 * v + q
    array([ 0. ,  1.5, -1.5])
    """
    v = checked_signal(v, "v")
    q = checked_signal(q, "q")
    k = m - mt
    return np.minimum(np.maximum(q, k * v - m * cr), k * v - m * cl)


def hysteresis_response(v: ArrayLike, q0: ArrayLike, m, mt, cr, cl) -> np.ndarray:
    """Exact discrete-time hysteresis output for the samples ``v[k]`` (time along axis 0).

    Examples
    --------
    >>> hysteresis_response([0.0, 1.0, 2.0, 1.0], 0.0, 1.0, 0.5, 0.5, -0.5)
    array([0. , 0.5, 1.5, 1. ])
    """
    v = checked_signal(v, "v")
    out = np.empty(np.broadcast_shapes(v.shape, (1,) + np.shape(q0)))
    q = checked_signal(q0, "q0")
    k = m - mt
    lo = k * v - m * cr
    hi = k * v - m * cl
    for i in range(v.shape[0]):
        q = np.minimum(np.maximum(q, lo[i]), hi[i])
        out[i] = mt * v[i] + q
    return out


def hysteresis_model_regressor(
    v: ArrayLike, q: ArrayLike, m, mt, cr, cl
) -> tuple[np.ndarray, np.ndarray]:
    """``(omega*, a*)`` with output ``= theta*^T omega* + a*`` for input ``v``, memory ``q``.

    Examples
    --------
    >>> omega, a = hysteresis_model_regressor([2.0, 0.0], [0.0, 0.2], 1.0, 0.5, 0.5, -0.5)
    >>> omega @ [1.0, 0.5, -0.5, 0.5] + a  # lower line; inner segment 0.5 v + q
    array([1.5, 0.2])
    """
    v = checked_signal(v, "v")
    q = checked_signal(q, "q")
    k = m - mt
    chi_r = (q < k * v - m * cr).astype(float)
    chi_l = (q > k * v - m * cl).astype(float)
    chi_t = 1.0 - chi_r - chi_l
    omega = stack_last((chi_r + chi_l) * v, -chi_r, -chi_l, chi_t * v)
    return omega, chi_t * q


def hysteresis_inverse_regressor(
    ud: ArrayLike, q_hat: ArrayLike, theta: ArrayLike, m_min: float = DEFAULT_M_MIN
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Hysteresis inverse: ``(v, omega, a, q_hat_new)`` for ``ud``, memory ``q_hat``, ``theta``.

    Examples
    --------
    >>> theta = [1.0, 0.5, -0.5, 0.5]
    >>> v, omega, a, q = hysteresis_inverse_regressor([0.5, 0.0], [0.0, 0.0], theta)
    >>> v, q
    (array([1., 0.]), array([0., 0.]))
    >>> omega @ theta + a
    array([0.5, 0. ])
    """
    ud = checked_signal(ud, "ud")
    theta = checked_signal(theta, "theta")
    t1 = np.maximum(theta[..., 0], m_min)
    t4 = np.maximum(theta[..., 3], m_min)
    v_in = (ud - q_hat) / t4
    v_up = (ud + theta[..., 2]) / t1  # upper line: smallest admissible v
    v_lo = (ud + theta[..., 1]) / t1  # lower line: largest admissible v
    v_max = np.maximum(v_in, v_up)
    on_r = v_max > v_lo
    on_l = ~on_r & (v_up > v_in)
    v = np.where(on_r, v_lo, v_max)
    chi_r = on_r.astype(float)
    chi_l = on_l.astype(float)
    chi_t = 1.0 - chi_r - chi_l
    line_v = (chi_r + chi_l) * v
    omega = stack_last(line_v, -chi_r, -chi_l, chi_t * v)
    a = chi_t * q_hat + (t1 - theta[..., 0]) * line_v + (t4 - theta[..., 3]) * chi_t * v
    return v, omega, a, ud - t4 * v


def hysteresis_disturbance_bound(
    v: ArrayLike, theta: ArrayLike, m, mt, cr, cl, m_min: float = DEFAULT_M_MIN
) -> np.ndarray:
    """Bound on ``|d_N + (theta_bar - theta)^T omega|`` at inverse output ``v`` (module doc).

    Examples
    --------
    >>> float(hysteresis_disturbance_bound(3.0, [1.0, 0.5, -0.5, 0.5], 1.0, 0.5, 0.5, -0.5))
    1.0
    """
    v = checked_signal(v, "v")
    theta = checked_signal(theta, "theta")
    t1 = np.maximum(theta[..., 0], m_min)
    t4 = np.maximum(theta[..., 3], m_min)
    delta = (m - mt) - (t1 - t4)
    inner = np.abs(delta * v) + np.maximum(np.abs(theta[..., 1] - m * cl),
                                           np.abs(m * cr - theta[..., 2]))
    return np.maximum(m * (cr - cl), inner)


def hysteresis_anchored_model_regressor(
    v: ArrayLike, q: ArrayLike, side: ArrayLike, m, mt, cr, cl
) -> tuple[np.ndarray, np.ndarray]:
    """Anchored ``(omega*, a*)`` (``a* = 0``) of the true output for input ``v``, memory ``q``.

    ``side`` (``lambda``) names the line an inner segment is anchored to (1 lower, 0 upper);
    the anchor is where the segment ``u = m_t v + q`` meets that line, so the output is
    ``theta*^T omega*`` for every ``side`` (module docstring, anchored parametrization).

    Examples
    --------
    >>> omega, a = hysteresis_anchored_model_regressor([2.0, 0.0], [0.0, 0.2], [1.0, 1.0],
    ...                                                1.0, 0.5, 0.5, -0.5)
    >>> omega @ [1.0, 0.5, -0.5, 0.5] + a  # lower line; inner segment 0.5 v + 0.2
    array([1.5, 0.2])
    """
    v = checked_signal(v, "v")
    q = checked_signal(q, "q")
    side = checked_signal(side, "side")
    k = m - mt
    chi_r = (q < k * v - m * cr).astype(float)
    chi_l = (q > k * v - m * cl).astype(float)
    chi_t = 1.0 - chi_r - chi_l
    anchor = (q + side * m * cr + (1.0 - side) * m * cl) / k
    omega = stack_last((chi_r + chi_l) * v + chi_t * anchor, -chi_r - chi_t * side,
                       -chi_l - chi_t * (1.0 - side), chi_t * (v - anchor))
    return omega, np.zeros_like(omega[..., 0])


def hysteresis_anchored_inverse_regressor(
    ud: ArrayLike, anchor: ArrayLike, side: ArrayLike, theta: ArrayLike,
    m_min: float = DEFAULT_M_MIN,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Anchored hysteresis inverse: ``(v, omega, a, anchor_new, side_new)`` (module docstring).

    The memory is the anchor ``v_r`` and side ``lambda`` of the inner segment (eqs. (7)-(9)
    with the regressor ``[v_r, -lambda, -(1 - lambda), v - v_r]`` on inner segments), so
    ``ud = theta^T omega + a`` exactly and no estimate is stored in the memory.

    Examples
    --------
    >>> theta = [1.0, 0.5, -0.5, 0.5]
    >>> v, omega, a, anchor, side = hysteresis_anchored_inverse_regressor(
    ...     [1.5, 1.0], [0.0, 2.0], [1.0, 1.0], theta)
    >>> v, anchor, side  # up the lower line; back down an inner segment anchored at v_r = 2
    (array([2., 1.]), array([2., 2.]), array([1., 1.]))
    >>> omega @ theta + a
    array([1.5, 1. ])
    """
    ud = checked_signal(ud, "ud")
    anchor = checked_signal(anchor, "anchor")
    side = checked_signal(side, "side")
    theta = checked_signal(theta, "theta")
    t1 = np.maximum(theta[..., 0], m_min)
    t4 = np.maximum(theta[..., 3], m_min)
    base = t1 * anchor - side * theta[..., 1] - (1.0 - side) * theta[..., 2]  # segment at v_r
    v_in = anchor + (ud - base) / t4
    v_up = (ud + theta[..., 2]) / t1  # upper line: smallest admissible v
    v_lo = (ud + theta[..., 1]) / t1  # lower line: largest admissible v
    v_max = np.maximum(v_in, v_up)
    on_r = v_max > v_lo
    on_l = ~on_r & (v_up > v_in)
    v = np.where(on_r, v_lo, v_max)
    chi_r = on_r.astype(float)
    chi_l = on_l.astype(float)
    chi_t = 1.0 - chi_r - chi_l
    first = (chi_r + chi_l) * v + chi_t * anchor
    inner = chi_t * (v - anchor)
    omega = stack_last(first, -chi_r - chi_t * side, -chi_l - chi_t * (1.0 - side), inner)
    a = (t1 - theta[..., 0]) * first + (t4 - theta[..., 3]) * inner
    return v, omega, a, np.where(on_r | on_l, v, anchor), np.where(on_r, 1.0, np.where(
        on_l, 0.0, side))


def hysteresis_anchored_disturbance_bound(
    theta: ArrayLike, m, mt, cr, cl, m_min: float = DEFAULT_M_MIN
) -> np.ndarray:
    """Bound ``max(m (c_r - c_l), (m - m_t) w_hat)`` on ``|d_N|`` of the anchored inverse.

    ``w_hat = (theta_2 - theta_3)/(theta_bar_1 - theta_bar_4)`` (``inf`` unless
    ``theta_bar_1 > theta_bar_4``), on ``|u - theta*^T omega| = |d_N + a|``, ``a`` the
    projection-floor term (zero for estimates above the floor; module docstring).

    Examples
    --------
    >>> float(hysteresis_anchored_disturbance_bound([1.0, 0.5, -0.5, 0.5], 1.0, 0.5, 0.5, -0.5))
    1.0
    """
    theta = checked_signal(theta, "theta")
    k_hat = np.maximum(theta[..., 0], m_min) - np.maximum(theta[..., 3], m_min)
    with np.errstate(divide="ignore", invalid="ignore"):
        w_hat = np.where(k_hat > 0, (theta[..., 1] - theta[..., 2]) / k_hat, np.inf)
    return np.maximum(m * (cr - cl), (m - mt) * w_hat)


class Hysteresis:
    """Piecewise-linear hysteresis of one actuator channel (see the module docstring).

    Parameters
    ----------
    m : float
        Slope of the two outer lines, positive.
    mt : float
        Slope of the inner segments, ``0 < mt < m``.
    cr, cl : float
        Crossings of the lower and upper line with ``u = 0``, ``cr > cl``.

    Raises
    ------
    ValueError
        Invalid parameter (named in the message).

    Examples
    --------
    >>> h = Hysteresis(m=1.0, mt=0.5, cr=0.5, cl=-0.5)
    >>> h.theta
    array([ 1. ,  0.5, -0.5,  0.5])
    >>> h.response([0.0, 1.0, 2.0, 1.0, 0.0], q0=0.0)  # up the lower line, back on a segment
    array([0. , 0.5, 1.5, 1. , 0.5])
    >>> ud = [0.0, 0.5, 1.5, 1.0, 0.5]
    >>> h.response(h.inverse_response(ud, q0=0.0), q0=0.0)
    array([0. , 0.5, 1.5, 1. , 0.5])
    """

    n_params = N_PARAMS

    def __init__(self, m: float, mt: float, cr: float, cl: float) -> None:
        check_scalars("Hysteresis", m=m, mt=mt, cr=cr, cl=cl)
        m_a, mt_a, cr_a, cl_a = validate_hysteresis(m, mt, cr, cl, channels=1)
        self.m, self.mt = float(m_a[0]), float(mt_a[0])
        self.cr, self.cl = float(cr_a[0]), float(cl_a[0])

    def __repr__(self) -> str:
        return f"Hysteresis(m={self.m!r}, mt={self.mt!r}, cr={self.cr!r}, cl={self.cl!r})"

    @property
    def params(self) -> dict[str, float]:
        """Keyword parameters, e.g. ``adaptctl.blocks.hysteresis(**h.params)``."""
        return {"m": self.m, "mt": self.mt, "cr": self.cr, "cl": self.cl}

    @property
    def theta(self) -> np.ndarray:
        """True parameter vector ``theta* = [m, m c_r, m c_l, m_t]``."""
        return np.array([self.m, self.m * self.cr, self.m * self.cl, self.mt])

    @property
    def _p(self):
        return self.m, self.mt, self.cr, self.cl

    def memory(self, v: ArrayLike, q: ArrayLike) -> np.ndarray:
        """New memory for input ``v`` and memory ``q``; the output is ``mt v + memory``."""
        return hysteresis_memory(v, q, *self._p)

    def step(self, v: ArrayLike, q: ArrayLike) -> np.ndarray:
        """Output for input ``v`` and memory ``q``."""
        return self.mt * checked_signal(v, "v") + self.memory(v, q)

    def response(self, v: ArrayLike, q0: float = 0.0) -> np.ndarray:
        """Exact discrete-time response to the sequence ``v`` from memory ``q0``."""
        return hysteresis_response(v, q0, *self._p)

    def model_regressor(self, v: ArrayLike, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``(omega*, a*)`` with ``step(v, q) = theta*^T omega* + a*``."""
        return hysteresis_model_regressor(v, q, *self._p)

    def anchored_model_regressor(
        self, v: ArrayLike, q: ArrayLike, side: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """Anchored ``(omega*, a*)``, see :func:`hysteresis_anchored_model_regressor`."""
        return hysteresis_anchored_model_regressor(v, q, side, *self._p)

    def anchored_disturbance_bound(
        self, theta: ArrayLike, m_min: float = DEFAULT_M_MIN
    ) -> np.ndarray:
        """Bound on ``|d_N + a|`` of the anchored inverse, see
        :func:`hysteresis_anchored_disturbance_bound`."""
        return hysteresis_anchored_disturbance_bound(theta, *self._p, m_min)

    def inverse_step(
        self, ud: ArrayLike, q_hat: ArrayLike, theta: ArrayLike | None = None,
        m_min: float = DEFAULT_M_MIN,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(v, omega, a, q_hat_new)``, see :func:`hysteresis_inverse_regressor`."""
        check_m_min(m_min)
        theta = self.theta if theta is None else theta
        return hysteresis_inverse_regressor(ud, q_hat, theta, m_min)

    def inverse_response(
        self, ud: ArrayLike, q0: float = 0.0, theta: ArrayLike | None = None,
        m_min: float = DEFAULT_M_MIN,
    ) -> np.ndarray:
        """Discrete-time inverse output for the sequence ``ud`` from memory estimate ``q0``."""
        ud = checked_signal(ud, "ud")
        v = np.empty_like(ud)
        q = q0
        for k in range(ud.shape[0]):
            v[k], _, _, q = self.inverse_step(ud[k], q, theta, m_min)
        return v

    def disturbance_bound(
        self, v: ArrayLike, theta: ArrayLike, m_min: float = DEFAULT_M_MIN
    ) -> np.ndarray:
        """Bound on ``|d_N|`` at inverse output ``v``, see :func:`hysteresis_disturbance_bound`."""
        return hysteresis_disturbance_bound(v, theta, *self._p, m_min)


# -- the law, written once: numba-compatible Python on floats (lists or float64 arrays) --------

_HEAD = 3          # M, discrete, tau
_INV_HEAD = 5      # M, discrete, tau, m_min, 0 (the fixed inverse)


# The two float primitives are this module's own (not imported from the backlash): numba's
# on-disk cache of a compiled law notices changes to its own file only.
def _maximum(a, b):
    """``np.maximum`` of two floats: NaN if either is NaN, ``b`` at a tie (as numpy)."""
    return a if a > b or a != a else b


def _minimum(a, b):
    """``np.minimum`` of two floats: NaN if either is NaN, ``b`` at a tie (as numpy)."""
    return a if a < b or a != a else b


def _memory(q, v, m, mt, cr, cl):
    """``clip(q, (m - mt) v - m cr, (m - mt) v - m cl)`` of floats, as :func:`hysteresis_memory`
    (NaN for NaN)."""
    k = m - mt
    return _minimum(_maximum(q, k * v - m * cr), k * v - m * cl)


def hysteresis_output_into(t, x, u, p, out, work) -> None:
    """Output ``mt v + clip(q, ...)`` channel by channel (eqs. (5)-(6)), into ``out``.

    ``p`` as :func:`hysteresis_params`; the values are those of :func:`hysteresis_memory`.
    """
    for i in range(int(p[0])):
        o = _HEAD + 4 * i
        mt = p[o + 1]
        out[i] = mt * u[i] + _memory(x[i], u[i], p[o], mt, p[o + 2], p[o + 3])


def hysteresis_output(t, x, u, p) -> np.ndarray:
    """:func:`hysteresis_output_into` into a new array."""
    y = np.empty(int(p[0]))
    hysteresis_output_into(t, x, u, p, y, y)
    return y


def hysteresis_update_into(t, x, u, p, out, work) -> None:
    """Next memory (discrete time) or its relaxation ``(clip(q, ...) - q)/tau``, into ``out``."""
    discrete = p[1] != 0.0
    for i in range(int(p[0])):
        o = _HEAD + 4 * i
        new = _memory(x[i], u[i], p[o], p[o + 1], p[o + 2], p[o + 3])
        out[i] = new if discrete else (new - x[i]) / p[2]


def hysteresis_update(t, x, u, p) -> np.ndarray:
    """:func:`hysteresis_update_into` into a new array."""
    dx = np.empty(int(p[0]))
    hysteresis_update_into(t, x, u, p, dx, dx)
    return dx


def _segment(v_in, ud, th1, th2, t1):
    """``v``, ``chi_r``, ``chi_l``: the inner segment's ``v_in`` unless a line is reached."""
    v_up = (ud + th2) / t1                       # upper line: smallest admissible v
    v_lo = (ud + th1) / t1                       # lower line: largest admissible v
    v_max = _maximum(v_in, v_up)
    on_r = v_max > v_lo
    on_l = (not on_r) and v_up > v_in
    v = v_lo if on_r else v_max
    return v, 1.0 if on_r else 0.0, 1.0 if on_l else 0.0


def _inverse(ud, q, th0, th1, th2, th3, m_min):
    """``v``, ``chi_r``, ``chi_l``, ``t1``, ``t4`` of :func:`hysteresis_inverse_regressor`."""
    t1 = _maximum(th0, m_min)
    t4 = _maximum(th3, m_min)
    v, chi_r, chi_l = _segment((ud - q) / t4, ud, th1, th2, t1)
    return v, chi_r, chi_l, t1, t4


def hysteresis_inverse_output_into(t, x, u, p, out, work) -> None:
    """Fixed inverse output ``v`` channel by channel (eqs. (7)-(8)), into ``out``."""
    m_min = p[3]
    for i in range(int(p[0])):
        o = _INV_HEAD + 4 * i
        out[i] = _inverse(u[i], x[i], p[o], p[o + 1], p[o + 2], p[o + 3], m_min)[0]


def hysteresis_inverse_output(t, x, u, p) -> np.ndarray:
    """:func:`hysteresis_inverse_output_into` into a new array."""
    out = np.empty(int(p[0]))
    hysteresis_inverse_output_into(t, x, u, p, out, out)
    return out


def hysteresis_inverse_update_into(t, x, u, p, out, work) -> None:
    """Memory estimate ``ud - max(mt, m_min) v`` (discrete) or its relaxation (continuous)."""
    discrete = p[1] != 0.0
    m_min = p[3]
    for i in range(int(p[0])):
        o = _INV_HEAD + 4 * i
        v, _, _, _, t4 = _inverse(u[i], x[i], p[o], p[o + 1], p[o + 2], p[o + 3], m_min)
        new = u[i] - t4 * v
        out[i] = new if discrete else (new - x[i]) / p[2]


def hysteresis_inverse_update(t, x, u, p) -> np.ndarray:
    """:func:`hysteresis_inverse_update_into` into a new array."""
    dx = np.empty(int(p[0]))
    hysteresis_inverse_update_into(t, x, u, p, dx, dx)
    return dx


def _anchored(ud, anchor, side, th0, th1, th2, th3, m_min):
    """``v``, ``chi_r``, ``chi_l``, ``t1``, ``t4`` of
    :func:`hysteresis_anchored_inverse_regressor`."""
    t1 = _maximum(th0, m_min)
    t4 = _maximum(th3, m_min)
    base = t1 * anchor - side * th1 - (1.0 - side) * th2
    v, chi_r, chi_l = _segment(anchor + (ud - base) / t4, ud, th1, th2, t1)
    return v, chi_r, chi_l, t1, t4


def anchored_inverse_output_into(t, x, u, p, out, work) -> None:
    """Adaptive inverse outputs ``[v, omegaN, aN]`` from ``u = [ud, thetaN]`` (eqs. (7)-(9)).

    The values are those of :func:`hysteresis_anchored_inverse_regressor` term by term.
    """
    M = int(p[0])
    m_min = p[3]
    for i in range(M):
        o = M + 4 * i
        th0, th1, th2, th3 = u[o], u[o + 1], u[o + 2], u[o + 3]
        anchor, side = x[i], x[M + i]
        v, chi_r, chi_l, t1, t4 = _anchored(u[i], anchor, side, th0, th1, th2, th3, m_min)
        chi_t = 1.0 - chi_r - chi_l
        first = (chi_r + chi_l) * v + chi_t * anchor
        inner = chi_t * (v - anchor)
        out[i] = v
        out[o] = first
        out[o + 1] = -chi_r - chi_t * side
        out[o + 2] = -chi_l - chi_t * (1.0 - side)
        out[o + 3] = inner
        out[5 * M + i] = (t1 - th0) * first + (t4 - th3) * inner


def anchored_inverse_output(t, x, u, p) -> np.ndarray:
    """:func:`anchored_inverse_output_into` into a new array."""
    out = np.empty(6 * int(p[0]))
    anchored_inverse_output_into(t, x, u, p, out, out)
    return out


def anchored_inverse_update_into(t, x, u, p, out, work) -> None:
    """Next anchor and side (discrete time) or their relaxation (continuous time), into ``out``.

    On an inner segment (and for a NaN ``v``, which reaches no line) the memory holds, as in
    :func:`hysteresis_anchored_inverse_regressor`.
    """
    M = int(p[0])
    discrete = p[1] != 0.0
    m_min = p[3]
    for i in range(M):
        o = M + 4 * i
        anchor, side = x[i], x[M + i]
        v, chi_r, chi_l, _, _ = _anchored(u[i], anchor, side, u[o], u[o + 1], u[o + 2],
                                          u[o + 3], m_min)
        new_anchor = v if (chi_r + chi_l) != 0.0 else anchor
        new_side = 1.0 if chi_r != 0.0 else (0.0 if chi_l != 0.0 else side)
        if discrete:
            out[i], out[M + i] = new_anchor, new_side
        else:
            out[i], out[M + i] = (new_anchor - anchor) / p[2], (new_side - side) / p[2]


def anchored_inverse_update(t, x, u, p) -> np.ndarray:
    """:func:`anchored_inverse_update_into` into a new array."""
    dx = np.empty(2 * int(p[0]))
    anchored_inverse_update_into(t, x, u, p, dx, dx)
    return dx


_LAWS = (hysteresis_output, hysteresis_output_into, hysteresis_update, hysteresis_update_into,
         hysteresis_inverse_output, hysteresis_inverse_output_into, hysteresis_inverse_update,
         hysteresis_inverse_update_into, anchored_inverse_output, anchored_inverse_output_into,
         anchored_inverse_update, anchored_inverse_update_into)


@functools.cache
def _compiled() -> dict[str, object]:
    """The law's functions compiled (numba is imported on the first kernel)."""
    compiled = compile_laws(*_LAWS, helpers=(
        _maximum, _minimum, _memory, _segment, _inverse, _anchored, hysteresis_output_into,
        hysteresis_update_into, hysteresis_inverse_output_into, hysteresis_inverse_update_into,
        anchored_inverse_output_into, anchored_inverse_update_into))
    return {law.__name__: fn for law, fn in zip(_LAWS, compiled, strict=True)}


def hysteresis_params(m: ArrayLike, mt: ArrayLike, cr: ArrayLike, cl: ArrayLike, *,
                      dt: float = 0, tau: float = DEFAULT_TAU) -> np.ndarray:
    """The kernel parameter vector of :func:`hysteresis`: ``[M, discrete, tau]`` then
    ``[m_i, mt_i, cr_i, cl_i]`` per channel.

    The parameters of a batch of hystereses for
    :func:`adaptctl.analysis.simulation.batch.simulate_batch` (``dt`` and ``tau`` those of the
    compiled block); validated as in :func:`hysteresis`.

    Examples
    --------
    >>> hysteresis_params(1.0, 0.5, [0.5, 0.25], -0.5).tolist()
    [2.0, 0.0, 0.01, 1.0, 0.5, 0.5, -0.5, 1.0, 0.5, 0.25, -0.5]
    """
    m, mt, cr, cl = validate_hysteresis(m, mt, cr, cl)
    head = [m.size, float(sampling_time(dt) != 0), check_tau(tau)]
    return np.concatenate([head, np.column_stack([m, mt, cr, cl]).reshape(-1)])


def _inverse_params(channels: int, theta, m_min: float, dt: float, tau: float) -> np.ndarray:
    """``[M, discrete, tau, m_min, 0, theta ...]`` of the fixed inverse."""
    head = [channels, float(dt != 0), tau, m_min, 0.0]
    return np.concatenate([head, np.asarray(theta, dtype=float).reshape(-1)])


def _anchored_params(channels: int, m_min: float, dt: float, tau: float) -> np.ndarray:
    """``[M, discrete, tau, m_min]`` of the adaptive (anchored) inverse."""
    return np.array([channels, float(dt != 0), tau, m_min], dtype=float)


def hysteresis_kernel(m, mt, cr, cl, dt: float, tau: float) -> Kernel:
    """Kernel of :func:`hysteresis` (per-channel arrays of shape (M,)).

    Examples
    --------
    >>> one = np.ones(1)
    >>> k = hysteresis_kernel(one, 0.5 * one, 0.5 * one, -0.5 * one, 1.0, 0.01)
    >>> k.output(0.0, np.zeros(1), np.array([2.0]), k.params)
    array([1.5])
    """
    c = _compiled()
    return Kernel(c["hysteresis_output"], c["hysteresis_update"],
                  hysteresis_params(m, mt, cr, cl, dt=dt, tau=tau),
                  output_into=c["hysteresis_output_into"],
                  update_into=c["hysteresis_update_into"])


def hysteresis_inverse_kernel(channels: int, theta, m_min: float, dt: float,
                              tau: float) -> Kernel:
    """Kernel of :func:`hysteresis_inverse` (``theta`` of shape (M, 4)).

    Examples
    --------
    >>> k = hysteresis_inverse_kernel(1, [[1.0, 0.5, -0.5, 0.5]], 1e-3, 1.0, 0.01)
    >>> k.output(0.0, np.zeros(1), np.array([0.25]), k.params)
    array([0.5])
    """
    c = _compiled()
    return Kernel(c["hysteresis_inverse_output"], c["hysteresis_inverse_update"],
                  _inverse_params(channels, theta, m_min, dt, tau),
                  output_into=c["hysteresis_inverse_output_into"],
                  update_into=c["hysteresis_inverse_update_into"])


def adaptive_hysteresis_inverse_kernel(channels: int, m_min: float, dt: float,
                                       tau: float) -> Kernel:
    """Kernel of :func:`adaptive_hysteresis_inverse` (the anchored inverse).

    Examples
    --------
    >>> k = adaptive_hysteresis_inverse_kernel(1, 1e-3, 1.0, 0.01)
    >>> k.output(0.0, np.array([1.0, 1.0]), np.array([0.25, 1.0, 0.5, -0.5, 0.5]), k.params)
    array([ 0.5,  1. , -1. , -0. , -0.5,  0. ])
    """
    c = _compiled()
    return Kernel(c["anchored_inverse_output"], c["anchored_inverse_update"],
                  _anchored_params(channels, m_min, dt, tau),
                  output_into=c["anchored_inverse_output_into"],
                  update_into=c["anchored_inverse_update_into"])


# -- python-control systems -------------------------------------------------------------------


def hysteresis(
    m: ArrayLike, mt: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, q0: ArrayLike = 0.0,
    dt: float = 0, tau: float = DEFAULT_TAU, name: str = "hysteresis",
) -> control.NonlinearIOSystem:
    """Piecewise-linear hysteresis actuator with memory state (see the module docstring).

    State ``q[i]`` (memory, ``u = mt v + q`` on an inner segment).  Discrete time: exact,
    ``q[k] = clip(q[k-1], (m - mt) v - m cr, (m - mt) v - m cl)``, ``u = mt v + q[k]``.
    Continuous time: ``dq/dt = (clip(q, ...) - q)/tau``, output ``mt v + clip(q, ...)``.
    The initial memory ``q0`` (``q0 = u0 - mt v0`` for output ``u0`` at input ``v0``) is stored
    as ``sys.x0``.

    Parameters
    ----------
    m, mt, cr, cl : float or sequence of float
        Per-channel outer slope, inner slope (``0 < mt < m``) and crossings (``cr > cl``).
    q0 : float or sequence of float, optional
        Initial memory per channel, default 0.
    dt : float, optional
        0 for continuous time (default) or the sampling time.
    tau : float, optional
        Relaxation time constant of the continuous-time memory.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v[i]``, outputs ``u[i]``, states ``q[i]``.

    Examples
    --------
    >>> sys = hysteresis(1.0, 0.5, 0.5, -0.5, dt=1)
    >>> resp = control.input_output_response(sys, np.arange(4), [0.0, 2.0, 1.0, 0.0], X0=0.0)
    >>> np.asarray(resp.outputs)
    array([0. , 1.5, 1. , 0.5])
    """
    m, mt, cr, cl = validate_hysteresis(m, mt, cr, cl)
    channels = m.size
    dt = sampling_time(dt)
    tau = check_tau(tau)
    p = hysteresis_params(m, mt, cr, cl, dt=dt, tau=tau).tolist()

    def updfcn(t, x, u, params):
        out = [0.0] * channels
        hysteresis_update_into(t, _state_values(x), _input_values(u, channels, name), p, out,
                               None)
        return np.array(out)

    def outfcn(t, x, u, params):
        out = [0.0] * channels
        hysteresis_output_into(t, _state_values(x), _input_values(u, channels, name), p, out,
                               None)
        return np.array(out)

    sys = _nonlinear(
        updfcn, outfcn, vector_names("v", channels), vector_names("u", channels),
        vector_names("q", channels), dt, name, channel_array("q0", q0, channels),
    )
    return attach_kernel(sys, lazy_kernel(__name__, "hysteresis_kernel", m, mt, cr, cl, dt, tau))


def _hysteresis_inverse_system(channels, theta, m_min, dt, tau, name, q0):
    """Body of the fixed hysteresis inverse (see :func:`_inverse_signals`)."""
    inputs, outputs, _, _ = _inverse_signals(channels, N_PARAMS, theta)
    dt = sampling_time(dt)
    tau = check_tau(tau)
    p = _inverse_params(channels, theta, m_min, dt, tau).tolist()

    def updfcn(t, x, u, params):
        out = [0.0] * channels
        hysteresis_inverse_update_into(t, _state_values(x), _input_values(u, channels, name), p,
                                       out, None)
        return np.array(out)

    def outfcn(t, x, u, params):
        out = [0.0] * channels
        hysteresis_inverse_output_into(t, _state_values(x), _input_values(u, channels, name), p,
                                       out, None)
        return np.array(out)

    sys = _nonlinear(
        updfcn, outfcn, inputs, outputs, vector_names("q_hat", channels), dt, name,
        channel_array("q0", q0, channels),
    )
    return attach_kernel(sys, lazy_kernel(__name__, "hysteresis_inverse_kernel", channels, theta,
                                          m_min, dt, tau))


def hysteresis_inverse(
    m: ArrayLike, mt: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, q0: ArrayLike = 0.0,
    dt: float = 0, tau: float = DEFAULT_TAU, name: str = "hysteresis_inverse",
) -> control.NonlinearIOSystem:
    """Hysteresis inverse with fixed parameters (eqs. (7)-(8)).

    State ``q_hat[i]``, the inverse's copy of the actuator memory; the output ``v`` is the
    unique input at which the model with memory ``q_hat`` produces ``ud``.  Correct
    initialisation for ``series(inverse, hysteresis)``: ``q_hat(0) = q(0)`` (and equal ``tau``);
    ``sys.x0`` holds ``q_hat(0) = q0``.

    Parameters
    ----------
    m, mt, cr, cl : float or sequence of float
        The (believed) hysteresis parameters, validated as in :func:`hysteresis`.
    q0 : float or sequence of float, optional
        Initial memory estimate, default 0 (matching :func:`hysteresis`).
    dt : float, optional
        0 (continuous, default) or the sampling time.
    tau : float, optional
        Relaxation time constant of ``q_hat`` in continuous time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ud[i]``, outputs ``v[i]``, states ``q_hat[i]``.

    Examples
    --------
    >>> p = (1.0, 0.5, 0.5, -0.5)
    >>> ser = control.series(hysteresis_inverse(*p, dt=1), hysteresis(*p, dt=1))
    >>> resp = control.input_output_response(ser, np.arange(4), [0.0, 1.5, 1.0, 0.5], X0=0.0)
    >>> np.asarray(resp.outputs)
    array([0. , 1.5, 1. , 0.5])
    """
    m, mt, cr, cl = validate_hysteresis(m, mt, cr, cl)
    theta = np.stack([m, m * cr, m * cl, mt], axis=-1)
    return _hysteresis_inverse_system(m.size, theta, _TINY, dt, tau, name, q0)


def _side_array(side0, channels: int) -> np.ndarray:
    side = channel_array("side0", side0, channels)
    if np.any((side < 0) | (side > 1)):
        raise InvalidValueError(f"parameter side0 (1 lower line, 0 upper line) must lie in "
                                f"[0, 1], got side0={side.tolist()}")
    return side


def adaptive_hysteresis_inverse(
    channels: int = 1, *, m_min: float = DEFAULT_M_MIN, anchor0: ArrayLike = 0.0,
    side0: ArrayLike = 0.5, dt: float = 0, tau: float = DEFAULT_TAU,
    name: str = "adaptive_hysteresis_inverse",
) -> control.NonlinearIOSystem:
    """Adaptive hysteresis inverse driven by estimates ``thetaN`` (eqs. (7)-(9)).

    Per channel ``thetaN[4i:4i+4]`` estimates ``[m, m cr, m cl, mt]``.  The memory is the
    anchored inner segment (module docstring, anchored parametrization): the point ``v_r`` where
    the last line was left and its side ``lambda`` (1 lower, 0 upper), which no estimate enters, so
    ``d_N`` stays bounded by the parameter set.  Regressor ``omegaN`` is ``[v, -1, 0, 0]``
    (lower line), ``[v, 0, -1, 0]`` (upper line) or ``[v_r, -lambda, -(1 - lambda), v - v_r]``
    (inner segment) and ``aN`` the projection-floor correction, so ``ud = thetaN^T omegaN + aN``.
    Both slope estimates are floored at ``m_min``.  Continuous time: ``v_r`` and ``lambda``
    relax with time constant ``tau`` to their update values.

    Parameters
    ----------
    channels : int, optional
        Number of channels ``M``.
    m_min : float, optional
        Projection floor of the slope estimates ``m`` and ``mt`` (``> 0``).
    anchor0, side0 : float or sequence of float, optional
        Initial anchor ``v_r`` (default 0) and side ``lambda`` in ``[0, 1]`` (default 1/2, the
        segment midway between the two anchored at ``v_r``; the first line reached sets both).
    dt : float, optional
        0 (continuous, default) or the sampling time.
    tau : float, optional
        Relaxation time constant of the memory in continuous time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ud[i]``, ``thetaN[k]``; outputs ``v[i]``, ``omegaN[k]``, ``aN[i]``; states
        ``v_r[i]`` then ``lambda[i]``; ``sys.x0`` holds ``anchor0`` then ``side0``.

    Raises
    ------
    ValueError
        Bad ``channels``, ``m_min``, ``tau`` or ``side0`` outside ``[0, 1]``.

    Examples
    --------
    >>> inv = adaptive_hysteresis_inverse(1, dt=1)
    >>> # anchored at v_r = 1 on the lower line: v = v_r + (ud - (m v_r - m cr))/mt
    >>> inv.output(0, [1.0, 1.0], [0.25, 1.0, 0.5, -0.5, 0.5])
    array([ 0.5,  1. , -1. , -0. , -0.5,  0. ])
    """
    channels = _check_channels(channels)
    m_min = check_m_min(m_min)
    inputs, outputs, _, _ = _inverse_signals(channels, N_PARAMS)
    ninputs, noutputs = len(inputs), len(outputs)
    dt = sampling_time(dt)
    tau = check_tau(tau)
    p = _anchored_params(channels, m_min, dt, tau).tolist()

    def updfcn(t, x, u, params):
        out = [0.0] * (2 * channels)
        anchored_inverse_update_into(t, _state_values(x), _input_values(u, ninputs, name), p,
                                     out, None)
        return np.array(out)

    def outfcn(t, x, u, params):
        out = [0.0] * noutputs
        anchored_inverse_output_into(t, _state_values(x), _input_values(u, ninputs, name), p,
                                     out, None)
        return np.array(out)

    x0 = np.concatenate((channel_array("anchor0", anchor0, channels), _side_array(side0, channels)))
    sys = _nonlinear(
        updfcn, outfcn, inputs, outputs,
        vector_names("v_r", channels) + vector_names("lambda", channels), dt, name, x0,
    )
    return attach_kernel(sys, lazy_kernel(__name__, "adaptive_hysteresis_inverse_kernel",
                                          channels, m_min, dt, tau))


# -- the family's description (collected by adaptctl.blocks.registry) ------------------------

#: The anchored inverse's inner-segment entry ``chi_t (v - v_r)`` is zero on the outer lines and,
#: inside the band, at most the band's width: RMS about ``INNER_ACTIVITY u_j`` (on the 747
#: scenario 0.02 and 0.08 rad against commands of 0.12 and 0.10 rad RMS).
INNER_ACTIVITY = 0.07


def _from_theta(theta: np.ndarray) -> dict[str, np.ndarray]:
    """Parameters of ``theta = [m, m c_r, m c_l, m_t]`` per channel (rows)."""
    t = np.asarray(theta, dtype=float)
    return dict(m=t[:, 0], mt=t[:, 3], cr=t[:, 1] / t[:, 0], cl=t[:, 2] / t[:, 0])


def _example(width: float) -> dict[str, float]:
    """A representative hysteresis of crossings ``W`` and ``-0.8 W``."""
    return dict(m=0.9, mt=0.3, cr=width, cl=-0.8 * width)


#: The hysteresis family: ``theta* = [m, m c_r, m c_l, m_t]``, the anchored regressor
#: ``omega = [v, -1, 0, 0]`` / ``[v, 0, -1, 0]`` / ``[v_r, -lambda, -(1 - lambda), v - v_r]``;
#: nominal inverse: unit outer slope, no band, inner slope 1/2.
FAMILY = NonlinearityFamily(
    name="hysteresis",
    parameters=(Parameter("m", SLOPE, "outer slope"),
                Parameter("mt", INNER_SLOPE, "inner slope, below m"),
                Parameter("cr", BREAK, "crossing of the lower line"),
                Parameter("cl", BREAK, "crossing of the upper line, below cr")),
    theta_entries=(ThetaEntry("m", SLOPE, proportional=True), ThetaEntry("m c_r", POSITIVE),
                   ThetaEntry("m c_l", NEGATIVE),
                   ThetaEntry("m_t", INNER_SLOPE, INNER_ACTIVITY, proportional=True)),
    nominal_theta=(1.0, 0.0, 0.0, 0.5),
    model=Hysteresis, system=hysteresis, inverse=hysteresis_inverse,
    adaptive_inverse=adaptive_hysteresis_inverse, kernel_params=hysteresis_params,
    parameters_of=_from_theta, example=_example, memory=True,
    description="hysteresis: outer slope m, inner slope m_t < m, crossings c_r > c_l",
)
