"""The actuator inverse of :func:`adaptctl.mrac.design_mrac` (Tao & Burkholder (2011), (7)-(9)).

For each form of the actuator nonlinearity: the parameters per channel ``theta_N`` and the
identity-like nominal inverse (:data:`NONLINEARITIES`), the nominal parameters the estimates
start from (:func:`nominal_inverse_parameters`), the default projection box of the estimates
(:func:`inverse_box`) and the inverse block of the design (:func:`inverse_block`): the adaptive
inverse, or for the fixed nominal design the fixed inverse of the nominal parameters.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import AdaptctlError
from adaptctl.blocks import (
    adaptive_backlash_inverse,
    adaptive_deadzone_inverse,
    adaptive_hysteresis_inverse,
    backlash_inverse,
    deadzone_inverse,
    hysteresis_inverse,
)

__all__ = ["NONLINEARITIES", "nominal_inverse_parameters", "inverse_box", "inverse_block"]

#: Parameters per channel and the identity-like nominal inverse of each nonlinearity form.
NONLINEARITIES: dict[str, tuple[int, tuple[float, ...]]] = {
    "deadzone": (4, (1.0, 0.0, 1.0, 0.0)),       # [m_r, m_r b_r, m_l, m_l b_l]
    "backlash": (3, (1.0, 0.0, 0.0)),            # [m, m c_r, m c_l]
    "hysteresis": (4, (1.0, 0.0, 0.0, 0.5)),     # [m, m c_r, m c_l, m_t]
}
_ADAPTIVE_INVERSES = {"deadzone": adaptive_deadzone_inverse, "backlash": adaptive_backlash_inverse,
                      "hysteresis": adaptive_hysteresis_inverse}


def nominal_inverse_parameters(kind: str | None, M: int,
                               nominal_inverse: ArrayLike | None) -> np.ndarray | None:
    """The nominal ``theta_N0`` (M, p): ``nominal_inverse`` or the identity; None without inverse.

    Raises
    ------
    adaptctl.analysis.errors.AdaptctlError
        A shape other than ``(p,)`` or ``(M, p)``, a non-finite entry, a slope ``<= 0``.

    Examples
    --------
    >>> nominal_inverse_parameters("backlash", 2, None).tolist()
    [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    """
    if not kind:
        return None
    p, ident = NONLINEARITIES[kind]
    if nominal_inverse is None:
        return np.tile(np.asarray(ident, float), (M, 1))
    t = np.asarray(nominal_inverse, dtype=float)
    if t.ndim == 1:
        t = np.tile(t, (M, 1))
    if t.shape != (M, p) or not np.all(np.isfinite(t)):
        raise AdaptctlError(f"nominal_inverse for a {kind} must have shape ({p},) or ({M}, {p}) "
                            f"and be finite, got {np.asarray(nominal_inverse).tolist()}")
    slopes = t[:, [0, 3]] if kind == "hysteresis" else t[:, [0, 2]] if kind == "deadzone" \
        else t[:, [0]]
    if np.any(slopes <= 0):
        raise AdaptctlError(f"nominal_inverse slopes must be positive, got {t.tolist()}")
    return t


def inverse_box(kind: str, theta0: np.ndarray, u_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Default (lower, upper) of each channel's inverse parameters, shape (M, p) each.

    Slopes in ``[m_0/2, 2 m_0]``; break-point products ``m b`` (``m c``) on their sign side and
    at most ``B = max(4 |m_0 b_0|, u_s/2)``; the hysteresis inner slope ``m_t`` in
    ``[0.05 m_0, m_0/2]`` (widened to a nominal ``m_t0`` outside).
    """
    M, p = theta0.shape
    lo, hi = np.empty((M, p)), np.empty((M, p))
    for i in range(M):
        t = theta0[i]
        if kind == "deadzone":
            B = max(4 * abs(t[1]), 4 * abs(t[3]), u_s / 2)
            lo[i] = [t[0] / 2, 0.0, t[2] / 2, -B]
            hi[i] = [2 * t[0], B, 2 * t[2], 0.0]
        elif kind == "backlash":
            B = max(4 * abs(t[1]), 4 * abs(t[2]), u_s / 2)
            lo[i] = [t[0] / 2, 0.0, -B]
            hi[i] = [2 * t[0], B, 0.0]
        else:
            B = max(4 * abs(t[1]), 4 * abs(t[2]), u_s / 2)
            # inner slope below the smallest admissible outer slope: every point of the box
            # is a hysteresis (m_t < m), and the estimate cannot turn the inner segment into
            # a line steeper than the outer ones
            lo[i] = [t[0] / 2, 0.0, -B, min(0.05 * t[0], t[3])]
            hi[i] = [2 * t[0], B, 0.0, max(t[0] / 2, t[3])]
    return lo, hi


def inverse_block(kind: str | None, theta0: np.ndarray | None, dt, *,
                  adaptive: bool) -> control.InputOutputSystem | None:
    """The design's inverse: adaptive, fixed at ``theta0`` (None when that is the identity), or
    None without nonlinearity.

    Examples
    --------
    >>> inverse_block("deadzone", np.tile([1.0, 0.0, 1.0, 0.0], (2, 1)), 0, adaptive=True).name
    'adaptive_deadzone_inverse'
    """
    if not kind:
        return None
    if adaptive:
        return _ADAPTIVE_INVERSES[kind](theta0.shape[0], dt=dt)
    if np.allclose(theta0, np.asarray(NONLINEARITIES[kind][1])):
        return None
    t = theta0
    if kind == "deadzone":
        return deadzone_inverse(t[:, 0], t[:, 2], t[:, 1] / t[:, 0], t[:, 3] / t[:, 2],
                                dt=dt, name="nominal_inverse")
    if kind == "backlash":
        return backlash_inverse(t[:, 0], t[:, 1] / t[:, 0], t[:, 2] / t[:, 0], dt=dt,
                                name="nominal_inverse")
    return hysteresis_inverse(t[:, 0], t[:, 3], t[:, 1] / t[:, 0], t[:, 2] / t[:, 0], dt=dt,
                              name="nominal_inverse")
