"""``aircraft-mrac-discrete``: the ``aircraft-mrac`` comparison in discrete time.

The 747 lateral model with ``y = [psi, phi]`` is discretised by zero-order hold with
``dt = 0.5`` s (:func:`plants.aircraft_lateral`); its relative degrees become 1 and
``K_p = C B_d`` (``d* = (-0.018, 0.025)``).  A faster sampling makes ``K_p`` tiny (1e-3 at
0.1 s), the matching gains ``K_p^-1`` huge and pushes the sampling zeros towards -1, so the
surface commands ring; 0.5 s keeps ``max_abs_v`` near 0.33-0.45 rad.  The discrete-time LDU
design of Tao & Burkholder (2011), eqs. (63)-(93) with ``D`` the advance operator, uses the
modified interactor
``xi_m = diag(z - p)``, ``p = exp(-0.5 dt)`` (so ``W_m = 1/(z - p)``, the sampled version of a
0.5 rad/s first-order response), filters ``h_i = z^-1`` (``f_i = z^(n_i)``) and the normalised
gradient increments with the admissible gains ``0 < Gamma_i < 2/d0_i``, ``0 < gamma_L,
gamma_d < 2``; the bounds ``d0_i >= |d*_i|`` given to the controller are about twice the
nominal ``|d*_i|`` (``d0 = (0.037, 0.05)``, so ``Gamma = 30`` on the inverse parameters and 1
elsewhere are admissible).  Designs, dead-zones, projection box, nominal model (10 % low control
effectiveness), command shape and metrics are those of ``aircraft-mrac`` (default horizon
120 s, command amplitude 0.06 rad) (see
:mod:`adaptctl.scenarios.aircraft_mrac`); the reference is scaled by ``1 - p = 1/W_m(1)``.

The ZOH plant has sampling zeros near ``-0.94`` and ``-0.87``: inside the unit circle (the
design is admissible) but lightly damped, so the surface commands carry a decaying alternating
component after each dead-zone crossing.  With the larger dead-zones the inverse adds up to
0.1 rad to the commands (``max_abs_v`` 0.43-0.45 rad at width 0.1).
"""

from __future__ import annotations

from typing import Any

from adaptctl.scenarios import Scenario, ScenarioResult
from adaptctl.scenarios.aircraft_mrac import add_arguments, run_designs
from adaptctl.scenarios.aircraft_mrac import simulation_problem as _problem

__all__ = ["SCENARIO", "DT", "T_FINAL", "simulation_problem", "run"]

DT = 0.5
#: Default horizon (s): the discrete estimator sees one sample per 0.5 s, so it runs longer.
T_FINAL = 120.0


def simulation_problem(t_final: float | None = None, design: str = "adaptive_inverse",
                       deadzone: float = 0.05, **options: Any) -> dict[str, Any]:
    """Arguments of ``control.input_output_response`` for one discrete closed loop.

    Examples
    --------
    >>> prob = simulation_problem(t_final=1.0, design="fixed_nominal")
    >>> prob["sys"].dt, prob["timepts"].size
    (0.5, 3)
    """
    return _problem(T_FINAL if t_final is None else t_final, design, deadzone, DT, **options)


def run(t_final: float | None = None, deadzone: float = 0.05, **options: Any) -> ScenarioResult:
    """Run the three designs of ``aircraft-mrac-discrete``.

    Examples
    --------
    >>> SCENARIO.name
    'aircraft-mrac-discrete'
    """
    return run_designs("aircraft-mrac-discrete", T_FINAL if t_final is None else t_final,
                       deadzone, DT, **options)


SCENARIO = Scenario(
    name="aircraft-mrac-discrete",
    summary="747 lateral MRAC in discrete time (ZOH): LDU design with adaptive dead-zone inverses",
    run=run,
    add_arguments=add_arguments,
    report_options={"t_final": T_FINAL},
    papers="Tao & Burkholder (2011): eqs. (54)-(93), discrete-time version",
    order=21,
)
