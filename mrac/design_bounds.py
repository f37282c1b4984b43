"""The projection bounds of :func:`adaptctl.mrac.design_mrac` (Tao & Burkholder (2011), (85)-(91)).

From the :class:`adaptctl.mrac.ProjectionBounds` options and the nominal model:

* ``Theta``: each entry within ``2 |Theta_0,k| + 0.2 max_j |Theta_0,ij|`` of its nominal value
  (row ``i``), the inverse entries in their own box
  (:func:`adaptctl.mrac.design_inverse.inverse_box`);
* ``d_i`` of the nominal sign with ``|d_i|`` in ``[|d_0,i|/3, 3 |d_0,i|]``, in discrete time at
  most the known bound ``d0_i = 2 |d_0,i|`` on ``|d*_i|``;
* SDU: the eigenvalues of ``P`` in ``[1/(3 lambda_max(S_0)), 3/lambda_min(S_0)]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptctl.mrac.design_checks import as_array
from adaptctl.mrac.design_inverse import inverse_box
from adaptctl.mrac.design_options import ProjectionBounds
from adaptctl.mrac.design_structure import DesignStructure
from adaptctl.mrac.parameters import LDUParameters, SDUParameters
from adaptctl.mrac.structure import RowStructure

__all__ = ["DesignBounds", "design_bounds", "D_RANGE", "D0_FACTOR"]

D_RANGE = 3.0        # |d_i| in [|d_0i| / D_RANGE, D_RANGE |d_0i|]; eigenvalues of P likewise
D0_FACTOR = 2.0      # discrete: d0_i = D0_FACTOR |d_0i|


@dataclass(frozen=True, eq=False)
class DesignBounds:
    """The projection bounds in use (module docstring).

    Attributes
    ----------
    inverse : (lower, upper) of shape (M, p) each, or None
        The inverse parameters' box (None without inverse).
    theta : (lower, upper)
        Box of the concatenated ``Theta``.
    d : (lower, upper)
        Box of the ``d_i`` (LDU).
    d0 : ndarray or None
        Discrete time: the known bounds ``|d*_i| <= d0_i``.
    P : (lower, upper) or None
        Eigenvalue bounds of ``P`` (adaptive SDU designs only).
    """

    inverse: tuple[np.ndarray, np.ndarray] | None
    theta: tuple[np.ndarray, np.ndarray]
    d: tuple[np.ndarray, np.ndarray]
    d0: np.ndarray | None
    P: tuple[float, float] | None = None

    def report(self) -> dict:
        """The bounds as :attr:`adaptctl.mrac.MRACDesign.bounds` reports them."""
        out = {"inverse": self.inverse, "theta": self.theta, "d": self.d, "d0": self.d0}
        if self.P is not None:
            out["P"] = self.P
        return out


def design_bounds(options: ProjectionBounds, structure: DesignStructure,
                  initial: LDUParameters | SDUParameters, kind: str | None,
                  theta0: np.ndarray | None, u_s: float, *, with_P: bool) -> DesignBounds:
    """Every projection bound: the options where given, else the defaults (module docstring).

    ``with_P``: an adaptive SDU design, whose estimate ``P`` is projected.
    """
    M, signs, d_nom = structure.M, structure.signs, structure.d
    st: RowStructure = initial.structure
    d0 = None
    if structure.dt:
        d0 = (D0_FACTOR * np.abs(d_nom) if options.d0 is None
              else as_array("ProjectionBounds.d0", options.d0, (M,)))
    inv = None
    if kind:
        p = theta0.shape[1]
        inv = (inverse_box(kind, theta0, u_s) if options.inverse is None else
               tuple(as_array("ProjectionBounds.inverse", b, (M, p)) for b in options.inverse))
    if options.theta is None:
        theta = _theta_box(initial, st, inv)
    else:
        theta = tuple(as_array("ProjectionBounds.theta", b, (st.total,)) for b in options.theta)
    if options.d is None:
        mag_lo, mag_hi = np.abs(d_nom) / D_RANGE, D_RANGE * np.abs(d_nom)
        if d0 is not None:
            mag_hi = np.minimum(mag_hi, d0)
        d = (np.where(signs > 0, mag_lo, -mag_hi), np.where(signs > 0, mag_hi, -mag_lo))
    else:
        d = tuple(as_array("ProjectionBounds.d", b, (M,)) for b in options.d)
    P = None
    if with_P:
        if options.P is None:
            ev = np.linalg.eigvalsh(initial.S)
            P = (float(1.0 / (D_RANGE * ev.max())), float(D_RANGE / ev.min()))
        else:
            P = options.P
    return DesignBounds(inverse=inv, theta=theta, d=d, d0=d0, P=P)


def _theta_box(par, st: RowStructure, inv) -> tuple[np.ndarray, np.ndarray]:
    """Default box of the concatenated Theta (module docstring), the inverse entries ``inv``."""
    lo, hi = [], []
    for th in par.Theta:
        th = np.asarray(th, dtype=float)
        w = 2 * np.abs(th) + 0.2 * (np.max(np.abs(th)) if th.size else 0.0)
        w = np.where(w > 0, w, 1.0)
        lo.append(th - w)
        hi.append(th + w)
    lo, hi = np.concatenate(lo), np.concatenate(hi)
    if st.inverse:
        idx = st.theta_n_index().reshape(st.M, st.p)
        lo[idx], hi[idx] = inv
    return lo, hi
