"""Adaptive control designs: decompositions of K_p, nominal matching, MRAC, backstepping."""

__all__: list[str] = []
