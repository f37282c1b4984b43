"""Five-bar robot parameters (Abareghi (2015), Table 4-1) and input checks."""

import numpy as np
import pytest

from adaptctl.plants.five_bar import (
    Q0_THESIS,
    FiveBarParameters,
    constraint,
    inertia_matrix,
    passive_angles,
)

PARAMS = FiveBarParameters()
THETA = PARAMS.theta


def test_theta_matches_thesis_values():
    expected = [0.0804, 0.0804, 0.0232, 0.0232, 0.0280, 0.0280, 1.7894, 1.7894, 0.5975, 0.5975]
    np.testing.assert_allclose(THETA, expected, atol=6e-5)


def test_bad_input_raises():
    with pytest.raises(ValueError, match="m must have length 4"):
        FiveBarParameters(m=(1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="lc must be finite and positive"):
        FiveBarParameters(lc=(0.3, -0.3, 0.2, 0.2))
    with pytest.raises(ValueError, match="d must be finite and positive"):
        FiveBarParameters(d=0.0)
    with pytest.raises(ValueError, match="theta must have length 10"):
        inertia_matrix(Q0_THESIS, np.ones(9))
    with pytest.raises(ValueError, match="q must have length 4"):
        constraint([0.0, 0.0])
    with pytest.raises(ValueError, match="branch"):
        passive_angles([0.0, 0.0], branch=0)
