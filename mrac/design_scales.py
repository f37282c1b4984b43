"""Step 2 of :func:`adaptctl.mrac.design_mrac`: the reference model's bandwidth sets the scales.

At ``s_a = j a`` (discrete: ``exp(j a dt)``), the bandwidth of ``W_m = xi_m^-1``: the
estimator filters ``h_i = 1/f_i`` (Tao & Burkholder (2011), eqs. (75)-(83)), the expected
amplitudes of outputs, commands and states of the matched loop, the normalisation scale ``m_s^2``
of eq. (88), and the expected amplitude of every entry of the regressor ``omega`` -- the
quantities the default gains are divided by (module docstring of :mod:`adaptctl.mrac.design`).
"""

from __future__ import annotations

import numpy as np

from adaptctl.blocks.registry import family
from adaptctl.mrac.design_structure import DesignStructure
from adaptctl.mrac.structure import RowStructure

__all__ = ["estimator_filters", "signal_scales", "regressor_scales", "FILTER_FACTOR"]

FILTER_FACTOR = 10.0  # continuous filters (s + FILTER_FACTOR a)^n_i
# The expected amplitude of each inverse regressor entry of a channel (``factor u_j`` for the
# entries proportional to the command ``v``, ``factor`` for branch indicators) is declared by
# its family (:attr:`adaptctl.blocks.NonlinearityFamily.activity_scales`, the entries of the
# anchored regressors of :mod:`adaptctl.blocks`): ``adaptctl.blocks.family.ACTIVITY`` for most
# entries, the hysteresis module's ``INNER_ACTIVITY`` for its inner-segment entry.


def estimator_filters(structure: DesignStructure, filter_pole: float | None
                      ) -> tuple[list[np.ndarray], float]:
    """The filter polynomials ``f_i`` and the pole in use (default ``10 a``).

    ``f_i`` has the degree ``n_i`` of the largest row degree of ``xi_m`` in rows ``1..i``:
    ``(s + filter_pole)^n_i`` in continuous time, ``z^n_i`` in discrete time.
    """
    pole = FILTER_FACTOR * structure.a if filter_pole is None else float(filter_pole)
    degrees = list(structure.interactor.degrees)
    sizes = [max(degrees[:i + 1]) for i in range(structure.M)]
    if structure.dt:
        return [np.eye(1, n + 1)[0] for n in sizes], pole
    return [np.poly(np.full(n, -pole)) for n in sizes], pole


def signal_scales(structure: DesignStructure, filters: list[np.ndarray],
                  signal_scale: float) -> dict:
    """``y``, ``u``, ``x``, ``h``, ``m2`` and the per-channel/state amplitudes at ``s_a``.

    ``u_s = y_s sigma_max(G_0(s_a)^-1)``, ``x_s = y_s ||(s_a I - A_0 - B_0 K_1^T)^-1 B_0 K_2
    xi_m(s_a)||_F``, ``h_s = max_i |h_i(s_a)|`` (1 in discrete time) and ``m_s^2 = 1 + h_s^2
    (x_s^2 + u_s^2)``.
    """
    P, xi, par, a = structure.plant, structure.interactor, structure.matching, structure.a
    dt = P.dt
    sa = np.exp(1j * a * dt) if dt else 1j * a
    G = np.asarray(P(sa), dtype=complex).reshape(P.noutputs, P.ninputs)
    u_s = signal_scale * float(np.linalg.svd(np.linalg.inv(G), compute_uv=False)[0])
    Ac = np.asarray(P.A) + np.asarray(P.B) @ par.K1.T
    X = np.linalg.solve(sa * np.eye(P.nstates) - Ac, np.asarray(P.B) @ par.K2 @ xi(sa))
    x_s = signal_scale * float(np.linalg.norm(X))
    h_s = 1.0 if dt else max(1.0 / abs(np.polyval(f, sa)) for f in filters)
    m2 = 1.0 + h_s**2 * (x_s**2 + u_s**2)
    Xi = np.asarray(xi(sa), dtype=complex)
    return dict(y=float(signal_scale), u=u_s, x=x_s, h=h_s, m2=m2,
                u_channels=signal_scale * np.linalg.norm(np.linalg.inv(G), axis=1),
                x_states=signal_scale * np.linalg.norm(X, axis=1),
                r_channels=signal_scale * np.linalg.norm(Xi, axis=1))


def regressor_scales(st: RowStructure, kind: str | None, scales: dict) -> np.ndarray:
    """Expected amplitude of every entry of the concatenated regressor ``omega``."""
    Wo, Wa, Wx, Wr, Wu = st.regressor_maps()
    u = scales["u_channels"]
    parts = np.abs(Wx) @ scales["x_states"] + np.abs(Wr) @ scales["r_channels"] + np.abs(Wu) @ u
    if kind:
        entries = family(kind).activity_scales
        s_om = np.array([f * uj if by_u else f for uj in u for f, by_u in entries])
        parts = parts + np.abs(Wo) @ s_om + np.abs(Wa) @ u
    return np.maximum(parts, 1e-12)
