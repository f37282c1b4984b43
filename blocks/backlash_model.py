"""Backlash actuator characteristic, its inverse and their linear parametrizations.

Backlash of Tao & Kokotović (1993), used channel-wise by Tao & Burkholder (2011), eqs. (5)-(6):
slope ``m > 0`` and crossings ``c_r > c_l`` (usually ``c_r > 0 > c_l``).  The output moves
along the lower line ``u = m (v - c_r)`` while ``v`` increases and pushes, along the upper line
``u = m (v - c_l)`` while ``v`` decreases and pushes, and holds in between.  With the band
``[lo(v), hi(v)] = [m (v - c_r), m (v - c_l)]`` this is the play (stop) operator.

Discrete time (exact).  The state is the last output ``u[k-1]`` and

``u[k] = clip(u[k-1], lo(v[k]), hi(v[k]))``  (explicit initial state ``u[-1] = u0``).

Continuous time.  The play operator needs ``dv/dt``; instead the state ``x`` relaxes onto the
band, ``dx/dt = (clip(x, lo(v), hi(v)) - x)/tau``, with output ``u = clip(x, lo(v), hi(v))``.
The output always lies in the band, holds while ``v`` moves inside it and is pushed by the band
edge; its distance to the exact play operator is ``O(tau m |dv/dt|)`` after each reversal and
vanishes as ``tau -> 0`` (default ``tau = 1e-2``, choose it well below the closed-loop time
constants).

Parametrization of the model: ``theta* = [m, m c_r, m c_l]``, ``u = theta*^T omega* + a*`` with
``omega* = [(chi_r + chi_l) v, -chi_r, -chi_l]``, ``a* = (1 - chi_r - chi_l) x`` where
``chi_r = 1`` iff the band pushes up (``x < lo(v)``), ``chi_l = 1`` iff it pushes down
(``x > hi(v)``), ``x`` the memory (``u[k-1]`` in discrete time).

Inverse (eqs. (7)-(9)).  Its state ``w`` is its estimate of the actuator output (the last
``u_d``).  With ``sigma = sign(u_d - w)`` (in discrete time: the previous ``sigma`` when
``u_d[k] = u_d[k-1]``, so ``v`` holds for fixed estimates; ``sigma = 0`` before any movement),
``chi_r = (1 + sigma)/2``, ``chi_l = (1 - sigma)/2``:

``v = (u_d + chi_r theta_2 + chi_l theta_3) / theta_bar_1``, ``omega = [v, -chi_r, -chi_l]``,
``a = (theta_bar_1 - theta_1) v``,

i.e. ``v = (u_d + m c_r)/m`` when ``u_d`` increases, ``(u_d + m c_l)/m`` when it decreases and
the middle of the estimated band when it has never moved.  ``theta_bar_1 = max(theta_1,
m_min)`` is the projection floor; ``a = 0`` above it; ``u_d = theta^T omega + a`` exactly.
Discrete state update ``w[k+1] = u_d[k]``; continuous ``dw/dt = (u_d - w)/tau`` (``w`` lags
``u_d``, so ``sign(u_d - w)`` is the direction of motion of ``u_d``; a tie ``u_d = w`` happens
only at rest, where the band centre is used, which leaves a correctly initialised actuator
where it is).  With exact parameters, equal ``tau`` and ``w(0) = x(0)`` the series inverse ->
model is the identity in both time domains (the inverse is chosen so that ``clip(w, lo(v),
hi(v)) = u_d``; then ``w`` and ``x`` obey the same equation).

Control error: ``u - u_d = -(theta - theta*)^T omega + d_N``, ``d_N = theta*^T (omega* - omega) +
a* - a``.  Because ``u`` lies in the true band at ``v`` and ``theta*^T omega = m (v - c_r)``,
``m (v - c_l)`` or the band centre, ``|d_N + a| <= m (c_r - c_l)`` for *every* estimate
(``a = 0`` above the floor), and ``d_N = 0`` for ``theta = theta*`` after correct
initialisation (``w = x``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.validation import checked_signal
from adaptctl.blocks._params import (
    DEFAULT_M_MIN,
    channel_arrays,
    check_crossings,
    check_m_min,
    check_positive,
    check_scalars,
    stack_last,
)

__all__ = [
    "Backlash",
    "play",
    "play_response",
    "backlash_model_regressor",
    "backlash_inverse_regressor",
    "validate_backlash",
]

#: Number of parameters per channel.
N_PARAMS = 3


def validate_backlash(m, cr, cl, channels: int | None = None):
    """Check backlash parameters; return float arrays of shape ``(M,)``.

    Raises
    ------
    ValueError
        ``m <= 0``, ``cr <= cl`` or inconsistent lengths (the message names the parameter).

    Examples
    --------
    >>> validate_backlash(1.0, [0.1, 0.2], -0.1)[1]
    array([0.1, 0.2])
    """
    m_a, cr_a, cl_a = channel_arrays(channels, m=m, cr=cr, cl=cl)
    check_positive("m", m_a)
    check_crossings(cr_a, cl_a)
    return m_a, cr_a, cl_a


def play(v: ArrayLike, x: ArrayLike, m, cr, cl) -> np.ndarray:
    """One step of the backlash (play) operator: ``clip(x, m (v - cr), m (v - cl))``.

    Examples
    --------
    >>> play([0.0, 2.0, -2.0], 0.0, 1.0, 0.5, -0.5)
    array([ 0. ,  1.5, -1.5])
    """
    v = checked_signal(v, "v")
    x = checked_signal(x, "x")
    return np.minimum(np.maximum(x, m * (v - cr)), m * (v - cl))


def play_response(v: ArrayLike, u0: ArrayLike, m, cr, cl) -> np.ndarray:
    """Exact discrete-time backlash response to the samples ``v[k]`` (time along axis 0).

    ``u[k] = clip(u[k-1], m (v[k] - cr), m (v[k] - cl))`` with ``u[-1] = u0``.  For a
    piecewise-linear input through these samples this is also the exact continuous-time play
    operator at the sample times.

    Examples
    --------
    >>> play_response([0.0, 1.0, 2.0, 1.5, 0.0], 0.0, 1.0, 0.5, -0.5)
    array([0. , 0.5, 1.5, 1.5, 0.5])
    """
    v = checked_signal(v, "v")
    out = np.empty(np.broadcast_shapes(v.shape, (1,) + np.shape(u0)))
    x = checked_signal(u0, "u0")
    lo = m * (v - cr)
    hi = m * (v - cl)
    for k in range(v.shape[0]):
        x = np.minimum(np.maximum(x, lo[k]), hi[k])
        out[k] = x
    return out


def backlash_model_regressor(
    v: ArrayLike, x: ArrayLike, m, cr, cl
) -> tuple[np.ndarray, np.ndarray]:
    """``(omega*, a*)`` with ``play(v, x) = theta*^T omega* + a*`` (``x`` the memory).

    Examples
    --------
    >>> omega, a = backlash_model_regressor([2.0, 0.1], [0.0, 0.3], 1.0, 0.5, -0.5)
    >>> omega @ [1.0, 0.5, -0.5] + a  # pushed on the lower line; held at 0.3
    array([1.5, 0.3])
    """
    v = checked_signal(v, "v")
    x = checked_signal(x, "x")
    chi_r = (x < m * (v - cr)).astype(float)
    chi_l = (x > m * (v - cl)).astype(float)
    moving = chi_r + chi_l
    omega = stack_last(moving * v, -chi_r, -chi_l)
    return omega, (1.0 - moving) * x


def backlash_inverse_regressor(
    ud: ArrayLike,
    w: ArrayLike,
    theta: ArrayLike,
    m_min: float = DEFAULT_M_MIN,
    side: ArrayLike = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Backlash inverse ``(v, omega, a, sigma)`` for desired ``ud``, memory ``w`` and ``theta``.

    ``sigma = sign(ud - w)``, replaced by ``side`` where ``ud == w`` (``side = 0``: the middle
    of the estimated band).  ``theta[..., 0]`` below ``m_min`` is used as ``m_min``.

    Examples
    --------
    >>> v, omega, a, sigma = backlash_inverse_regressor([1.0, -1.0], [0.0, 0.0], [2.0, 1.0, -1.0])
    >>> v, sigma
    (array([ 1., -1.]), array([ 1., -1.]))
    >>> omega @ [2.0, 1.0, -1.0] + a
    array([ 1., -1.])
    """
    ud = checked_signal(ud, "ud")
    theta = checked_signal(theta, "theta")
    sigma = np.sign(ud - w)
    sigma = np.where(sigma == 0.0, side, sigma)
    chi_r = 0.5 * (1.0 + sigma)
    chi_l = 0.5 * (1.0 - sigma)
    t1 = np.maximum(theta[..., 0], m_min)
    v = (ud + chi_r * theta[..., 1] + chi_l * theta[..., 2]) / t1
    omega = stack_last(v, -chi_r, -chi_l)
    a = (t1 - theta[..., 0]) * v
    return v, omega, a, sigma


