"""Worst-case L2-gain evidence for a closed loop: a disturbance family and its linearisation.

Definition 3.1 of Abareghi (2015) bounds ``int |z|^2 <= gamma^2 int |d|^2`` for *every*
disturbance from zero storage; one simulated signal only gives a lower bound on the gain, and an
easy one says little.  The evidence here is the largest ratio ``|z|_2 / |d|_2`` over a documented
family (:func:`disturbance_family`):

* ``chirp``: a logarithmic sweep over ``band`` (default 0.1-20 rad/s) across the horizon;
* ``steps``: ``+A`` from 1/8 to 3/8 of the horizon, ``-A`` from 3/8 to 5/8, then zero;
* ``noise``: seeded Gaussian noise, band-limited by a 4th-order Butterworth low-pass at the top
  of ``band`` (zero phase), scaled to the RMS ``A``;
* ``worst_direction``: the sinusoid at the peak frequency of the loop linearised at the set point,
  along its worst input direction (the right singular vector of ``G(j omega_peak)``), faded in
  over the first fifth of the horizon (:func:`worst_direction_signal`);

plus any signals of the caller's own (a scenario's sines).  The linearisation at an equilibrium
of an adaptive loop has a continuum of equilibria (estimates that leave the regressor's value
unchanged): :func:`reduced_linearization` removes those modes, which are neither excited into nor
seen in the output, so that the H-infinity norm of the rest (``adaptctl.analysis.hinf_bound``) is
the linear gain.
"""

from __future__ import annotations

import control
import numpy as np
import scipy.signal
from numpy.typing import ArrayLike

__all__ = ["CHIRP_BAND", "disturbance_family", "worst_direction_signal", "reduced_linearization"]

#: Frequency band (rad/s) of the chirp and of the band-limited noise.
CHIRP_BAND = (0.1, 20.0)


def _grid(timepts: ArrayLike) -> np.ndarray:
    t = np.asarray(timepts, dtype=float).reshape(-1)
    if t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"timepts must be at least two increasing finite values, got {t}")
    return t


def disturbance_family(
    timepts: ArrayLike,
    amplitude: ArrayLike,
    band: tuple[float, float] = CHIRP_BAND,
    seed: int = 0,
) -> dict[str, np.ndarray]:
    """The chirp, steps and band-limited noise of the family (module docstring), shape (m, N).

    Channel ``k`` carries the common waveform times ``amplitude[k]``.

    Examples
    --------
    >>> t = np.linspace(0.0, 8.0, 801)
    >>> fam = disturbance_family(t, [1.0, 0.5])
    >>> sorted(fam), fam["steps"][:, 200].tolist(), fam["steps"][:, 400].tolist()
    (['chirp', 'noise', 'steps'], [1.0, 0.5], [-1.0, -0.5])
    >>> bool(np.isclose(np.sqrt(np.mean(fam["noise"][0] ** 2)), 1.0))
    True
    """
    t = _grid(timepts)
    amp = np.asarray(amplitude, dtype=float).reshape(-1, 1)
    lo, hi = (float(b) for b in band)
    if not 0 < lo < hi < np.inf:
        raise ValueError(f"band must satisfy 0 < low < high < inf, got {band}")
    t0, span = t[0], t[-1] - t[0]
    s = (t - t0) / span
    ratio = hi / lo
    phase = lo * span / np.log(ratio) * (ratio**s - 1.0)   # d(phase)/dt = lo ratio^s
    chirp = np.sin(phase)
    steps = np.where((s >= 1 / 8) & (s < 3 / 8), 1.0, 0.0) - np.where((s >= 3 / 8) & (s < 5 / 8),
                                                                      1.0, 0.0)
    rng = np.random.default_rng(seed)
    uniform = np.linspace(t0, t[-1], t.size)
    dt = uniform[1] - uniform[0]
    nyquist = np.pi / dt
    white = rng.standard_normal(t.size)
    if hi < nyquist:
        sos = scipy.signal.butter(4, hi / nyquist, output="sos")
        white = scipy.signal.sosfiltfilt(sos, white)
    noise = np.interp(t, uniform, white)
    noise = noise / np.sqrt(np.mean(noise**2))
    return {"chirp": amp * chirp, "steps": amp * steps, "noise": amp * noise}


