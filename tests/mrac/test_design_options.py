"""adaptctl.mrac.design_options: the typed gains and bounds of design_mrac, field by field."""

import dataclasses
import doctest
import math
import re

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis import interactor
from adaptctl.analysis.errors import InvalidValueError, ShapeError
from adaptctl.mrac import (
    MRACGains,
    ProjectionBounds,
    design_mrac,
    design_state_tracking,
    ldu_adaptive_controller,
    sdu_adaptive_controller,
)
from adaptctl.mrac import design_options as options_module
from adaptctl.plants import aircraft_lateral

A2 = np.array([[-1.0, 0.3], [0.2, -2.0]])
B2 = np.array([[1.0, 0.4], [0.2, 1.5]])


def small_plant(dt=None):
    P = control.ss(A2, B2, np.eye(2), np.zeros((2, 2)), states=["x1", "x2"],
                   outputs=["y1", "y2"], inputs=["u1", "u2"], name="small")
    return control.c2d(P, dt) if dt else P


#: The documented default of every field (module and class docstrings).
GAIN_DEFAULTS = {"inverse_rate": None, "theta_rate": None, "Gamma": None, "d": None, "L": None,
                 "P": None, "filter_pole": None, "inverse_cap": 0.5, "theta_cap": 0.5,
                 "step": 1.5, "m2_floor": None, "adaptation": None, "information_rate": 1 / 3,
                 "information_cap": 3e4}
BOUND_DEFAULTS = dict.fromkeys(("inverse", "theta", "d", "thetaL", "P", "d0"))
#: The range of every scalar field: ">= 0", "> 0" or the open interval (0, upper).
SCALAR_RANGES = {"inverse_rate": ">= 0", "theta_rate": ">= 0", "L": ">= 0", "P": ">= 0",
                 "information_rate": ">= 0", "filter_pole": "> 0", "m2_floor": "> 0",
                 "information_cap": "> 0", "inverse_cap": 1.0, "theta_cap": 1.0, "step": 2.0}
NOT_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])


def _same_design(a, b):
    assert a.summary() == b.summary()
    np.testing.assert_array_equal(a.controller.x0, b.controller.x0)
    la, lb = a.controller.law, b.controller.law
    np.testing.assert_array_equal(la.gT_cat, lb.gT_cat)
    np.testing.assert_array_equal(la.tbox.lower, lb.tbox.lower)
    np.testing.assert_array_equal(la.tbox.upper, lb.tbox.upper)
    assert (la.gL, la.gP, la.P_bounds) == (lb.gL, lb.gP, lb.P_bounds)


# ---- defaults ----------------------------------------------------------------------------------


def test_defaults_are_the_documented_values():
    assert dataclasses.asdict(MRACGains()) == GAIN_DEFAULTS
    assert dataclasses.asdict(ProjectionBounds()) == BOUND_DEFAULTS


@pytest.mark.parametrize("cls", [MRACGains, ProjectionBounds])
def test_every_field_is_documented_with_its_default(cls):
    """The ``name : type, default X`` line of each field in the Attributes section holds the
    field's default."""
    doc = cls.__doc__
    for f in dataclasses.fields(cls):
        m = re.search(rf"^    {f.name} : .*, default (\S+)$", doc, re.M)
        assert m, f"{cls.__name__}.{f.name} is not documented with its default"
        assert eval(m.group(1)) == f.default, (f.name, m.group(1), f.default)


@pytest.mark.parametrize("dt", [None, 0.1])
@pytest.mark.parametrize("method", ["ldu", "sdu"])
def test_design_defaults_follow_the_module_docstring(dt, method):
    des = design_mrac(small_plant(dt), method=method, nonlinearity="deadzone",
                      gains=MRACGains())
    g, a = des.gains, des.a
    weighted = bool(dt) and method == "ldu"
    assert g["inverse_rate"] == 6 * a
    assert g["theta_rate"] == pytest.approx(a / 3 if weighted else a, rel=1e-15)
    assert g["L"] == (0.6 if dt else 1.0) and np.all(g["d"] == (0.6 if dt else 1.0))
    assert g["P"] == (0.5 if dt else 1.0)
    assert g["filter_pole"] == (None if dt else 10 * a)
    assert g["adaptation"] == ("least_squares" if weighted else "gradient")
    assert g["step"] == (1.5 if weighted else None)
    assert g["m2_floor"] == (0.002 if weighted else None)
    assert g["information_rate"] == (1 / 3 if weighted else None)
    assert g["information_cap"] == (3e4 if weighted else None)
    b = des.bounds
    if dt:
        np.testing.assert_array_equal(b["d0"], 2 * np.abs(g["sdu_gammas"]))
    else:
        assert b["d0"] is None
    assert ("P" in b) == (method == "sdu")
    gradient = design_mrac(small_plant(dt), method=method, gains={"adaptation": "gradient"})
    assert gradient.gains["m2_floor"] == (0.02 if weighted else None)