class Backlash:
    """Backlash characteristic of one actuator channel (play operator).

    Parameters
    ----------
    m : float
        Slope, positive.
    cr, cl : float
        Right and left crossings of the two lines with ``u = 0``, ``cr > cl``.

    Raises
    ------
    ValueError
        ``m <= 0`` or ``cr <= cl`` (the message names the parameter).

    Notes
    -----
    Tao & Burkholder (2011), eqs. (5)-(11); the module docstring gives the discrete and
    continuous semantics, the inverse and the bound ``|d_N + a| <= m (c_r - c_l)``.

    Examples
    --------
    >>> bl = Backlash(m=2.0, cr=0.5, cl=-0.5)
    >>> bl.theta
    array([ 2.,  1., -1.])
    >>> bl.response([0.0, 1.0, 0.8, 0.0], u0=0.0)
    array([0., 1., 1., 1.])
    >>> bl.response(bl.inverse_response([0.0, 1.0, 0.8, 0.0], w0=0.0), u0=0.0)
    array([0. , 1. , 0.8, 0. ])
    """

    n_params = N_PARAMS

    def __init__(self, m: float, cr: float, cl: float) -> None:
        check_scalars("Backlash", m=m, cr=cr, cl=cl)
        m_a, cr_a, cl_a = validate_backlash(m, cr, cl, channels=1)
        self.m, self.cr, self.cl = float(m_a[0]), float(cr_a[0]), float(cl_a[0])

    def __repr__(self) -> str:
        return f"Backlash(m={self.m!r}, cr={self.cr!r}, cl={self.cl!r})"

    @property
    def params(self) -> dict[str, float]:
        """Keyword parameters, e.g. ``adaptctl.blocks.backlash(**bl.params)``."""
        return {"m": self.m, "cr": self.cr, "cl": self.cl}

    @property
    def theta(self) -> np.ndarray:
        """True parameter vector ``theta* = [m, m c_r, m c_l]``."""
        return np.array([self.m, self.m * self.cr, self.m * self.cl])

    def step(self, v: ArrayLike, x: ArrayLike) -> np.ndarray:
        """Output for input ``v`` and memory ``x`` (the new memory in discrete time)."""
        return play(v, x, self.m, self.cr, self.cl)

    def response(self, v: ArrayLike, u0: float = 0.0) -> np.ndarray:
        """Exact discrete-time response to the sequence ``v`` from ``u[-1] = u0``."""
        return play_response(v, u0, self.m, self.cr, self.cl)

    def model_regressor(self, v: ArrayLike, x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``(omega*, a*)`` with ``step(v, x) = theta*^T omega* + a*``."""
        return backlash_model_regressor(v, x, self.m, self.cr, self.cl)

    def inverse_step(
        self, ud: ArrayLike, w: ArrayLike, theta: ArrayLike | None = None,
        m_min: float = DEFAULT_M_MIN, side: ArrayLike = 0.0,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(v, omega, a, sigma)`` of the inverse, see :func:`backlash_inverse_regressor`."""
        check_m_min(m_min)
        theta = self.theta if theta is None else theta
        return backlash_inverse_regressor(ud, w, theta, m_min, side)

    def disturbance_bound(self) -> float:
        """Uniform bound ``m (c_r - c_l)`` on ``|d_N + a|`` (any estimate; module docstring)."""
        return self.m * (self.cr - self.cl)

    def inverse_response(
        self, ud: ArrayLike, w0: float = 0.0, theta: ArrayLike | None = None,
        m_min: float = DEFAULT_M_MIN, side0: float = 0.0,
    ) -> np.ndarray:
        """Discrete-time inverse output for the sequence ``ud`` from ``w[0] = w0``."""
        ud = checked_signal(ud, "ud")
        v = np.empty_like(ud)
        w, side = w0, side0
        for k in range(ud.shape[0]):
            v[k], _, _, side = self.inverse_step(ud[k], w, theta, m_min, side)
            w = ud[k]
        return v
