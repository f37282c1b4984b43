"""Non-finite and non-real signals at the actuator models: NaN propagates (a dead zone used to
map it to 0, hiding a diverging loop), complex values are refused by name."""

from __future__ import annotations

import control
import numpy as np
import pytest

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.blocks import Backlash, DeadZone, Hysteresis, deadzone
from adaptctl.blocks.deadzone import deadzone_characteristic


def test_deadzone_propagates_nan_and_keeps_infinities():
    out = deadzone_characteristic([np.nan, 0.0, np.inf, -np.inf], 2.0, 1.0, 0.5, -0.5)
    assert np.isnan(out[0]) and out[1] == 0.0 and out[2] == np.inf and out[3] == -np.inf
    assert np.isnan(DeadZone(1.0, 1.0, 0.1, -0.1)(np.nan))
    # inside the band the output is still exactly 0
    assert deadzone_characteristic(0.05, 1.0, 1.0, 0.1, -0.1) == 0.0


def test_deadzone_system_output_is_nan_for_a_nan_input():
    sys = deadzone(1.0, 1.0, 0.1, -0.1)
    y = sys.output(0.0, np.zeros(sys.nstates), [np.nan])
    assert np.isnan(np.asarray(y)).all()
    assert isinstance(sys, control.NonlinearIOSystem)


def test_memory_blocks_propagate_nan():
    assert np.isnan(Backlash(1.0, 0.1, -0.1).step(np.nan, 0.0))
    assert np.isnan(Hysteresis(1.0, 0.5, 0.1, -0.1).step(np.nan, 0.0))


@pytest.mark.parametrize("block", [DeadZone(1.0, 1.0, 0.1, -0.1),
                                   lambda v: Backlash(1.0, 0.1, -0.1).step(v, 0.0),
                                   lambda v: Hysteresis(1.0, 0.5, 0.1, -0.1).step(v, 0.0)])
def test_complex_input_is_a_named_error(block):
    with pytest.raises(InvalidValueError, match=r"v must be real, got complex \(1\+1j\)"):
        block(1 + 1j)
