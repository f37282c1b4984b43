"""The SDU law's projection of ``P`` onto ``P_bounds`` in the numba kernel: a known drift.

The output-tracking kernel does not project ``P`` as the SDU law (eq. (94)) does when
``P_bounds`` is given: outside the bounds the compiled ``P`` rates differ from the Python law's,
so the Python and the numba engines integrate different laws. Strict: the test starts to pass
(and so fails) once the kernel projects ``P``; then the mark goes.
"""

import numpy as np
import pytest

from adaptctl.analysis import interactor
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.mrac import sdu_adaptive_controller
from adaptctl.plants import aircraft_lateral


@pytest.mark.xfail(strict=True, reason="the output-tracking kernel does not project P onto "
                                       "P_bounds as the SDU law does")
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
