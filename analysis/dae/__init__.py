"""Structure algorithms for nonlinear semi-explicit DAEs (Abareghi (2015), Chapter 2).

* :class:`SemiExplicitDAE` — the affine model class (eqs. (2-8)-(2-10)) and a safe text
  constructor.
"""

from analysis.dae.model import ALLOWED_FUNCTIONS, SemiExplicitDAE, parse_expression

__all__ = ["SemiExplicitDAE", "parse_expression", "ALLOWED_FUNCTIONS"]
