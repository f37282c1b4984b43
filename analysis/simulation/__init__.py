"""Everything that integrates a system: one entry point, :func:`simulate`, and its parts.

* :func:`simulate` — a drop-in replacement for :func:`control.input_output_response` that
  compiles the interconnection once (:func:`compile_system`, :class:`CompiledSystem`), selects
  the fixed-step solver with ``step=``, starts from :func:`initial_state` and refuses diverged
  responses (:func:`check_response`).
* :class:`AdaptiveIOSystem` — the block type for systems with memory and laws; its ``x0`` is
  gathered by :func:`initial_state`. :func:`joint_nlsys` / :class:`JointIOSystem` build blocks
  whose update and output come from one evaluation.
* :class:`FixedStepRK4` / :func:`rk4_options` — a fixed-step solver for loops with
  discontinuous adaptive inverses.
* :func:`monte_carlo` — seeded campaigns on any executor.
"""

from adaptctl.analysis.simulation.compiled import CompiledSystem
from adaptctl.analysis.simulation.engine import compile_system
from adaptctl.analysis.simulation.fixed_step import FixedStepRK4, rk4_options
from adaptctl.analysis.simulation.montecarlo import (
    MonteCarloResult,
    SampleResult,
    SerialExecutor,
    monte_carlo,
)
from adaptctl.analysis.simulation.response import check_response, simulate
from adaptctl.analysis.simulation.systems import (
    AdaptiveIOSystem,
    JointIOSystem,
    initial_state,
    joint_nlsys,
    start_state,
)

__all__ = [
    "AdaptiveIOSystem",
    "CompiledSystem",
    "FixedStepRK4",
    "JointIOSystem",
    "MonteCarloResult",
    "SampleResult",
    "SerialExecutor",
    "check_response",
    "compile_system",
    "initial_state",
    "start_state",
    "joint_nlsys",
    "monte_carlo",
    "rk4_options",
    "simulate",
]
