"""The fixed-step RK4 solver: order of accuracy, its step check, and the solve_ivp options."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from adaptctl.analysis.simulation import FixedStepRK4, rk4_options


def test_fixed_step_rk4_order():
    errs = []
    for h in (0.1, 0.05):
        sol = solve_ivp(lambda t, y: np.array([y[1], -y[0]]), (0, 2), [1.0, 0.0],
                        method=FixedStepRK4, step=h)
        errs.append(abs(sol.y[0, -1] - np.cos(2.0)))
    assert errs[0] / errs[1] == pytest.approx(16, rel=0.15)
    with pytest.raises(ValueError, match="step"):
        solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=FixedStepRK4, step=-1)


def test_rk4_options_select_the_solver():
    opts = rk4_options(0.05)
    assert opts == {"method": FixedStepRK4, "step": 0.05}
    sol = solve_ivp(lambda t, y: -y, (0, 1), [1.0], **opts)
    assert sol.y[0, -1] == pytest.approx(np.exp(-1), abs=1e-7)
    with pytest.raises(ValueError, match="positive finite"):
        rk4_options(float("nan"))
