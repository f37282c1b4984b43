"""Analysis of MIMO plants and loops.

Interactor matrices and high-frequency gains, frequency and gain analysis, cvxpy certificates,
empirical L2 gains and DAE structure algorithms, and the simulation entry point
:func:`simulate`.
"""

from adaptctl.analysis import dae, errors, signals
from adaptctl.analysis.certificates import (
    HinfBound,
    LyapunovCertificate,
    hinf_bound,
    lyapunov_certificate,
)
from adaptctl.analysis.frequency import (
    LoopMargins,
    SingularValues,
    linearize_loop,
    loop_margins,
    loop_transfer,
    plot_singular_values,
    singular_values,
    state_feedback_loop,
)
from adaptctl.analysis.gains import dissipation_margin, dissipation_rate, l2_gain, signal_energy
from adaptctl.analysis.interactor import (
    Interactor,
    as_square_strictly_proper,
    high_frequency_gain,
    interactor,
    relative_degrees,
)
from adaptctl.analysis.simulation import (
    AdaptiveIOSystem,
    CompiledSystem,
    FixedStepRK4,
    JointIOSystem,
    MonteCarloResult,
    SampleResult,
    SerialExecutor,
    check_response,
    compile_system,
    initial_state,
    joint_nlsys,
    monte_carlo,
    rk4_options,
    simulate,
    start_state,
)

__all__ = [
    "AdaptiveIOSystem",
    "CompiledSystem",
    "FixedStepRK4",
    "HinfBound",
    "Interactor",
    "JointIOSystem",
    "LoopMargins",
    "LyapunovCertificate",
    "MonteCarloResult",
    "SampleResult",
    "SerialExecutor",
    "SingularValues",
    "as_square_strictly_proper",
    "check_response",
    "compile_system",
    "dae",
    "dissipation_margin",
    "dissipation_rate",
    "errors",
    "high_frequency_gain",
    "hinf_bound",
    "initial_state",
    "start_state",
    "interactor",
    "joint_nlsys",
    "l2_gain",
    "linearize_loop",
    "loop_margins",
    "loop_transfer",
    "lyapunov_certificate",
    "monte_carlo",
    "plot_singular_values",
    "relative_degrees",
    "rk4_options",
    "signal_energy",
    "signals",
    "simulate",
    "singular_values",
    "state_feedback_loop",
]