def worst_direction_signal(
    lin: control.StateSpace,
    omega: float,
    timepts: ArrayLike,
    amplitude: float,
) -> np.ndarray:
    """``amplitude sqrt(m) Re(v e^{j omega t})`` faded in over the first fifth of the horizon.

    ``v`` is the unit right singular vector of ``lin(j omega)`` for its largest singular value
    (the input direction amplified most at ``omega``).

    Examples
    --------
    >>> G = control.ss([[-1.0, 0.0], [0.0, -2.0]], np.eye(2), [[1.0, 0.0], [0.0, 3.0]],
    ...                np.zeros((2, 2)))
    >>> d = worst_direction_signal(G, 0.0, np.linspace(0.0, 5.0, 6), 1.0)
    >>> np.round(np.abs(d[:, -1]), 6).tolist()     # at DC the second channel (gain 1.5) wins
    [0.0, 1.414214]
    """
    t = _grid(timepts)
    m = lin.ninputs
    G = np.atleast_2d(lin(1j * float(omega)))
    _, _, vh = np.linalg.svd(G)
    v = vh[0].conj()
    fade = np.clip((t - t[0]) / (0.2 * (t[-1] - t[0])), 0.0, 1.0)
    fade = np.sin(0.5 * np.pi * fade) ** 2
    wave = np.real(v[:, None] * np.exp(1j * float(omega) * t)[None, :])
    return float(amplitude) * np.sqrt(m) * fade * wave


def reduced_linearization(
    sys: control.InputOutputSystem,
    xeq: ArrayLike,
    outputs: list[str] | None = None,
    tol: float = 1e-9,
) -> control.StateSpace:
    """Linearise ``sys`` at the equilibrium ``xeq`` (zero input) and drop its equilibrium modes.

    :func:`control.linearize` gives ``(A, B, C, D)``; the subspace ``N = ker [A; C]`` (directions
    along a continuum of equilibria that the output does not see) is invariant with ``A N = 0``,
    so with ``T`` an orthonormal basis of its complement the system ``(T^T A T, T^T B, C T, D)``
    has the same transfer matrix.  For an adaptive loop at its set point ``N`` holds the
    estimate errors that leave the regressor's value unchanged.

    Parameters
    ----------
    sys : control.InputOutputSystem
        Continuous-time closed loop.
    xeq : array_like
        Equilibrium state (``|f(xeq, 0)|`` is checked against ``1e-8``).
    outputs : list of str, optional
        Output labels to keep (default all).
    tol : float
        Relative singular-value threshold of ``ker [A; C]`` (scaled by its largest singular
        value).

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> f = lambda t, x, u, p: [-x[0] + u[0] + 0 * x[1], x[0] - x[0]]
    >>> sys = control.nlsys(f, lambda t, x, u, p: x[:1], states=2, inputs=1, outputs=["y"])
    >>> lin = reduced_linearization(sys, [0.0, 3.0])
    >>> lin.nstates, round(float(np.real(lin(0.0))), 6)
    (1, 1.0)
    """
    x = np.asarray(xeq, dtype=float).reshape(-1)
    u = np.zeros(sys.ninputs)
    residual = float(np.linalg.norm(sys.dynamics(0.0, x, u)))
    if not residual <= 1e-8 * max(1.0, float(np.linalg.norm(x))):
        raise ValueError(f"xeq is not an equilibrium of {sys.name!r}: |f(xeq, 0)| = "
                         f"{residual:.3g}")
    lin = control.linearize(sys, x, u)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (lin.A, lin.B, lin.C, lin.D))
    if outputs is not None:
        labels = list(sys.output_labels)
        rows = [labels.index(name) for name in outputs]
        C, D = C[rows], D[rows]
    else:
        outputs = list(sys.output_labels)
    stacked = np.vstack([A, C])
    _, sv, vh = np.linalg.svd(stacked)
    scale = sv[0] if sv.size else 1.0
    rank = int(np.sum(sv > tol * scale))
    T = vh[:rank].T                          # orthonormal complement of ker [A; C]
    return control.ss(T.T @ A @ T, T.T @ B, C @ T, D, inputs=list(sys.input_labels),
                      outputs=outputs, name=f"{sys.name}_lin")
