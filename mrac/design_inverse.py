"""The actuator inverse of :func:`adaptctl.mrac.design_mrac` (Tao & Burkholder (2011), (7)-(9)).

For each family of the registry (:mod:`adaptctl.blocks.registry`): the parameters per channel
``theta_N`` and the identity-like nominal inverse (:data:`NONLINEARITIES`, from the families),
the nominal parameters the estimates start from (:func:`nominal_inverse_parameters`), the default
projection box of the estimates (:func:`inverse_box`, one rule per role of an entry of
``theta_N``) and the inverse block of the design (:func:`inverse_block`): the adaptive inverse, or
for the fixed nominal design the fixed inverse of the nominal parameters.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import AdaptctlError
from adaptctl.blocks.family import INNER_SLOPE, NEGATIVE, POSITIVE, SLOPE
from adaptctl.blocks.registry import FAMILIES, family

__all__ = ["NONLINEARITIES", "nominal_inverse_parameters", "inverse_box", "inverse_block"]

#: Parameters per channel and the identity-like nominal inverse of each registered family.
NONLINEARITIES: dict[str, tuple[int, tuple[float, ...]]] = {
    name: (f.n_theta, f.nominal_theta) for name, f in FAMILIES.items()}

#: Default (lower, upper) of an entry of ``theta_N`` by its role, from the channel's nominal
#: ``t``, the entry ``k``, the offset bound ``B`` and the outer slope ``m_0 = t[outer]``.
_BOX_RULES = {
    SLOPE: lambda t, k, B, outer: (t[k] / 2, 2 * t[k]),
    POSITIVE: lambda t, k, B, outer: (0.0, B),
    NEGATIVE: lambda t, k, B, outer: (-B, 0.0),
    # inner slope below the smallest admissible outer slope: every point of the box is a
    # hysteresis (m_t < m), and the estimate cannot turn the inner segment into a line steeper
    # than the outer ones
    INNER_SLOPE: lambda t, k, B, outer: (min(0.05 * t[outer], t[k]), max(t[outer] / 2, t[k])),
}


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
    fam = family(kind)
    p = fam.n_theta
    if nominal_inverse is None:
        return np.tile(np.asarray(fam.nominal_theta, float), (M, 1))
    t = np.asarray(nominal_inverse, dtype=float)
    if t.ndim == 1:
        t = np.tile(t, (M, 1))
    if t.shape != (M, p) or not np.all(np.isfinite(t)):
        raise AdaptctlError(f"nominal_inverse for a {kind} must have shape ({p},) or ({M}, {p}) "
                            f"and be finite, got {np.asarray(nominal_inverse).tolist()}")
    if np.any(t[:, list(fam.slope_indices)] <= 0):
        raise AdaptctlError(f"nominal_inverse slopes must be positive, got {t.tolist()}")
    return t


def inverse_box(kind: str, theta0: np.ndarray, u_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Default (lower, upper) of each channel's inverse parameters, shape (M, p) each.

    Slopes in ``[m_0/2, 2 m_0]``; break-point products ``m b`` (``m c``) on their sign side and
    at most ``B = max(4 |m_0 b_0|, u_s/2)``; an inner slope ``m_t`` (hysteresis) in
    ``[0.05 m_0, m_0/2]`` (widened to a nominal ``m_t0`` outside).

    Examples
    --------
    >>> lo, hi = inverse_box("deadzone", np.array([[1.0, 0.1, 1.0, -0.05]]), 0.2)
    >>> lo.tolist(), hi.tolist()
    ([[0.5, 0.0, 0.5, -0.4]], [[2.0, 0.4, 2.0, 0.0]])
    """
    fam = family(kind)
    M, p = theta0.shape
    rules = [_BOX_RULES[e.role] for e in fam.theta_entries]
    offsets, outer = fam.offset_indices, fam.outer_slope_index
    lo, hi = np.empty((M, p)), np.empty((M, p))
    for i in range(M):
        t = theta0[i]
        B = max([4 * abs(t[k]) for k in offsets] + [u_s / 2])
        for k, rule in enumerate(rules):
            lo[i, k], hi[i, k] = rule(t, k, B, outer)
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
    fam = family(kind)
    if adaptive:
        return fam.adaptive_inverse(theta0.shape[0], dt=dt)
    if np.allclose(theta0, np.asarray(fam.nominal_theta)):
        return None
    return fam.inverse(**fam.parameters_of(theta0), dt=dt, name="nominal_inverse")
