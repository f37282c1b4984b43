"""Signal names and time bases: analysis.signals against python-control's own helpers."""

import math

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from adaptctl.analysis.signals import common_timebase, is_discrete, sampling_time, vector_names

PERIODS = st.floats(min_value=1e-6, max_value=1e6, allow_nan=False, allow_infinity=False)
TIMEBASES = st.one_of(st.just(0), st.just(True), st.none(), PERIODS)


@given(st.from_regex(r"[a-z_]{1,6}", fullmatch=True), st.integers(0, 12))
def test_vector_names_are_python_controls(prefix, count):
    names = vector_names(prefix, count)
    assert names == [f"{prefix}[{i}]" for i in range(count)]
    if count > 1:           # python-control's own names of a vector signal
        sys = control.summing_junction(inputs=["a"], output=prefix, dimension=count)
        assert sys.output_labels == names


@given(PERIODS)
def test_sampling_time_round_trips_periods(dt):
    assert sampling_time(dt) == dt
    assert sampling_time(sampling_time(dt)) == dt
    assert is_discrete(dt)


@pytest.mark.parametrize("dt, expected", [(None, 0), (False, 0), (0, 0), (0.0, 0), (True, True),
                                          (np.float64(0.25), 0.25), ("0.5", 0.5)])
def test_sampling_time_of_the_special_values(dt, expected):
    assert sampling_time(dt) == expected
    assert is_discrete(dt) == bool(expected)


@given(st.one_of(st.floats(max_value=-1e-300, allow_nan=False),
                 st.sampled_from([math.nan, math.inf, -math.inf, "fast", [0.1]])))
def test_sampling_time_rejects_negative_and_non_finite_values(dt):
    with pytest.raises(ValueError, match="sampling time dt must be") as info:
        sampling_time(dt)
    assert repr(dt) in str(info.value)


def test_is_discrete_of_systems_is_strict():
    assert is_discrete(control.ss(0.5, 1, 1, 0, dt=0.1))
    assert is_discrete(control.ss(0.5, 1, 1, 0, dt=True))
    assert not is_discrete(control.ss(-1, 1, 1, 0))
    assert not is_discrete(control.ss(-1, 1, 1, 0, dt=None))


@given(TIMEBASES, TIMEBASES)
def test_common_timebase_agrees_with_python_control(a, b):
    sa = control.ss(-1, 1, 1, 0, dt=a, name="first")
    sb = control.ss(-1, 1, 1, 0, dt=b, name="second")
    try:
        expected = control.common_timebase(sa.dt, sb.dt)
    except ValueError:
        with pytest.raises(ValueError, match=r"time bases differ: first has dt=.*, second has dt="):
            common_timebase(sa, sb)
        with pytest.raises(ValueError, match="time bases differ"):
            common_timebase(sa.dt, sb.dt)
        return
    assert common_timebase(sa, sb) == expected
    assert common_timebase(sa.dt, sb.dt) == expected


def test_common_timebase_names_both_systems_and_skips_none():
    plant = control.ss(0.5, 1, 1, 0, dt=0.1, name="plant")
    ctrl = control.ss(0.5, 1, 1, 0, dt=0.2, name="ctrl")
    with pytest.raises(ValueError, match=r"plant has dt=0.1, ctrl has dt=0.2"):
        common_timebase(plant, None, ctrl)
    assert common_timebase() is None
    assert common_timebase(None, plant, True) == 0.1