# ---- ranges: each field refuses what lies outside its one range --------------------------------


def _bad_scalars(rng):
    if rng == ">= 0":
        bad = st.floats(max_value=0.0, exclude_max=True, allow_nan=False)
    elif rng == "> 0":
        bad = st.floats(max_value=0.0, allow_nan=False)
    else:
        bad = st.floats(max_value=0.0, allow_nan=False) | st.floats(min_value=rng)
    return bad | NOT_FINITE | st.text(max_size=3) | st.booleans()


def _good_scalars(rng):
    if rng == ">= 0":
        return st.floats(0.0, 1e6)
    if rng == "> 0":
        return st.floats(0.0, 1e6, exclude_min=True)
    return st.floats(0.0, rng, exclude_min=True, exclude_max=True)


@pytest.mark.parametrize("name", sorted(SCALAR_RANGES))
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_each_scalar_gain_refuses_values_outside_its_range(name, data):
    rng = SCALAR_RANGES[name]
    value = data.draw(_bad_scalars(rng), label="bad")
    with pytest.raises(InvalidValueError, match=rf"MRACGains\.{name} must"):
        MRACGains(**{name: value})
    good = data.draw(_good_scalars(rng), label="good")
    assert getattr(MRACGains(**{name: good}), name) == good


@settings(max_examples=40, deadline=None)
@given(rows=st.lists(st.floats(0.0, 10.0), min_size=1, max_size=4),
       bad=st.floats(max_value=0.0, exclude_max=True, allow_nan=False) | NOT_FINITE,
       where=st.integers(0, 3))
def test_row_gains_d_refuse_a_negative_or_non_finite_entry(rows, bad, where):
    assert MRACGains(d=rows).d == tuple(rows)
    rows[where % len(rows)] = bad
    with pytest.raises(InvalidValueError, match=r"MRACGains\.d(\[\d\])? must be finite"):
        MRACGains(d=rows)


@settings(max_examples=40, deadline=None)
@given(rows=st.lists(st.floats(1e-6, 10.0) | st.lists(st.floats(1e-6, 10.0), min_size=1,
                                                        max_size=3), min_size=1, max_size=3),
       bad=st.floats(max_value=0.0, allow_nan=False) | NOT_FINITE)
def test_explicit_Gamma_refuses_a_non_positive_entry(rows, bad):
    MRACGains(Gamma=rows)
    rows = [*rows[:-1], bad]
    with pytest.raises(InvalidValueError, match=r"MRACGains\.Gamma\[\d\] must be finite and "
                                                r"positive"):
        MRACGains(Gamma=rows)


@pytest.mark.parametrize("value", [math.nan, 1.0, "fast", None, {"a": 1}])
def test_Gamma_must_hold_one_vector_per_row(value):
    if value is None:
        assert MRACGains(Gamma=value).Gamma is None
        return
    with pytest.raises(ShapeError, match=r"MRACGains\.Gamma must hold one gain vector per row"):
        MRACGains(Gamma=value)


@settings(max_examples=20, deadline=None)
@given(value=st.text(max_size=12))
def test_adaptation_is_one_of_the_two_laws(value):
    if value in ("least_squares", "gradient"):
        assert MRACGains(adaptation=value).adaptation == value
        return
    with pytest.raises(InvalidValueError, match=r"MRACGains\.adaptation must be one of"):
        MRACGains(adaptation=value)


@pytest.mark.parametrize("name", ["inverse", "theta", "d"])
@settings(max_examples=25, deadline=None)
@given(lower=st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=4),
       gap=st.floats(1e-3, 5.0), where=st.integers(0, 3))
def test_each_box_refuses_lower_above_upper(name, lower, gap, where):
    upper = [v + gap for v in lower]
    assert getattr(ProjectionBounds(**{name: (lower, upper)}), name) == (tuple(lower),
                                                                            tuple(upper))
    k = where % len(lower)
    upper[k] = lower[k] - gap
    with pytest.raises(InvalidValueError, match=rf"ProjectionBounds\.{name}: parameter box is "
                                                r"empty"):
        ProjectionBounds(**{name: (lower, upper)})


@pytest.mark.parametrize("name", ["inverse", "theta", "d"])
@pytest.mark.parametrize("value, error", [(1.0, ShapeError), ((1.0, 2.0, 3.0), ShapeError),
                                          ((math.nan, 1.0), InvalidValueError),
                                          (("low", "high"), InvalidValueError),
                                          (([0.0, 1.0], [1.0, 2.0, 3.0]), ShapeError)])
