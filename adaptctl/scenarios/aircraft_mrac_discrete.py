"""``aircraft-mrac-discrete``: the ``aircraft-mrac`` comparison in discrete time.

The 747 lateral model with ``y = [psi, phi]`` is discretised by zero-order hold with
``dt = 0.5`` s (:func:`adaptctl.plants.aircraft_lateral`); its relative degrees become 1 and
``K_p = C B_d`` (``d* = (-0.018, 0.025)``).  A faster sampling makes ``K_p`` tiny (1e-3 at
0.1 s), the matching gains ``K_p^-1`` huge and pushes the sampling zeros towards -1, so the
surface commands ring.  The true plant is the perturbed *continuous* model
(:func:`adaptctl.plants.perturbed_plant`, ``--model-error``, ``--seed``) discretised with the same
``dt``, so the model error keeps its meaning of a relative error of physical coefficients.

Every design is built by :func:`adaptctl.mrac.design_mrac` from the discretised nominal model: the
discrete-time LDU design of Tao & Burkholder (2011), eqs. (63)-(93) with ``D`` the advance
operator, ``xi_m = diag(z - p)`` (``p = exp(-a dt)``), filters ``h_i = z^-1``, each row
normalised by its own ``m_i^2`` (:mod:`adaptctl.mrac.normalisation`) with the admissible step ``g =
1.5`` for the known bounds ``d0_i = 2 |d_0,i|`` of the nominal model, and each row of ``Theta``
adapted by normalised least squares (:mod:`adaptctl.mrac.least_squares`; the design's
``gains={"adaptation": "gradient"}`` gives the gradient law (86) instead). Designs,
nonlinearities, options, command shape and metrics are those of ``aircraft-mrac`` (see
:mod:`adaptctl.scenarios.aircraft_mrac`); default horizon 120 s, command amplitude 0.06 rad,
the reference scaled by ``1/W_m(1)``.

The ZOH plant has sampling zeros near ``-0.94`` and ``-0.87``: inside the unit circle (the
design is admissible) but lightly damped, so the surface commands carry a decaying alternating
component after each crossing of a nonlinearity's break points.
"""

from __future__ import annotations

from typing import Any

from adaptctl.scenarios import Scenario, ScenarioResult
from adaptctl.scenarios.aircraft_mrac import add_mrac_arguments, run_designs
from adaptctl.scenarios.aircraft_mrac import simulation_problem as _problem

__all__ = ["SCENARIO", "DT", "T_FINAL", "simulation_problem", "run"]

DT = 0.5
#: Default horizon (s): the discrete estimator sees one sample per 0.5 s, so it runs longer.
T_FINAL = 120.0


def simulation_problem(t_final: float | None = None, design: str = "adaptive_inverse",
                       deadzone: float | None = None, **options: Any) -> dict[str, Any]:
    """Arguments of ``control.input_output_response`` for one discrete closed loop.

    Examples
    --------
    >>> prob = simulation_problem(t_final=1.0, design="fixed_nominal")
    >>> prob["sys"].dt, prob["timepts"].size
    (0.5, 3)
    """
    return _problem(T_FINAL if t_final is None else t_final, design, deadzone, DT, **options)


def run(t_final: float | None = None, **options: Any) -> ScenarioResult:
    """Run the designs of ``aircraft-mrac-discrete``.

    Examples
    --------
    >>> SCENARIO.name
    'aircraft-mrac-discrete'
    """
    return run_designs("aircraft-mrac-discrete", T_FINAL if t_final is None else t_final,
                       DT, **options)


SCENARIO = Scenario(
    name="aircraft-mrac-discrete",
    summary="747 lateral MRAC in discrete time (ZOH) from a nominal model, on a perturbed plant",
    run=run,
    add_arguments=add_mrac_arguments,
    report_options={"t_final": T_FINAL},
    papers="Tao & Burkholder (2011): eqs. (54)-(93), discrete-time version",
    order=21,
)
