"""The adaptation gains of :func:`adaptctl.mrac.design_mrac` (Tao & Burkholder (2011), (86)-(94)).

From the :class:`adaptctl.mrac.MRACGains` options and the scales of
:mod:`adaptctl.mrac.design_scales`: the diagonal ``Gamma_i`` of eq. (86), entry ``k`` getting
``Gamma_ik = kappa m_s^2 / (|d_0,i| h_s^2 sigma_k^2)`` (times ``dt`` in discrete time) with
``kappa = kappa_N`` on the inverse parameters and ``kappa_theta`` on the others, so each entry
converges at about the rate ``kappa`` whatever the units; ``gamma_i``, ``Gamma_L``, ``Gamma_P``;
in discrete time the caps of the SDU gains, and the weighted per-row normalisation and the
least-squares adaptation of the LDU laws (module docstring of :mod:`adaptctl.mrac.design`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.mrac.design_checks import as_array
from adaptctl.mrac.design_options import MRACGains
from adaptctl.mrac.design_scales import regressor_scales
from adaptctl.mrac.design_structure import DesignStructure
from adaptctl.mrac.least_squares import LeastSquares
from adaptctl.mrac.normalisation import Normalisation, eta_size
from adaptctl.mrac.structure import RowStructure

__all__ = ["AdaptationGains", "design_gains", "KAPPA_N", "KAPPA_THETA", "KAPPA_THETA_DISCRETE",
           "DISCRETE_GAMMA_DL", "DISCRETE_GAMMA_P", "DISCRETE_M2_FLOOR", "LS_M2_FLOOR"]

KAPPA_N = 6.0        # inverse adaptation rate / a
KAPPA_THETA = 1.0    # controller adaptation rate / a
KAPPA_THETA_DISCRETE = 1.0 / 3.0   # discrete LDU: controller share of the normalised step / a
DISCRETE_GAMMA_DL = 0.6      # discrete gamma_d, gamma_L: 3x either way stays below 2
DISCRETE_GAMMA_P = 0.5       # discrete Gamma_P (admissible: below 2)
DISCRETE_M2_FLOOR = 0.02     # discrete LDU gradient: c_i = floor * expected weighted sum of row i
LS_M2_FLOOR = 0.002          # discrete LDU least squares: the m2_floor default


@dataclass(frozen=True, eq=False)
class AdaptationGains:
    """The gains in use (module docstring); ``None`` where a design does not use an option.

    Attributes
    ----------
    inverse_rate, theta_rate : float
        ``kappa_N``, ``kappa_theta`` (1/s).
    Gamma : list of ndarray
        Diagonal ``Gamma_i`` per row (least squares: ``G_i(0)``).
    d : ndarray
        ``gamma_i`` per row.
    L, P : float
        ``Gamma_L``, ``Gamma_P``.
    step, m2_floor : float or None
        Discrete LDU: the normalised step and the floor of ``m_i^2``.
    adaptation : str
        ``"least_squares"`` or ``"gradient"``.
    information_rate, information_cap : float or None
        Discrete LDU least squares.
    normalisation : Normalisation or None
        Discrete LDU: the weighted per-row ``m_i^2``.
    least_squares : LeastSquares or None
        Discrete LDU least squares.
    """

    inverse_rate: float
    theta_rate: float
    Gamma: list[np.ndarray]
    d: np.ndarray
    L: float
    P: float
    step: float | None
    m2_floor: float | None
    adaptation: str
    information_rate: float | None
    information_cap: float | None
    normalisation: Normalisation | None
    least_squares: LeastSquares | None

    def report(self) -> dict:
        """The gains as :attr:`adaptctl.mrac.MRACDesign.gains` reports them (before the
        filters)."""
        out = {k: getattr(self, k) for k in ("inverse_rate", "theta_rate", "Gamma", "d", "L",
                                              "P", "step", "m2_floor", "adaptation",
                                              "information_rate", "information_cap")}
        out["normalisation"] = None if self.normalisation is None else asdict(self.normalisation)
        return out


def design_gains(options: MRACGains, structure: DesignStructure, st: RowStructure,
                 kind: str | None, scales: dict, method: str,
                 d0: np.ndarray | None) -> AdaptationGains:
    """Every adaptation gain: the options where given, else the defaults (module docstring).

    Raises
    ------
    adaptctl.analysis.errors.InvalidValueError
        ``adaptation="least_squares"`` outside the discrete LDU design.
    adaptctl.analysis.errors.ShapeError
        ``Gamma`` without one vector per row of the row's size, ``d`` without one entry per
        row.
    """
    a, dt, M = structure.a, structure.dt, structure.M
    d_nom = structure.d
    weighted = bool(dt) and method == "ldu"     # discrete LDU: the weighted per-row m_i^2
    o = options
    k_inv = KAPPA_N * a if o.inverse_rate is None else o.inverse_rate
    k_th = (KAPPA_THETA_DISCRETE if weighted else KAPPA_THETA) * a if o.theta_rate is None \
        else o.theta_rate
    adaptation = o.adaptation or ("least_squares" if weighted else "gradient")
    if adaptation == "least_squares" and not weighted:
        raise InvalidValueError("MRACGains.adaptation = 'least_squares' needs the discrete-time "
                                "LDU design (method 'ldu', a discrete nominal model); the other "
                                "designs adapt by the gradient law only")
    floor = o.m2_floor if o.m2_floor is not None else (
        LS_M2_FLOOR if adaptation == "least_squares" else DISCRETE_M2_FLOOR)
    sigma = regressor_scales(st, kind, scales)
    row_gains = (_explicit_gains(o.Gamma, st) if o.Gamma is not None else
                 _scaled_gains(o, st, scales, sigma, d_nom, dt, weighted, k_inv, k_th))
    g_dl = DISCRETE_GAMMA_DL if dt else 1.0
    g_d = as_array("MRACGains.d", g_dl if o.d is None else o.d, (M,))
    g_L = g_dl if o.L is None else o.L
    g_P = (DISCRETE_GAMMA_P if dt else 1.0) if o.P is None else o.P
    normalisation = least_squares = None
    if weighted:
        normalisation = _discrete_normalisation(row_gains, g_d, g_L, d0, sigma, st, o.step,
                                                floor)
        if adaptation == "least_squares":      # the G_i metric replaces the zeta weights
            normalisation = replace(normalisation, zeta=np.zeros_like(normalisation.zeta))
            least_squares = LeastSquares(weight=d0 / o.step, rate=o.information_rate * d0
                                         / o.step, cap=o.information_cap)
    return AdaptationGains(
        inverse_rate=k_inv, theta_rate=k_th, Gamma=row_gains, d=g_d, L=g_L, P=g_P,
        step=o.step if weighted else None, m2_floor=floor if weighted else None,
        adaptation=adaptation,
        information_rate=o.information_rate if least_squares else None,
        information_cap=o.information_cap if least_squares else None,
        normalisation=normalisation, least_squares=least_squares)


def _scaled_gains(o: MRACGains, st: RowStructure, sc: dict, sigma: np.ndarray,
                  d_nom: np.ndarray, dt, weighted: bool, k_inv: float,
                  k_th: float) -> list[np.ndarray]:
    """``Gamma_ik = kappa m_s^2 (dt) / (|d_0,i| h_s^2 sigma_k^2)``; discrete SDU: capped at
    ``inverse_cap`` / ``theta_cap`` of the admissible ``2/gamma_i^2`` (``gamma_i = |d_0,i|``)."""
    rate = dt if dt else 1.0
    p = st.p
    out = []
    for i, (off, q) in enumerate(zip(st.offsets, st.sizes, strict=True)):
        kap = np.full(q, k_th)
        kap[:p] = k_inv
        g = kap * sc["m2"] * rate / (np.abs(d_nom[i]) * sc["h"] ** 2 * sigma[off:off + q] ** 2)
        if dt and not weighted:
            limit = 2.0 / np.abs(d_nom[i]) ** 2
            frac = np.full(q, o.theta_cap)
            frac[:p] = o.inverse_cap
            g = np.minimum(g, frac * limit)
        out.append(g)
    return out


def _explicit_gains(rows: tuple, st: RowStructure) -> list[np.ndarray]:
    """The ``Gamma`` option as one vector per row of the row's size."""
    if len(rows) != st.M:
        raise ShapeError(f"MRACGains.Gamma must hold one gain vector per row ({st.M}), got "
                         f"{len(rows)}")
    return [as_array(f"MRACGains.Gamma[{i}]", g, (q,)) for i, (g, q) in
            enumerate(zip(rows, st.sizes, strict=True))]


def _discrete_normalisation(row_gains, g_d, g_L, d0, sigma, st, step, floor) -> Normalisation:
    """The weighted per-row ``m_i^2`` of the discrete LDU design (module docstring).

    Weights ``w_k = d0_i Gamma_ik / g``, ``w^chi_i = gamma_i / g``, ``w^eta = Gamma_L / g``
    make every normalised step ``g`` (admissible: ``g < 2``); ``c_i = floor sum_k w_k
    sigma_k^2`` over row ``i`` is the given fraction of the row's weighted sum at the expected
    signal amplitudes ``sigma``.
    """
    M = st.M
    wz = np.concatenate([d0[i] * np.asarray(row_gains[i], float) for i in range(M)]) / step
    row_of = st.row_of
    c = np.array([floor * float(np.sum((wz * sigma**2)[row_of == i])) for i in range(M)])
    c = np.where(c > 0, c, floor)
    return Normalisation(constant=c, zeta=wz, chi=np.asarray(g_d, float) / step,
                         eta=np.full(eta_size(M, "ldu"), g_L / step), per_row=True)
