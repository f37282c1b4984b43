"""Shared fixtures of the five-bar tests."""

import numpy as np
import pytest
from hypothesis import assume

from adaptctl.analysis.errors import SingularConfigurationError
from adaptctl.plants.five_bar import passive_angles


@pytest.fixture(scope="session")
def pose():
    """``pose(d1, d2)``: a loop-closing pose near the thesis's motion (between the initial and
    desired poses), active angles ``0.8 + d``; a draw that cannot close the loop is rejected."""
    def make(d1: float, d2: float) -> np.ndarray:
        qa = np.array([0.8 + d1, 0.8 + d2])
        try:
            return np.concatenate([qa, passive_angles(qa)])
        except SingularConfigurationError:
            assume(False)
    return make
