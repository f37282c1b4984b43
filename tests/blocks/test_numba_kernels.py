"""Numba kernels of the dead-zone blocks against their Python output functions."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl import blocks
from adaptctl.analysis.simulation.kernels import kernel_of

finite = st.floats(-5.0, 5.0, allow_nan=False)
EMPTY = np.zeros(0)


def same_output(sys, u):
    """The kernel's output and its in-place form (into a vector of garbage) equal outfcn."""
    kernel = kernel_of(sys)
    got = kernel.output(0.0, EMPTY, np.asarray(u, dtype=float), kernel.params)
    want = sys.outfcn(0.0, EMPTY, np.asarray(u, dtype=float), {})
    np.testing.assert_array_equal(got, want)
    out = np.full(sys.noutputs, np.nan)
    kernel.output_into(0.0, EMPTY, np.asarray(u, dtype=float), kernel.params, out,
                       np.full(kernel.work_size, np.nan))
    np.testing.assert_array_equal(out, want)


DEADZONE = blocks.deadzone([1.0, 2.5], [0.7, 1.2], [0.2, 0.0], [-0.1, -0.4])
INVERSE = blocks.deadzone_inverse([1.0, 2.5], [0.7, 1.2], [0.2, 0.0], [-0.1, -0.4])
ADAPTIVE = blocks.adaptive_deadzone_inverse(2, m_min=0.05)


@settings(max_examples=40, deadline=None)
@given(st.lists(finite, min_size=2, max_size=2))
def test_deadzone_kernel_equals_python(u):
    same_output(DEADZONE, u)


@settings(max_examples=40, deadline=None)
@given(st.lists(finite, min_size=2, max_size=2))
def test_fixed_inverse_kernel_equals_python(u):
    same_output(INVERSE, u)


@settings(max_examples=40, deadline=None)
@given(st.lists(finite, min_size=2, max_size=2),
       st.lists(st.floats(-1.0, 3.0, allow_nan=False), min_size=8, max_size=8))
def test_adaptive_inverse_kernel_equals_python(ud, theta):
    """Slope estimates below m_min take the projection branch (aN != 0)."""
    same_output(ADAPTIVE, ud + theta)


def test_inputs_at_the_break_points():
    """Exactly at b_r, b_l and ud = 0 the branches agree with the Python functions."""
    same_output(DEADZONE, [0.2, -0.4])
    same_output(DEADZONE, [-0.1, 0.0])
    same_output(ADAPTIVE, [0.0, -0.0] + [1.0, 0.1, 1.0, -0.1] * 2)


def test_nan_stays_nan_in_the_kernel_as_in_the_python_law():
    """Regression: the compiled dead-zone once mapped a NaN input to 0 inside its band, hiding a
    diverging loop, while the Python law kept NaN. Both are now one function."""
    for sys in (DEADZONE, INVERSE):
        same_output(sys, [np.nan, 0.0])
    same_output(ADAPTIVE, [np.nan, 1.0] + [1.0, np.nan, 1.0, -0.1] * 2)
    kernel = kernel_of(DEADZONE)
    assert np.isnan(kernel.output(0.0, EMPTY, np.array([np.nan, np.nan]), kernel.params)).all()
    np.testing.assert_array_equal(
        DEADZONE.outfcn(0.0, EMPTY, np.array([np.nan, np.inf]), {}),
        blocks.DeadZone(1.0, 0.7, 0.2, -0.1)(np.array([np.nan, np.inf])))