def test_each_box_is_a_real_pair(name, value, error):
    with pytest.raises(error, match=rf"ProjectionBounds\.{name}"):
        ProjectionBounds(**{name: value})


@settings(max_examples=40, deadline=None)
@given(lo=st.floats(allow_nan=False), hi=st.floats(allow_nan=False))
def test_eigenvalue_bounds_of_P(lo, hi):
    if math.isfinite(lo) and 0 < lo <= hi:
        assert ProjectionBounds(P=(lo, hi)).P == (lo, hi)
        return
    with pytest.raises(InvalidValueError, match=r"ProjectionBounds\.P must satisfy 0 < lower "
                                                r"<= upper"):
        ProjectionBounds(P=(lo, hi))


@settings(max_examples=30, deadline=None)
@given(bad=st.floats(max_value=0.0, allow_nan=False) | NOT_FINITE)
def test_d0_and_thetaL_are_positive(bad):
    with pytest.raises(InvalidValueError, match=r"ProjectionBounds\.d0(\[1\])? must be finite "
                                                r"and positive"):
        ProjectionBounds(d0=[1.0, bad])
    with pytest.raises(InvalidValueError, match=r"ProjectionBounds\.thetaL must be finite and "
                                                r"positive"):
        ProjectionBounds(thetaL=bad)


def test_one_range_wherever_the_quantity_enters():
    """The SDU eigenvalue bounds, the discrete bounds d0_i and a rate of the state-tracking
    design are refused with the same range (one validator) as the options of design_mrac."""
    xi = interactor(aircraft_lateral())
    with pytest.raises(InvalidValueError, match="P_bounds must satisfy 0 < lower <= upper"):
        sdu_adaptive_controller(xi, 5, [1, 1], P_bounds=(0.0, 1.0))
    xid = interactor(aircraft_lateral(dt=0.5))
    with pytest.raises(InvalidValueError, match=r"d0\[1\] must be finite and positive"):
        ldu_adaptive_controller(xid, 5, [1, 1], d0=[1.0, 0.0])
    with pytest.raises(InvalidValueError, match=r"gains\['rate'\] must be finite and "
                                                r"nonnegative"):
        design_state_tracking(aircraft_lateral(outputs=("p", "r")), gains={"rate": -1.0})
    with pytest.raises(InvalidValueError, match=r"theta_rate must be finite and nonnegative"):
        MRACGains(theta_rate=-1.0)


# ---- the mapping form ---------------------------------------------------------------------------


@pytest.mark.parametrize("cls, argument", [(MRACGains, "gains"), (ProjectionBounds, "bounds")])
def test_unknown_keys_are_named_with_the_valid_ones(cls, argument):
    names = [f.name for f in dataclasses.fields(cls)]
    with pytest.raises(InvalidValueError) as info:
        cls.from_mapping({"speed": 1.0, names[0]: None})
    message = str(info.value)
    assert message.startswith(f"unknown {argument} keys ['speed']; known: ")
    assert all(repr(n) in message for n in names)
    with pytest.raises(InvalidValueError, match=rf"unknown {argument} keys \[1\]"):
        cls.from_mapping({1: 2.0})
    with pytest.raises(InvalidValueError, match=rf"unknown {argument} keys \['zz'\]"):
        design_mrac(small_plant(), **{argument: {"zz": 1.0}})
    with pytest.raises(InvalidValueError, match=rf"{argument} must be {cls.__name__} or a "
                                                r"mapping"):
        design_mrac(small_plant(), **{argument: [("zz", 1.0)]})


def test_mapping_and_dataclass_forms_are_the_same_options():
    mapping = {"theta_rate": 0.2, "d": [0.5, 0.7], "Gamma": [1e-3, [2e-3, 1e-3]]}
    assert MRACGains.from_mapping(mapping) == MRACGains(**mapping)
    assert MRACGains.coerce(None) == MRACGains() == MRACGains.from_mapping({})
    g = MRACGains(step=1.2)
    assert MRACGains.coerce(g) is g
    assert hash(MRACGains(d=[1, 2])) == hash(MRACGains(d=(1.0, 2.0)))


