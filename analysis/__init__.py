"""Analysis of MIMO plants and loops.

Interactor matrices and high-frequency gains, frequency and gain analysis, cvxpy certificates,
empirical L2 gains and DAE structure algorithms.
"""

from analysis.interactor import (
    Interactor,
    as_square_strictly_proper,
    high_frequency_gain,
    interactor,
    relative_degrees,
)

__all__: list[str] = [
    "Interactor",
    "as_square_strictly_proper",
    "high_frequency_gain",
    "interactor",
    "relative_degrees",
]

from analysis.gains import dissipation_margin, dissipation_rate, l2_gain, signal_energy  # noqa: E402

__all__ += ["l2_gain", "signal_energy", "dissipation_rate", "dissipation_margin"]

from analysis.certificates import (  # noqa: E402
    HinfBound,
    LyapunovCertificate,
    hinf_bound,
    lyapunov_certificate,
)

__all__ += ["LyapunovCertificate", "lyapunov_certificate"]
__all__ += ["HinfBound", "hinf_bound"]

from analysis.frequency import (  # noqa: E402
    LoopMargins,
    SingularValues,
    linearize_loop,
    loop_margins,
    loop_transfer,
    plot_singular_values,
    singular_values,
    state_feedback_loop,
)

__all__ += ["singular_values", "SingularValues", "plot_singular_values", "loop_transfer",
            "state_feedback_loop", "loop_margins", "LoopMargins", "linearize_loop"]

from analysis import dae, errors, signals  # noqa: E402

__all__ += ["dae", "errors", "signals"]

from analysis.simulation import (  # noqa: E402
    AdaptiveIOSystem,
    CompiledSystem,
    FixedStepRK4,
    JointIOSystem,
    MonteCarloResult,
    SampleResult,
    SerialExecutor,
    compile_system,
    initial_state,
    joint_nlsys,
    monte_carlo,
    rk4_options,
    simulate,
)

__all__ += ["simulate", "compile_system", "CompiledSystem", "AdaptiveIOSystem", "initial_state",
            "joint_nlsys", "JointIOSystem", "FixedStepRK4", "rk4_options", "monte_carlo",
            "MonteCarloResult", "SampleResult", "SerialExecutor"]
