"""Backlash actuator characteristic, its inverse, their linear parametrizations and blocks.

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

Layout of the module: the vectorised numpy functions (:func:`play`, :func:`play_response`,
:func:`backlash_model_regressor`, :func:`backlash_inverse_regressor`) and :class:`Backlash` are
the reference; the law the blocks evaluate is written once, channel by channel, as
numba-compatible Python (:func:`backlash_output_into`, :func:`backlash_update_into`,
:func:`backlash_inverse_output_into`, :func:`backlash_inverse_update_into`): the python-control
systems (:func:`backlash`, :func:`backlash_inverse`, :func:`adaptive_backlash_inverse`) call it
on floats and their numba kernels are the same functions compiled
(:func:`adaptctl.analysis.simulation.kernels.compile_laws`).  As ``np.minimum``,
``np.maximum`` and ``np.sign`` of the reference, the law keeps NaN NaN: a NaN memory, input or
estimate makes its channel's output NaN (``side`` is read only at a tie ``ud = ud_mem``), where
comparisons alone would drop it (``min(max(NaN, lo), hi)`` written with ``<`` gives ``lo``).
Kernel parameter vectors (header first):

* backlash (play operator, eqs. (5)-(6)): ``p = [M, discrete, tau, m_i, cr_i, cl_i ...]``
  (:func:`backlash_params`), the state is the memory ``u_mem``;
* inverses (eqs. (7)-(9)): ``p = [M, discrete, tau, m_min, adaptive, theta ...]``, ``theta``
  channel-major ``[m, m cr, m cl]`` for the fixed inverse (the adaptive inverse reads the
  estimates ``thetaN`` from its inputs); the states are ``ud_mem`` (and ``side`` in discrete
  time).

The family's description, :data:`FAMILY` (:class:`adaptctl.blocks.NonlinearityFamily`), is what
the designs, the ``design`` command and the scenarios use (:mod:`adaptctl.blocks.registry`).
"""

from __future__ import annotations

import functools

import control
import numpy as np
from numpy.typing import ArrayLike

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
    NEGATIVE,
    POSITIVE,
    SLOPE,
    NonlinearityFamily,
    Parameter,
    ThetaEntry,
)