CASES = [
    (lambda: aircraft_lateral(outputs=("phi", "psi")), dict(
        method="ldu", nonlinearity="deadzone", output_order="auto", signal_scale=0.08),
     {"inverse_rate": 2.0, "theta_rate": 0.3, "d": [0.5, 0.7], "L": 0.4, "filter_pole": 7.0},
     {"inverse": ([0.5, 0.0, 0.5, -1.0], [2.0, 1.0, 2.0, 0.0])}),
    (lambda: small_plant(0.1), dict(method="ldu", nonlinearity="hysteresis"),
     {"adaptation": "gradient", "step": 1.2, "m2_floor": 0.03}, {"d0": [2.0, 2.0]}),
    (lambda: small_plant(0.1), dict(method="ldu", nonlinearity="deadzone"),
     {"information_rate": 0.5, "information_cap": 1e3}, {"d0": 2.0}),
    (lambda: small_plant(), dict(method="sdu", nonlinearity="backlash"),
     {"P": 0.3, "Gamma": [1e-3, 2e-3]}, {"P": (0.01, 100.0)}),
    (lambda: small_plant(0.1), dict(method="sdu", nonlinearity="deadzone"),
     {"inverse_cap": 0.3, "theta_cap": 0.2}, {"theta": (-1e3, 1e3), "d": (-1e3, 1e3)}),
]


@pytest.mark.parametrize("case", range(len(CASES)))
def test_mapping_and_dataclass_forms_give_identical_designs(case):
    plant, kw, gains, bounds = CASES[case]
    by_mapping = design_mrac(plant(), gains=gains, bounds=bounds, **kw)
    typed = design_mrac(plant(), gains=MRACGains(**gains), bounds=ProjectionBounds(**bounds),
                        **kw)
    _same_design(by_mapping, typed)
    default = design_mrac(plant(), **kw)
    assert default.summary() != typed.summary()        # the options did change the design


def test_explicit_options_equal_to_the_defaults_change_nothing():
    plant = small_plant(0.1)
    des = design_mrac(plant, nonlinearity="deadzone")
    same = design_mrac(plant, nonlinearity="deadzone", gains=MRACGains(
        inverse_rate=des.gains["inverse_rate"], theta_rate=des.gains["theta_rate"],
        d=tuple(des.gains["d"]), L=des.gains["L"], step=1.5, m2_floor=0.002,
        adaptation="least_squares"), bounds=ProjectionBounds(d0=tuple(des.bounds["d0"])))
    _same_design(des, same)


def test_thetaL_is_accepted_but_not_used():
    """The LDU laws do not project theta_L (documented on ProjectionBounds.thetaL)."""
    plant = small_plant()
    _same_design(design_mrac(plant), design_mrac(plant, bounds={"thetaL": 1.0}))


def test_sizes_are_checked_against_the_design():
    P = small_plant()
    with pytest.raises(ShapeError, match=r"MRACGains\.Gamma must hold one gain vector per row "
                                         r"\(2\), got 3"):
        design_mrac(P, gains={"Gamma": [1.0, 1.0, 1.0]})
    with pytest.raises(ShapeError, match=r"MRACGains\.Gamma\[0\] must be a number or have "
                                         r"shape"):
        design_mrac(P, gains={"Gamma": [[1.0, 1.0], 1.0]})
    with pytest.raises(ShapeError, match=r"MRACGains\.d must be a number or have shape \(2,\)"):
        design_mrac(P, gains={"d": [1.0, 1.0, 1.0]})
    with pytest.raises(ShapeError, match=r"ProjectionBounds\.d0 must be a number or have shape"):
        design_mrac(small_plant(0.1), bounds={"d0": [1.0, 1.0, 1.0]})
    with pytest.raises(ShapeError, match=r"ProjectionBounds\.inverse must be a number or have "
                                         r"shape \(2, 4\)"):
        design_mrac(P, nonlinearity="deadzone", bounds={"inverse": ([0, 0, 0], [1, 1, 1])})
    with pytest.raises(InvalidValueError, match=r"adaptation = 'least_squares' needs the "
                                                r"discrete-time LDU design"):
        design_mrac(P, gains={"adaptation": "least_squares"})


# ---- frozen, and the docstring examples ---------------------------------------------------------


def test_options_are_frozen_and_revalidated_on_replace():
    g, b = MRACGains(), ProjectionBounds()
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.step = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        b.d0 = 2.0
    assert dataclasses.replace(g, step=1.0).step == 1.0
    with pytest.raises(InvalidValueError, match=r"MRACGains\.step must be in \(0, 2\)"):
        dataclasses.replace(g, step=2.0)
    assert {MRACGains(): 1}[MRACGains()] == 1           # hashable, equal by value


def test_docstring_examples_run():
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    tests = finder.find(options_module, options_module.__name__)
    for test in tests:
        runner.run(test)
    assert runner.failures == 0
    assert {t.name.rsplit(".", 1)[-1] for t in tests if t.examples} >= {
        "design_options", "MRACGains", "ProjectionBounds"}
