"""Structure algorithms for nonlinear semi-explicit DAEs (Abareghi (2015), Chapter 2).

* :class:`SemiExplicitDAE` — the affine model class (eqs. (2-8)-(2-10)) and a safe text
  constructor (:meth:`SemiExplicitDAE.from_strings`).
* :func:`differential_index` — the differential index (Section 2.1.2).
* :func:`characteristic_number` — Algorithm 1, generalized characteristic number.
* :func:`regularize` — Algorithm 2, hidden constraints and a full-row-rank algebraic equation,
  consistent initialisation, index-reduced simulation with drift measurement (Baumgarte
  stabilisation or projection), :meth:`Regularization.to_iosystem`.
* :func:`standardize` — Algorithm 3, output coordinates, complementary coordinates, regular
  feedback ``u = alpha(x) + beta(x) v`` and the lower-triangular form (eq. (2-46)),
  :meth:`Standardization.check_triangular`, :meth:`Standardization.to_iosystem`.
"""

from adaptctl.analysis.dae.characteristic import (
    CharacteristicNumber,
    characteristic_number,
)
from adaptctl.analysis.dae.examples import cartesian_pendulum
from adaptctl.analysis.dae.index import differential_index
from adaptctl.analysis.dae.model import ALLOWED_FUNCTIONS, SemiExplicitDAE, parse_expression
from adaptctl.analysis.dae.numeric import NumericDAE
from adaptctl.analysis.dae.regularize import (
    HiddenChain,
    ReducedSimulation,
    Regularization,
    regularize,
)
from adaptctl.analysis.dae.standardize import Standardization, TriangularViolation, standardize

__all__ = [
    "SemiExplicitDAE",
    "parse_expression",
    "ALLOWED_FUNCTIONS",
    "differential_index",
    "characteristic_number",
    "CharacteristicNumber",
    "regularize",
    "Regularization",
    "HiddenChain",
    "ReducedSimulation",
    "standardize",
    "Standardization",
    "TriangularViolation",
    "NumericDAE",
    "cartesian_pendulum",
]
