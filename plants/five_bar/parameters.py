"""Link parameters of the five-bar robot and the reference values of Abareghi (2015), Ch. 4.

The link parameters are those of Table 4-1 of the thesis, with the column assignment
reconstructed so that the thesis's initial estimate ``Theta(0)`` equals the nominal values
rounded and the thesis's poses close the loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.analysis.validation import checked_signal, checked_vector

__all__ = ["FiveBarParameters", "THETA0_THESIS", "Q0_THESIS", "QD_THESIS"]

#: Thesis initial estimate of Theta, Abareghi (2015), Section 4.6.
THETA0_THESIS = np.array([0.08, 0.08, 0.02, 0.02, 0.03, 0.03, 1.8, 1.8, 0.6, 0.6])
#: Thesis initial pose (q1, q2, q3, q4) in rad (Section 4.6; q3, q4 closed to 1e-4 deg).
Q0_THESIS = np.deg2rad([0.0, 0.0, 62.5568, 117.4432])
#: Thesis desired pose (only q1, q2 are commanded).
QD_THESIS = np.deg2rad([90.0, 90.0, -27.44, 27.44])


@dataclass(frozen=True)
class FiveBarParameters:
    """Link parameters of the five-bar robot, Abareghi (2015), Table 4-1.

    Attributes
    ----------
    m, l, lc, inertia : tuple of 4 floats
        Mass (kg), length (m), distance from the lower joint to the centre of mass (m) and
        inertia about the centre of mass (kg m^2) of links 1..4.
    d : float
        Distance between the motor shafts (m).
    g : float
        Gravitational acceleration (m/s^2).

    Examples
    --------
    >>> p = FiveBarParameters()
    >>> np.round(p.theta, 4)
    array([0.0804, 0.0804, 0.0232, 0.0232, 0.028 , 0.028 , 1.7894, 1.7894,
           0.5975, 0.5975])
    """

    m: tuple[float, ...] = (0.1950, 0.1950, 0.2538, 0.2538)
    l: tuple[float, ...] = (0.4600, 0.4600, 0.4600, 0.4600)
    lc: tuple[float, ...] = (0.3367, 0.3367, 0.2400, 0.2400)
    inertia: tuple[float, ...] = (4.5667e-3, 4.5667e-3, 8.626e-3, 8.626e-3)
    d: float = 0.4240
    g: float = 9.81

    def __post_init__(self) -> None:
        for name in ("m", "l", "lc", "inertia"):
            arr = checked_vector(getattr(self, name), name, 4, positive=True)
            object.__setattr__(self, name, tuple(float(v) for v in arr))
        for name in ("d", "g"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and positive, got {value}")

    @property
    def theta(self) -> np.ndarray:
        """The ten base parameters Theta (eq. (4-1)), shape (10,)."""
        m1, m2, m3, m4 = self.m
        l1, l2, _, _ = self.l
        c1, c2, c3, c4 = self.lc
        i1, i2, i3, i4 = self.inertia
        g = self.g
        return np.array([
            i1 + m1 * c1**2 + m3 * l1**2,
            i2 + m2 * c2**2 + m4 * l2**2,
            i3 + m3 * c3**2,
            i4 + m4 * c4**2,
            m3 * l1 * c3,
            m4 * l2 * c4,
            g * (m1 * c1 + m3 * l1),
            g * (m2 * c2 + m4 * l2),
            g * m3 * c3,
            g * m4 * c4,
        ])


#: The Table 4-1 values (immutable), used wherever no parameters are given.
_NOMINAL = FiveBarParameters()


def _params(params: FiveBarParameters | None) -> FiveBarParameters:
    if params is None:
        return _NOMINAL
    if not isinstance(params, FiveBarParameters):
        raise ValueError(f"params must be a FiveBarParameters, got {type(params).__name__}")
    return params


def _theta(theta: ArrayLike | None, params: FiveBarParameters | None) -> np.ndarray:
    if theta is None:
        return _params(params).theta
    arr = np.asarray(theta, dtype=float)
    if arr.shape != (10,):
        raise ValueError(f"theta must have length 10, got shape {arr.shape}")
    return arr


def _q4(q: ArrayLike, name: str = "q") -> np.ndarray:
    arr = checked_signal(q, name)
    if arr.shape != (4,):
        raise ShapeError(f"q must have length 4 (q1, q2, q3, q4), got shape {arr.shape}")
    return arr


def _branch(branch: int) -> int:
    if isinstance(branch, bool) or branch not in (1, -1):
        raise InvalidValueError(f"branch must be 1 or -1, got {branch!r}")
    return branch


def _qa(qa: ArrayLike) -> np.ndarray:
    arr = checked_signal(qa, "qa")
    if arr.shape != (2,):
        raise ShapeError(f"qa must have length 2 (q1, q2), got shape {arr.shape}")
    return arr
