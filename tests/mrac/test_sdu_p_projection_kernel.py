"""The SDU law's projection of ``P`` onto ``P_bounds`` in the numba kernel.

Regression: the output-tracking kernel once left out the projection of ``P`` that the SDU law
(eq. (94)) applies when ``P_bounds`` is given, so at an eigenvalue of ``P`` at a bound the
compiled ``P`` rates differed from the Python law's (the parity test's draws stay inside the
bounds and could not see it).
"""

import numpy as np

from adaptctl.analysis import interactor
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.mrac import sdu_adaptive_controller
from adaptctl.plants import aircraft_lateral


def test_sdu_kernel_projects_p_as_the_python_law():
    plant = aircraft_lateral(outputs=("psi", "phi"))
    ctrl = sdu_adaptive_controller(interactor(plant, a=0.5), plant.nstates, [-1.0, 1.0],
                                   P_bounds=(0.5, 2.0))
    p_states = [i for i, label in enumerate(ctrl.state_labels) if label.startswith("P[")]
    assert len(p_states) == 4
    rng = np.random.default_rng(0)
    x = ctrl.x0 + 0.1 * rng.normal(size=ctrl.nstates)
    x[p_states] = (0.1 * np.eye(2)).ravel()          # eig(P) = 0.1, below the lower bound
    u = rng.normal(size=ctrl.ninputs)
    python = ctrl.updfcn(0.0, x, u, {})
    assert python[p_states[0]] == 0.0                  # the Python law holds P at the face
    kernel = kernel_of(ctrl)
    np.testing.assert_allclose(kernel.update(0.0, x, u, kernel.params), python,
                               rtol=1e-9, atol=1e-12)


def test_inside_the_bounds_the_rates_are_unchanged():
    plant = aircraft_lateral(outputs=("psi", "phi"))
    xi = interactor(plant, a=0.5)
    bounded = sdu_adaptive_controller(xi, plant.nstates, [-1.0, 1.0], P_bounds=(0.5, 2.0))
    free = sdu_adaptive_controller(xi, plant.nstates, [-1.0, 1.0])
    rng = np.random.default_rng(1)
    x = free.x0 + 0.01 * rng.normal(size=free.nstates)     # P near its start, inside
    u = rng.normal(size=free.ninputs)
    kb, kf = kernel_of(bounded), kernel_of(free)
    np.testing.assert_array_equal(kb.update(0.0, x, u, kb.params), kf.update(0.0, x, u, kf.params))
