"""MIMO frequency and gain analysis of linear loops and linearised nonlinear loops.

* :func:`singular_values` -- the principal gains ``sigma_i(G(jw))`` (built on
  :func:`control.singular_values_response`) with their peak, and :func:`plot_singular_values`.
* :func:`loop_transfer` / :func:`state_feedback_loop` -- the loop transfer matrix of a feedback
  loop broken at the plant input or output.
* :func:`loop_margins` -- loop-at-a-time gain/phase/stability margins of a square MIMO loop:
  channel ``i`` is broken while every other channel stays closed, and
  :func:`control.stability_margins` is applied to the resulting scalar loop.
* :func:`linearize_loop` -- the Jacobian linearisation of a (closed-loop)
  ``InterconnectedSystem`` around an equilibrium, to be fed to the functions above.

Sign convention: a loop transfer ``L`` is in **negative** feedback, ``e = r - L e``, as in
:func:`control.stability_margins` and :func:`control.feedback`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.validation import checked_array, checked_signal, checked_statespace

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "SingularValues",
    "singular_values",
    "plot_singular_values",
    "loop_transfer",
    "state_feedback_loop",
    "LoopMargins",
    "loop_margins",
    "linearize_loop",
]


@dataclass(frozen=True)
class SingularValues:
    """Principal gains of a system on a frequency grid.

    Attributes
    ----------
    omega : ndarray (N,)
        Frequencies in rad/s.
    sigma : ndarray (k, N)
        Singular values of ``G(jw)`` (discrete: ``G(exp(jw dt))``), ``k = min(p, m)``, in
        decreasing order at each frequency.
    """

    omega: np.ndarray
    sigma: np.ndarray

    @property
    def peak(self) -> float:
        """Largest singular value on the grid (a lower bound on the H-infinity norm)."""
        return float(np.max(self.sigma[0]))

    @property
    def omega_peak(self) -> float:
        """Grid frequency of :attr:`peak`."""
        return float(self.omega[int(np.argmax(self.sigma[0]))])


def _as_lti(sys: object, name: str = "sys") -> control.LTI:
    if isinstance(sys, control.StateSpace):
        return checked_statespace(sys, name)
    if isinstance(sys, control.TransferFunction):
        checked_statespace(sys, name)                # finite real coefficients, size
        return sys
    raise InvalidValueError(f"{name} must be a control.StateSpace or TransferFunction, "
                     f"got {type(sys).__name__}")


def singular_values(sys: control.LTI, omega: ArrayLike | None = None) -> SingularValues:
    """Singular values of the frequency response of a MIMO system.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Linear system, continuous or discrete.
    omega : array_like, optional
        Frequencies in rad/s (positive, finite; discrete systems: at most the Nyquist
        frequency ``pi / dt``).  Default: python-control's automatic range.

    Returns
    -------
    SingularValues

    Examples
    --------
    >>> import control
    >>> G = control.ss(control.tf([[[2.0], [0.0]], [[0.0], [1.0]]],
    ...                           [[[1.0, 1.0], [1.0]], [[1.0], [1.0, 1.0]]]))
    >>> sv = singular_values(G, [0.0, 1.0])
    >>> sv.sigma.round(4)
    array([[2.    , 1.4142],
           [1.    , 0.7071]])
    """
    sys = _as_lti(sys)
    if omega is not None:
        w = np.atleast_1d(checked_signal(omega, "omega"))
        if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise InvalidValueError(
                f"omega must be a non-empty 1-D array of finite frequencies >= 0, "
                             f"got {np.asarray(omega)!r}")
        if sys.isdtime(strict=True) and sys.dt is not True and np.any(w > np.pi / sys.dt):
            raise InvalidValueError(
                f"omega exceeds the Nyquist frequency pi/dt = {np.pi / sys.dt:.6g} "
                             f"(max given {w.max():.6g})")
        response = control.singular_values_response(sys, w)
    else:
        response = control.singular_values_response(sys)
    sigma = np.abs(np.asarray(response.frdata))[:, 0, :]
    return SingularValues(omega=np.asarray(response.omega, dtype=float), sigma=sigma)


def plot_singular_values(
    systems: control.LTI | Sequence[control.LTI],
    omega: ArrayLike | None = None,
    path: str | Path | None = None,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> Figure:
    """Plot singular values (in dB) against frequency; optionally write the figure to ``path``.

    A thin layer over :func:`singular_values` that marks each system's peak.  The figure is
    created with matplotlib's object interface (no global state), so it works with the Agg
    backend in scripts and tests.

    Parameters
    ----------
    systems : LTI or sequence of LTI
        Systems to overlay.
    omega : array_like, optional
        Common frequency grid (rad/s).
    path : str or Path, optional
        If given, the figure is saved there (format from the suffix, e.g. ``.png``).
    labels : sequence of str, optional
        Legend entries (default: the systems' names).
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import control
    >>> fig = plot_singular_values(control.tf([1.0], [1.0, 0.2, 1.0]), omega=[0.5, 1.0, 2.0])
    >>> len(fig.axes[0].lines)
    2
    """
    from matplotlib.figure import Figure

    systems = [systems] if isinstance(systems, control.LTI) else list(systems)
    if not systems:
        raise ShapeError("systems must contain at least one system, got an empty sequence")
    if labels is not None and len(labels) != len(systems):
        raise ShapeError(f"labels must have one entry per system ({len(systems)}), "
                         f"got {len(labels)}")
    fig = Figure(figsize=(7.0, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    for k, sys in enumerate(systems):
        sv = singular_values(sys, omega)
        label = labels[k] if labels is not None else getattr(sys, "name", f"sys {k}")
        lines = ax.semilogx(sv.omega, 20 * np.log10(np.maximum(sv.sigma.T, 1e-300)))
        for line in lines[1:]:
            line.set_color(lines[0].get_color())
            line.set_linestyle("--")
        lines[0].set_label(label)
        ax.plot([sv.omega_peak], [20 * np.log10(sv.peak)], "o", color=lines[0].get_color(),
                label=f"peak {sv.peak:.4g} at {sv.omega_peak:.3g} rad/s")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("singular values [dB]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if title:
        ax.set_title(title)
    if path is not None:
        fig.savefig(Path(path), dpi=120, bbox_inches="tight")
    return fig


def loop_transfer(plant: control.LTI, controller: control.LTI, at: str = "input") -> control.LTI:
    """Loop transfer of ``u = -K(s) y`` around plant ``G``, broken at the plant input or output.

    ``at="input"``: ``L_i = K G`` (signals measured at the plant input, ``m x m``);
    ``at="output"``: ``L_o = G K`` (at the plant output, ``p x p``).  Both in negative feedback.

    Examples
    --------
    >>> import control
    >>> L = loop_transfer(control.tf([1.0], [1.0, 1.0]), control.tf([2.0], [1.0]))
    >>> float(L(0).real)
    2.0
    """
    plant = _as_lti(plant, "plant")
    controller = _as_lti(controller, "controller")
    if at == "input":
        return control.series(plant, controller)
    if at == "output":
        return control.series(controller, plant)
    raise InvalidValueError(f"at must be 'input' or 'output', got {at!r}")


def state_feedback_loop(plant: control.StateSpace, K: ArrayLike, transpose: bool = True,
                        name: str = "L") -> control.StateSpace:
    """Loop transfer at the plant input of the state feedback ``u = K' x (+ v)``.

    Breaking the loop at the plant input, a signal injected at ``u`` returns as ``K' x`` with
    ``x = (sI - A)^-1 B u``; in the negative-feedback convention of
    :func:`control.stability_margins` the loop transfer is

    ``L(s) = -K' (sI - A)^-1 B``.

    This is the loop of the nominal output-tracking design ``u = K_1*' x + K_2* r`` of Tao &
    Burkholder (2011), eqs. (56)-(57), with ``K = K_1*``.

    Parameters
    ----------
    plant : control.StateSpace
        Plant with ``n`` states and ``m`` inputs.
    K : array_like
        ``(n, m)`` gain (used as ``K'``), or ``(m, n)`` with ``transpose=False``.
    transpose : bool, default True
        Whether ``K`` is stored as ``(n, m)`` as in ``u = K' x``.
    name : str
        Name of the returned system; its inputs carry the plant input names and its outputs
        ``<input>_return`` (the fed-back signal at the break).

    Examples
    --------
    >>> import control, numpy as np
    >>> G = control.ss([[0.0]], [[1.0]], [[1.0]], 0)
    >>> L = state_feedback_loop(G, np.array([[-2.0]]))   # u = -2 x: L = 2/s
    >>> complex(L(1j)).imag
    -2.0
    """
    if not isinstance(plant, control.StateSpace):
        raise InvalidValueError(f"plant must be a control.StateSpace, got {type(plant).__name__}")
    n, m = plant.nstates, plant.ninputs
    k = np.atleast_2d(checked_array(K, "K"))
    gain = k.T if transpose else k
    if gain.shape != (m, n):
        expected = (n, m) if transpose else (m, n)
        raise ShapeError(f"K must have shape {expected} for a plant with {n} states and {m} "
                         f"inputs, got {k.shape}")
    inputs = list(plant.input_labels)
    outputs = [f"{u}_return" for u in plant.input_labels]
    return control.ss(plant.A, plant.B, -gain, np.zeros((m, m)), plant.dt,
                      inputs=inputs, outputs=outputs, states=plant.state_labels, name=name)


@dataclass(frozen=True)
class LoopMargins:
    """Margins of one channel of a MIMO loop, the other channels closed.

    Attributes
    ----------
    channel : int
        Index of the broken loop.
    name : str
        Label of that loop's input signal.
    gain_margin : float
        Gain margin (factor, ``inf`` if the phase never crosses -180 deg).
    phase_margin : float
        Phase margin in degrees (``inf`` if ``|L_i|`` never crosses 1).
    stability_margin : float
        ``min |1 + L_i(jw)|``, the distance of the Nyquist curve to -1.
    omega_gain_margin, omega_phase_margin, omega_stability_margin : float
        Frequencies (rad/s) of the three margins (``nan`` where undefined).
    gain_margins, omega_gain_margins, phase_margins, omega_phase_margins : tuple of float
        Every crossing (``control.stability_margins(..., returnall=True)``): with several
        phase crossovers the loop tolerates gains only inside an interval.
    unstable_poles : int
        Poles of ``L_i`` in the closed right half plane (outside the open unit disc); when
        positive, the Nyquist criterion needs that many encirclements of -1 and the single
        numbers above must be read with :attr:`gain_margins`.
    loop : control.LTI
        The scalar loop transfer ``L_i`` the margins were computed from.
    """

    channel: int
    name: str
    gain_margin: float
    phase_margin: float
    stability_margin: float
    omega_gain_margin: float
    omega_phase_margin: float
    omega_stability_margin: float
    gain_margins: tuple
    omega_gain_margins: tuple
    phase_margins: tuple
    omega_phase_margins: tuple
    unstable_poles: int
    loop: control.LTI

    def as_dict(self) -> dict:
        """JSON-friendly dictionary (``inf``/``nan`` kept as floats)."""
        return {
            "channel": self.channel,
            "name": self.name,
            "gain_margin": float(self.gain_margin),
            "gain_margin_db": float(20 * np.log10(self.gain_margin))
            if np.isfinite(self.gain_margin) and self.gain_margin > 0 else float(self.gain_margin),
            "phase_margin_deg": float(self.phase_margin),
            "stability_margin": float(self.stability_margin),
            "omega_gain_margin": float(self.omega_gain_margin),
            "omega_phase_margin": float(self.omega_phase_margin),
            "omega_stability_margin": float(self.omega_stability_margin),
            "gain_margins": [float(v) for v in self.gain_margins],
            "omega_gain_margins": [float(v) for v in self.omega_gain_margins],
            "phase_margins_deg": [float(v) for v in self.phase_margins],
            "omega_phase_margins": [float(v) for v in self.omega_phase_margins],
            "unstable_poles": int(self.unstable_poles),
        }


def loop_margins(L: control.LTI, channels: Sequence[int] | None = None) -> list[LoopMargins]:
    """Loop-at-a-time gain, phase and stability margins of a square MIMO loop ``L``.

    For channel ``i`` the loop is broken at the ``i``-th input of ``L`` while the other
    channels stay closed in unity negative feedback.  With ``r`` the remaining channels the
    scalar loop seen at the break is

    ``L_i = L_ii - L_ir (I + L_rr)^-1 L_ri``,

    obtained as the ``(i, i)`` entry of :func:`control.feedback` of ``L`` with the feedback
    ``diag(1, .., 0 (at i), .., 1)``, and its margins come from
    :func:`control.stability_margins`.  For a diagonal ``L`` these are the SISO margins of the
    diagonal entries; for a ``1 x 1`` loop they equal ``control.stability_margins(L)``.
    Whether ``L`` is broken at the plant input or output is decided by how it was formed
    (:func:`loop_transfer`, :func:`state_feedback_loop`).

    Parameters
    ----------
    L : control.StateSpace or control.TransferFunction
        Square loop transfer in negative feedback.
    channels : sequence of int, optional
        Channels to analyse (default all).

    Returns
    -------
    list of LoopMargins

    Examples
    --------
    >>> import control
    >>> m, = loop_margins(control.tf([2.0], [1.0, 1.0, 0.0]))
    >>> round(m.phase_margin, 3), m.gain_margin
    (38.668, inf)
    """
    L = _as_lti(L, "L")
    if L.ninputs != L.noutputs:
        raise ShapeError(f"L must be square, got {L.noutputs} outputs and {L.ninputs} inputs")
    M = L.ninputs
    chosen = range(M) if channels is None else list(channels)
    labels = list(getattr(L, "input_labels", vector_names("u", M)))
    out = []
    for i in chosen:
        if not 0 <= int(i) < M:
            raise ShapeError(f"channel index {i} out of range for a {M}x{M} loop")
        i = int(i)
        if M == 1:
            Li = L
        else:
            mask = np.ones(M)
            mask[i] = 0.0
            closed = control.feedback(L, np.diag(mask), sign=-1)
            Li = closed[i, i]
            if isinstance(Li, control.StateSpace):
                Li = control.minreal(Li, verbose=False) if Li.nstates else Li
        gm, pm, sm, wpc, wgc, wms = control.stability_margins(Li)
        gms, pms, _, wpcs, wgcs, _ = control.stability_margins(Li, returnall=True)
        sm, wms = _stability_margin(Li, float(sm), float(wms))
        poles = np.asarray(Li.poles())
        if Li.isdtime(strict=True):
            unstable = int(np.sum(np.abs(poles) >= 1.0))
        else:
            unstable = int(np.sum(poles.real >= 0.0))
        out.append(LoopMargins(
            channel=i, name=labels[i], gain_margin=float(gm), phase_margin=float(pm),
            stability_margin=sm, omega_gain_margin=float(wpc),
            omega_phase_margin=float(wgc), omega_stability_margin=wms,
            gain_margins=tuple(map(float, gms)), omega_gain_margins=tuple(map(float, wpcs)),
            phase_margins=tuple(map(float, pms)), omega_phase_margins=tuple(map(float, wgcs)),
            unstable_poles=unstable, loop=Li,
        ))
    return out


def _stability_margin(Li: control.LTI, sm: float, wms: float) -> tuple[float, float]:
    """``min_w |1 + L_i(jw)|`` checked on a dense grid refined by a bounded scalar search.

    :func:`control.stability_margins` locates the minimum from stationary points and can miss
    it (returning ``inf``, although ``|1 + L| -> |1 + L(inf)|`` is finite); every value found
    here is attained, so the smaller of the two is kept.
    """
    from scipy.optimize import minimize_scalar

    discrete = Li.isdtime(strict=True)
    dt = float(Li.dt) if discrete and Li.dt is not True else 1.0
    roots = np.abs(np.concatenate([np.atleast_1d(Li.poles()), np.atleast_1d(Li.zeros())]))
    if discrete:
        lo, hi = 1e-4 * np.pi / dt, np.pi / dt
    else:
        roots = roots[(roots > 0) & np.isfinite(roots)]
        lo = 1e-3 * min(1.0, roots.min()) if roots.size else 1e-3
        hi = 1e3 * max(1.0, roots.max()) if roots.size else 1e3

    def distance(w: float) -> float:
        s = np.exp(1j * w * dt) if discrete else 1j * w
        with np.errstate(all="ignore"):
            value = abs(1.0 + complex(np.squeeze(Li(s))))
        return value if np.isfinite(value) else np.inf

    grid = np.logspace(np.log10(lo), np.log10(hi), 2000)
    values = np.array([distance(w) for w in grid])
    k = int(np.argmin(values))
    best_w, best = float(grid[k]), float(values[k])
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    if b > a:
        res = minimize_scalar(lambda lw: distance(10.0**lw), bounds=(np.log10(a), np.log10(b)),
                              method="bounded", options={"xatol": 1e-12})
        if res.fun < best:
            best_w, best = float(10.0**res.x), float(res.fun)
    at_zero = distance(0.0)  # the minimum may sit at the end of the axis
    if at_zero <= best:
        best_w, best = 0.0, at_zero
    if np.isfinite(sm) and sm <= best:
        return sm, wms
    return best, best_w


def linearize_loop(
    sys: control.InputOutputSystem,
    x0: ArrayLike | None = None,
    u0: ArrayLike | None = None,
    params: dict | None = None,
    find_equilibrium: bool = True,
    tol: float = 1e-8,
) -> tuple[control.StateSpace, np.ndarray, np.ndarray]:
    """Jacobian linearisation of a (closed-loop) nonlinear system around an equilibrium.

    With ``find_equilibrium`` the operating point is first solved for with
    :func:`control.find_operating_point` starting from ``x0`` at the fixed input ``u0``; the
    residual ``|f(x*, u0)|`` must be below ``tol`` (else ``ValueError``).  The linearisation is
    :func:`control.linearize`, which keeps the signal names, so the result composes with
    :func:`loop_margins`, :func:`singular_values` and the certificates.

    Parameters
    ----------
    sys : control.NonlinearIOSystem or control.InterconnectedSystem
        Continuous-time system.
    x0 : array_like, optional
        Initial guess of (or, without ``find_equilibrium``, the) operating state; zero if
        omitted.
    u0 : array_like, optional
        Operating input; zero if omitted.
    params : dict, optional
        System parameters.
    find_equilibrium : bool, default True
        Solve for the equilibrium; otherwise linearise at ``x0`` as given (which then need not
        be an equilibrium: the affine term is dropped).
    tol : float, default 1e-8
        Largest accepted equilibrium residual.

    Returns
    -------
    linsys : control.StateSpace
    xeq, ueq : ndarray
        The operating point.

    Examples
    --------
    >>> import control, numpy as np
    >>> pend = control.nlsys(lambda t, x, u, p: [x[1], -np.sin(x[0]) - x[1] + u[0]],
    ...                      lambda t, x, u, p: x[:1], inputs=["u"], outputs=["theta"],
    ...                      states=["theta", "omega"], name="pendulum")
    >>> lin, xeq, ueq = linearize_loop(pend, x0=[0.1, 0.0], u0=[0.5])
    >>> bool(np.isclose(np.sin(xeq[0]), 0.5)), lin.A.round(4).tolist()
    (True, [[0.0, 1.0], [-0.866, -1.0]])
    """
    if not isinstance(sys, control.InputOutputSystem):
        raise InvalidValueError(f"sys must be a python-control input/output system, "
                         f"got {type(sys).__name__}")
    if sys.isdtime(strict=True):
        raise InvalidValueError("linearize_loop handles continuous-time systems; got dt="
                         f"{sys.dt!r}")
    n, m = sys.nstates, sys.ninputs
    x = np.zeros(n) if x0 is None else checked_array(x0, "x0", allow_empty=True).reshape(-1)
    u = np.zeros(m) if u0 is None else checked_array(u0, "u0", allow_empty=True).reshape(-1)
    if x.size != n:
        raise ShapeError(f"x0 must have {n} entries (the states of {sys.name}), got {x.size}")
    if u.size != m:
        raise ShapeError(f"u0 must have {m} entries (the inputs of {sys.name}), got {u.size}")
    if find_equilibrium:
        op = control.find_operating_point(sys, x, u, params=params, return_result=True)
        x, u = np.asarray(op.states, dtype=float), np.asarray(op.inputs, dtype=float)
        residual = float(np.linalg.norm(sys.dynamics(0.0, x, u, params)))
        if not residual <= tol:
            raise InvalidValueError(f"no equilibrium found near x0 for u0={u.tolist()}: residual "
                             f"|f(x, u)| = {residual:.3g} > tol = {tol:g}")
    linsys = control.linearize(sys, x, u, params=params, copy_names=True, name=f"{sys.name}_lin")
    return linsys, x, u