__all__ = [
    "FAMILY",
    "Backlash",
    "adaptive_backlash_inverse",
    "backlash",
    "backlash_inverse",
    "backlash_inverse_kernel",
    "backlash_inverse_regressor",
    "backlash_kernel",
    "backlash_model_regressor",
    "backlash_params",
    "play",
    "play_response",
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


# -- the law, written once: numba-compatible Python on floats (lists or float64 arrays) --------

_HEAD = 3          # M, discrete, tau
_INV_HEAD = 5      # M, discrete, tau, m_min, adaptive


def _maximum(a, b):
    """``np.maximum`` of two floats: NaN if either is NaN, ``b`` at a tie (as numpy)."""
    return a if a > b or a != a else b


def _minimum(a, b):
    """``np.minimum`` of two floats: NaN if either is NaN, ``b`` at a tie (as numpy)."""
    return a if a < b or a != a else b


def _play(x, v, m, cr, cl):
    """``min(max(x, m (v - cr)), m (v - cl))`` of floats, as :func:`play` (NaN for NaN)."""
    return _minimum(_maximum(x, m * (v - cr)), m * (v - cl))


def _sigma(ud, w, side):
    """``sign(ud - w)``, ``side`` where it is 0, NaN for a NaN difference (as ``np.sign``)."""
    d = ud - w
    if d > 0.0:
        return 1.0
    if d < 0.0:
        return -1.0
    if d == 0.0:
        return side
    return d


def backlash_output_into(t, x, u, p, out, work) -> None:
    """Output ``clip(u_mem, m (v - cr), m (v - cl))`` channel by channel (eqs. (5)-(6)).

    ``p`` as :func:`backlash_params`; the values are those of :func:`play` term by term.
    """
    for i in range(int(p[0])):
        o = _HEAD + 3 * i
        out[i] = _play(x[i], u[i], p[o], p[o + 1], p[o + 2])


def backlash_output(t, x, u, p) -> np.ndarray:
    """:func:`backlash_output_into` into a new array."""
    y = np.empty(int(p[0]))
    backlash_output_into(t, x, u, p, y, y)
    return y


def backlash_update_into(t, x, u, p, out, work) -> None:
    """Next memory (discrete time) or its relaxation ``(clip(...) - u_mem)/tau``, into ``out``."""
    discrete = p[1] != 0.0
    tau = p[2]
    for i in range(int(p[0])):
        o = _HEAD + 3 * i
        new = _play(x[i], u[i], p[o], p[o + 1], p[o + 2])
        out[i] = new if discrete else (new - x[i]) / tau


def backlash_update(t, x, u, p) -> np.ndarray:
    """:func:`backlash_update_into` into a new array."""
    dx = np.empty(int(p[0]))
    backlash_update_into(t, x, u, p, dx, dx)
    return dx


def backlash_inverse_output_into(t, x, u, p, out, work) -> None:
    """Inverse outputs ``v`` (fixed) or ``[v, omegaN, aN]`` (adaptive; eqs. (7)-(9)).

    The values are those of :func:`backlash_inverse_regressor` term by term: ``sigma =
    sign(ud - ud_mem)`` (``side``, in continuous time 0, at a tie), the slope estimate floored
    at ``m_min`` (a NaN estimate stays NaN).
    """
    M = int(p[0])
    discrete = p[1] != 0.0
    m_min = p[3]
    adaptive = p[4] != 0.0
    for i in range(M):
        ud = u[i]
        if adaptive:
            o = M + 3 * i
            th0, th1, th2 = u[o], u[o + 1], u[o + 2]
        else:
            o = _INV_HEAD + 3 * i
            th0, th1, th2 = p[o], p[o + 1], p[o + 2]
        sigma = _sigma(ud, x[i], x[M + i] if discrete else 0.0)
        chi_r = 0.5 * (1.0 + sigma)
        chi_l = 0.5 * (1.0 - sigma)
        t1 = _maximum(th0, m_min)
        v = (ud + chi_r * th1 + chi_l * th2) / t1
        out[i] = v
        if adaptive:
            out[M + 3 * i] = v
            out[M + 3 * i + 1] = -chi_r
            out[M + 3 * i + 2] = -chi_l
            out[4 * M + i] = (t1 - th0) * v


def backlash_inverse_output(t, x, u, p) -> np.ndarray:
    """:func:`backlash_inverse_output_into` into a new array."""
    M = int(p[0])
    out = np.empty(5 * M if p[4] != 0.0 else M)
    backlash_inverse_output_into(t, x, u, p, out, out)
    return out


def backlash_inverse_update_into(t, x, u, p, out, work) -> None:
    """Next ``[ud, side]`` (discrete; ``side`` held at ties) or ``(ud - ud_mem)/tau``."""
    M = int(p[0])
    if p[1] == 0.0:
        for i in range(M):
            out[i] = (u[i] - x[i]) / p[2]
        return
    for i in range(M):
        out[i] = u[i]
        out[M + i] = _sigma(u[i], x[i], x[M + i])


def backlash_inverse_update(t, x, u, p) -> np.ndarray:
    """:func:`backlash_inverse_update_into` into a new array."""
    M = int(p[0])
    dx = np.empty(M if p[1] == 0.0 else 2 * M)
    backlash_inverse_update_into(t, x, u, p, dx, dx)
    return dx


_LAWS = (backlash_output, backlash_output_into, backlash_update, backlash_update_into,
         backlash_inverse_output, backlash_inverse_output_into, backlash_inverse_update,
         backlash_inverse_update_into)


@functools.cache
def _compiled() -> dict[str, object]:
    """The law's functions compiled (numba is imported on the first kernel)."""
    compiled = compile_laws(*_LAWS, helpers=(
        _maximum, _minimum, _play, _sigma, backlash_output_into, backlash_update_into,
        backlash_inverse_output_into, backlash_inverse_update_into))
    return {law.__name__: fn for law, fn in zip(_LAWS, compiled, strict=True)}


def backlash_params(m: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, dt: float = 0,
                    tau: float = DEFAULT_TAU) -> np.ndarray:
    """The kernel parameter vector of :func:`backlash`: ``[M, discrete, tau, m_i, cr_i, cl_i ...]``.

    The parameters of a batch of backlashes for
    :func:`adaptctl.analysis.simulation.batch.simulate_batch` (``dt`` and ``tau`` those of the
    compiled block); validated as in :func:`backlash`.

    Examples
    --------
    >>> backlash_params([1.0, 2.0], 0.5, -0.5, dt=0.1).tolist()
    [2.0, 1.0, 0.01, 1.0, 0.5, -0.5, 2.0, 0.5, -0.5]
    """
    m, cr, cl = validate_backlash(m, cr, cl)
    head = [m.size, float(sampling_time(dt) != 0), check_tau(tau)]
    return np.concatenate([head, np.column_stack([m, cr, cl]).reshape(-1)])


def _inverse_params(channels: int, theta, m_min: float, dt: float, tau: float) -> np.ndarray:
    """``[M, discrete, tau, m_min, adaptive, theta ...]`` (``theta=None``: adaptive)."""
    head = [channels, float(dt != 0), tau, m_min, float(theta is None)]
    rest = [] if theta is None else np.asarray(theta, dtype=float).reshape(-1)
    return np.concatenate([head, rest])


def backlash_kernel(m, cr, cl, dt: float, tau: float) -> Kernel:
    """Kernel of :func:`backlash` (per-channel arrays of shape (M,)).

    Examples
    --------
    >>> k = backlash_kernel(np.ones(1), np.full(1, 0.5), np.full(1, -0.5), 1.0, 0.01)
    >>> k.output(0.0, np.zeros(1), np.array([2.0]), k.params)
    array([1.5])
    """
    c = _compiled()
    return Kernel(c["backlash_output"], c["backlash_update"],
                  backlash_params(m, cr, cl, dt=dt, tau=tau),
                  output_into=c["backlash_output_into"], update_into=c["backlash_update_into"])


def backlash_inverse_kernel(channels: int, theta, m_min: float, dt: float,
                            tau: float) -> Kernel:
    """Kernel of :func:`backlash_inverse` (``theta`` of shape (M, 3)) or, with ``theta=None``,
    of :func:`adaptive_backlash_inverse`.

    Examples
    --------
    >>> k = backlash_inverse_kernel(1, None, 1e-3, 1.0, 0.01)
    >>> k.output(0.0, np.zeros(2), np.array([1.0, 2.0, 1.0, -1.0]), k.params)
    array([ 1.,  1., -1., -0.,  0.])
    """
    c = _compiled()
    return Kernel(c["backlash_inverse_output"], c["backlash_inverse_update"],
                  _inverse_params(channels, theta, m_min, dt, tau),
                  output_into=c["backlash_inverse_output_into"],
                  update_into=c["backlash_inverse_update_into"])


# -- python-control systems -------------------------------------------------------------------


def backlash(
    m: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, u0: ArrayLike = 0.0, dt: float = 0,
    tau: float = DEFAULT_TAU, name: str = "backlash",
) -> control.NonlinearIOSystem:
    """Backlash actuator (play operator) ``u[i] = B_i(v[i])`` with a real memory state.

    Discrete time: state ``u_mem[i] = u[k-1]``, ``u[k] = clip(u[k-1], m (v - cr), m (v - cl))``
    (exact).  Continuous time: ``d u_mem/dt = (clip(u_mem, ...) - u_mem)/tau``, output
    ``clip(u_mem, m (v - cr), m (v - cl))`` -- the play operator as ``tau -> 0`` (see the
    module docstring).  The initial state is the output held before ``t = 0``, ``u0``; it is
    stored as the attribute ``sys.x0``.

    Parameters
    ----------
    m, cr, cl : float or sequence of float
        Per-channel slope (``> 0``) and crossings (``cr > cl``).
    u0 : float or sequence of float, optional
        Initial output (memory) per channel, default 0.
    dt : float, optional
        0 for continuous time (default) or the sampling time.
    tau : float, optional
        Relaxation time constant of the continuous-time memory (ignored for ``dt > 0``).
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v[i]``, outputs ``u[i]``, states ``u_mem[i]``.

    Examples
    --------
    >>> sys = backlash(1.0, 0.5, -0.5, dt=1)
    >>> resp = control.input_output_response(sys, np.arange(4), [0.0, 1.0, 0.8, 0.0], X0=0.0)
    >>> np.asarray(resp.outputs)
    array([0. , 0.5, 0.5, 0.5])
    """
    m, cr, cl = validate_backlash(m, cr, cl)
    channels = m.size
    dt = sampling_time(dt)
    tau = check_tau(tau)
    p = backlash_params(m, cr, cl, dt=dt, tau=tau).tolist()

    def updfcn(t, x, u, params):
        out = [0.0] * channels
        backlash_update_into(t, _state_values(x), _input_values(u, channels, name), p, out, None)
        return np.array(out)

    def outfcn(t, x, u, params):
        out = [0.0] * channels
        backlash_output_into(t, _state_values(x), _input_values(u, channels, name), p, out, None)
        return np.array(out)

    sys = _nonlinear(
        updfcn, outfcn, vector_names("v", channels), vector_names("u", channels),
        vector_names("u_mem", channels), dt, name, channel_array("u0", u0, channels),
    )
    return attach_kernel(sys, lazy_kernel(__name__, "backlash_kernel", m, cr, cl, dt, tau))


def _backlash_inverse_system(channels, theta, m_min, dt, tau, name, u0):
    """Shared body of the fixed and adaptive backlash inverses (see :func:`_inverse_signals`)."""
    inputs, outputs, _, _ = _inverse_signals(channels, N_PARAMS, theta)
    ninputs, noutputs = len(inputs), len(outputs)
    dt = sampling_time(dt)
    tau = check_tau(tau)
    u0 = channel_array("u0", u0, channels)
    p = _inverse_params(channels, theta, m_min, dt, tau).tolist()
    if dt == 0:
        states = vector_names("ud_mem", channels)
        x0 = u0
    else:
        states = vector_names("ud_mem", channels) + vector_names("side", channels)
        x0 = np.concatenate((u0, np.zeros(channels)))
    nstates = len(states)

    def updfcn(t, x, u, params):
        out = [0.0] * nstates
        backlash_inverse_update_into(t, _state_values(x), _input_values(u, ninputs, name), p,
                                     out, None)
        return np.array(out)

    def outfcn(t, x, u, params):
        out = [0.0] * noutputs
        backlash_inverse_output_into(t, _state_values(x), _input_values(u, ninputs, name), p,
                                     out, None)
        return np.array(out)

    return attach_kernel(
        _nonlinear(updfcn, outfcn, inputs, outputs, states, dt, name, x0),
        lazy_kernel(__name__, "backlash_inverse_kernel", channels, theta, m_min, dt, tau))


def backlash_inverse(
    m: ArrayLike, cr: ArrayLike, cl: ArrayLike, *, u0: ArrayLike = 0.0, dt: float = 0,
    tau: float = DEFAULT_TAU, name: str = "backlash_inverse",
) -> control.NonlinearIOSystem:
    """Backlash inverse with fixed parameters (Tao & Burkholder (2011), eqs. (7)-(8)).

    ``v = ud/m + cr`` while ``ud`` increases, ``ud/m + cl`` while it decreases, held otherwise
    (the middle of the band before ``ud`` has moved).  States: ``ud_mem[i]`` (the inverse's
    estimate of the actuator output: the previous ``ud`` in discrete time, ``d/dt ud_mem =
    (ud - ud_mem)/tau`` in continuous time) and, in discrete time only, ``side[i]`` in
    ``{-1, 0, 1}`` (the line in use).  Correct initialisation for ``series(inverse, backlash)``:
    ``ud_mem(0)`` equal to the actuator's initial output (and the same ``tau``); ``side(0)`` is
    arbitrary.  ``sys.x0`` holds ``ud_mem(0) = u0``, ``side(0) = 0``.

    Parameters
    ----------
    m, cr, cl : float or sequence of float
        The (believed) backlash parameters, validated as in :func:`backlash`.
    u0 : float or sequence of float, optional
        Initial estimate of the actuator output, default 0 (matching :func:`backlash`).
    dt : float, optional
        0 (continuous, default) or the sampling time.
    tau : float, optional
        Time constant of ``ud_mem`` in continuous time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ud[i]``, outputs ``v[i]``.

    Examples
    --------
    >>> inv = backlash_inverse(1.0, 0.5, -0.5, dt=1)
    >>> ser = control.series(inv, backlash(1.0, 0.5, -0.5, dt=1))
    >>> ud = [0.0, 1.0, 0.8, 0.8, -0.3]
    >>> np.asarray(control.input_output_response(ser, np.arange(5), ud, X0=0.0).outputs)
    array([ 0. ,  1. ,  0.8,  0.8, -0.3])
    """
    m, cr, cl = validate_backlash(m, cr, cl)
    theta = np.stack([m, m * cr, m * cl], axis=-1)
    return _backlash_inverse_system(m.size, theta, _TINY, dt, tau, name, u0)


def adaptive_backlash_inverse(
    channels: int = 1, *, m_min: float = DEFAULT_M_MIN, u0: ArrayLike = 0.0, dt: float = 0,
    tau: float = DEFAULT_TAU, name: str = "adaptive_backlash_inverse",
) -> control.NonlinearIOSystem:
    """Adaptive backlash inverse driven by estimates ``thetaN`` (eqs. (7)-(9)).

    Per channel ``thetaN[3i:3i+3]`` estimates ``[m, m cr, m cl]``; regressor ``omegaN =
    [v, -chi_r, -chi_l]`` and ``aN = (max(m_hat, m_min) - m_hat) v`` (zero above the projection
    floor), so ``ud = thetaN^T omegaN + aN``.  States as in :func:`backlash_inverse`.

    Parameters
    ----------
    channels : int, optional
        Number of channels ``M``.
    m_min : float, optional
        Projection floor of the slope estimate (``> 0``).
    u0 : float or sequence of float, optional
        Initial estimate of the actuator output (``sys.x0``), default 0.
    dt : float, optional
        0 (continuous, default) or the sampling time.
    tau : float, optional
        Time constant of ``ud_mem`` in continuous time.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``ud[i]``, ``thetaN[k]``; outputs ``v[i]``, ``omegaN[k]``, ``aN[i]``.

    Examples
    --------
    >>> inv = adaptive_backlash_inverse(1, dt=1)
    >>> inv.output(0, [0.0, 0.0], [1.0, 2.0, 1.0, -1.0])  # v, omegaN[0..2], aN
    array([ 1.,  1., -1., -0.,  0.])
    """
    return _backlash_inverse_system(
        _check_channels(channels), None, check_m_min(m_min), dt, tau, name, u0
    )


# -- the family's description (collected by adaptctl.blocks.registry) ------------------------


def _from_theta(theta: np.ndarray) -> dict[str, np.ndarray]:
    """Parameters of ``theta = [m, m c_r, m c_l]`` per channel (rows)."""
    t = np.asarray(theta, dtype=float)
    return dict(m=t[:, 0], cr=t[:, 1] / t[:, 0], cl=t[:, 2] / t[:, 0])


def _example(width: float) -> dict[str, float]:
    """A representative backlash of crossings ``W`` and ``-0.8 W``."""
    return dict(m=0.9, cr=width, cl=-0.8 * width)


#: The backlash family: ``theta* = [m, m c_r, m c_l]``, regressor ``omega = [v, -chi_r,
#: -chi_l]``, the identity as nominal inverse.
FAMILY = NonlinearityFamily(
    name="backlash",
    parameters=(Parameter("m", SLOPE, "slope"), Parameter("cr", BREAK, "right crossing"),
                Parameter("cl", BREAK, "left crossing, below cr")),
    theta_entries=(ThetaEntry("m", SLOPE, proportional=True), ThetaEntry("m c_r", POSITIVE),
                   ThetaEntry("m c_l", NEGATIVE)),
    nominal_theta=(1.0, 0.0, 0.0),
    model=Backlash, system=backlash, inverse=backlash_inverse,
    adaptive_inverse=adaptive_backlash_inverse, kernel_params=backlash_params,
    parameters_of=_from_theta, example=_example, memory=True,
    description="backlash (play operator): slope m, crossings c_r > c_l",
)
