"""Analysis of MIMO plants and loops.

Interactor matrices and high-frequency gains, frequency and gain analysis, cvxpy certificates,
empirical L2 gains and DAE structure algorithms.
"""

__all__: list[str] = []

from analysis.gains import dissipation_margin, dissipation_rate, l2_gain, signal_energy  # noqa: E402

__all__ += ["l2_gain", "signal_energy", "dissipation_rate", "dissipation_margin"]
