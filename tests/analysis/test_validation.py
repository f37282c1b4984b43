"""checked_vector accepts exactly the finite (positive) vectors of its length."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from adaptctl.analysis.validation import checked_vector

values = st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=5)


@given(values, st.integers(0, 5), st.booleans())
def test_accepts_exactly_the_valid_vectors(xs, length, positive):
    valid = (len(xs) == length and all(np.isfinite(xs))
             and (not positive or all(x > 0 for x in xs)))
    if valid:
        out = checked_vector(xs, "v", length, positive=positive)
        assert out.dtype == float and out.tolist() == [float(x) for x in xs]
    else:
        with pytest.raises(ValueError, match=r"^v must "):
            checked_vector(xs, "v", length, positive=positive)


def test_messages_name_the_argument_and_the_value():
    with pytest.raises(ValueError, match=r"c must have length 3, got shape \(2,\)"):
        checked_vector([1.0, 2.0], "c", 3)
    with pytest.raises(ValueError, match=r"c must be finite, got \[1.0, nan\]"):
        checked_vector([1.0, np.nan], "c", 2)
    with pytest.raises(ValueError, match=r"c must be finite and positive, got \[0.0\]"):
        checked_vector([0.0], "c", 1, positive=True)
    assert checked_vector(2.0, "c", 2, broadcast=True).tolist() == [2.0, 2.0]
    with pytest.raises(ValueError, match="length 2"):
        checked_vector(2.0, "c", 2)
