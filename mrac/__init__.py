"""Adaptive control designs: decompositions of K_p, nominal matching, MRAC, backstepping."""

from mrac.decompositions import KpConditioning, kp_conditioning, ldu, leading_minors, sdu
from mrac.matching import matching_closed_loop, output_tracking_gains, unstable_zeros

__all__: list[str] = [
    "KpConditioning",
    "kp_conditioning",
    "ldu",
    "leading_minors",
    "sdu",
    "matching_closed_loop",
    "output_tracking_gains",
    "unstable_zeros",
]
