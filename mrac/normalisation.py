"""The normalisation ``m^2`` of the output-tracking laws (Tao & Burkholder (2011), eq. (88)).

The paper normalises every increment by one common

    ``m^2 = 1 + sum_i zeta_i^T zeta_i + sum_i chi_i^2 + sum_i etabar_i^T etabar_i``

(SDU: ``ebar^T ebar`` in place of the ``etabar`` terms).  :class:`Normalisation` is that
signal with weights, a constant and optionally one value per row:

    ``s_i = sum_k w_k zeta_ik^2 + w^chi_i chi_i^2 + sum_j w_j^eta eta_ij^2``,
    ``m_i^2 = c_i + s_i`` (per row) or ``m^2 = c + sum_i s_i`` (common),

with ``eta_ij`` the entries of ``etabar_i`` (LDU) or ``ebar_i`` (SDU).  Weights ``w`` are the
paper's law after a diagonal change of the parameter coordinates (``Theta_k -> Theta_k /
sqrt(w_k)``, and the regressor the other way), so the Lyapunov function (90) and its
decrease are those of the paper in the new coordinates.  Row ``i``'s estimation error (83)
depends on row ``i``'s estimates only, and (90) is a sum over rows, so each row may be
normalised by its own ``m_i^2``: the decrease ``V(t+1) - V(t) <= -(1 - g/2) sum_i eps_i^2 /
m_i^2`` holds row by row.  The SDU ``P`` law mixes the rows and keeps the common form.

Discrete-time admissibility (the paper's ``0 < Gamma_i < 2/d0_i``, ``0 < gamma_i < 2``,
``0 < Gamma_L < 2``) becomes, entry by entry, ``d0_i Gamma_ik < 2 w_k``, ``gamma_i < 2
w^chi_i`` and ``Gamma_L < 2 w^eta``: with the paper's unit weights it is the paper's condition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptctl.analysis.errors import InvalidValueError

__all__ = ["Normalisation", "eta_size"]


def eta_size(M: int, estimator: str) -> int:
    """Entries of the ``eta`` terms of ``m^2``: the ``etabar`` entries (one per ``theta_L``
    entry, ``M (M - 1) / 2``) for LDU, the ``ebar_i`` (``M``) for SDU."""
    return M * (M - 1) // 2 if estimator == "ldu" else M


@dataclass(frozen=True)
class Normalisation:
    """Weights, constants and form of the normalisation ``m^2`` (module docstring).

    Parameters
    ----------
    constant : ndarray, shape (M,)
        ``c_i > 0`` per row (common form: only ``constant[0]`` is used).
    zeta : ndarray, shape (n_theta,)
        Weight ``w_k >= 0`` of each entry of the concatenated filtered regressor ``zeta``.
    chi : ndarray, shape (M,)
        Weight of each swapping signal ``chi_i``.
    eta : ndarray
        Weight of each ``etabar`` entry (LDU, in the order of the law's ``theta_L``) or of
        each ``ebar_i`` (SDU).
    per_row : bool
        One ``m_i^2`` per row (LDU only) instead of the common ``m^2``.

    Examples
    --------
    >>> n = Normalisation.paper(M=2, n_theta=5, n_eta=1)
    >>> n.constant.tolist(), n.zeta.tolist(), n.per_row
    ([1.0, 1.0], [1.0, 1.0, 1.0, 1.0, 1.0], False)
    """

    constant: np.ndarray
    zeta: np.ndarray
    chi: np.ndarray
    eta: np.ndarray
    per_row: bool = False

    @classmethod
    def paper(cls, M: int, n_theta: int, n_eta: int) -> Normalisation:
        """The common, unweighted ``m^2`` of eq. (88)."""
        return cls(np.ones(M), np.ones(n_theta), np.ones(M), np.ones(n_eta), False)

    @property
    def is_paper(self) -> bool:
        """True for the unweighted common form of eq. (88)."""
        return (not self.per_row and self.constant[0] == 1.0 and np.all(self.zeta == 1.0)
                and np.all(self.chi == 1.0) and np.all(self.eta == 1.0))

    def checked(self, M: int, n_theta: int, n_eta: int, estimator: str) -> Normalisation:
        """This normalisation as float arrays, validated for a law of the given sizes.

        Raises
        ------
        adaptctl.analysis.errors.InvalidValueError
            Wrong sizes, a constant that is not finite and positive, a negative or non-finite
            weight, or the per-row form for the SDU estimator.
        """
        parts = {}
        for name, size in (("constant", M), ("zeta", n_theta), ("chi", M), ("eta", n_eta)):
            v = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if v.size != size:
                raise InvalidValueError(f"normalisation.{name} must have {size} entries, got "
                                        f"{v.size}")
            if not np.all(np.isfinite(v)) or np.any(v < 0):
                raise InvalidValueError(f"normalisation.{name} must be finite and >= 0, got "
                                        f"{v.tolist()}")
            parts[name] = v
        if np.any(parts["constant"] <= 0):
            raise InvalidValueError(f"normalisation.constant must be positive (it keeps m^2 > 0 "
                                    f"when the signals vanish), got {parts['constant'].tolist()}")
        if self.per_row and estimator != "ldu":
            raise InvalidValueError("a per-row normalisation needs the LDU estimator: the SDU "
                                    "P law mixes the rows")
        return Normalisation(per_row=bool(self.per_row), **parts)
