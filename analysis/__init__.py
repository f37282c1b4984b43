"""Analysis of MIMO plants and loops.

Interactor matrices and high-frequency gains, frequency and gain analysis, cvxpy certificates,
empirical L2 gains and DAE structure algorithms.
"""

__all__: list[str] = []
