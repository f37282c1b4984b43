"""adaptctl.blocks.registry: one typed description per nonlinearity family, looked up by name."""

import numpy as np
import pytest

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.blocks import FAMILIES, NonlinearityFamily, family
from adaptctl.blocks.family import BREAK, INNER_SLOPE, NEGATIVE, POSITIVE, SLOPE, ThetaEntry
from adaptctl.mrac import design_mrac, design_state_tracking
from adaptctl.plants import aircraft_lateral

NAMES = ("deadzone", "backlash", "hysteresis")
#: Two channels of valid parameters of each family.
PARAMS = {
    "deadzone": dict(mr=[0.8, 1.2], ml=[1.15, 0.85], br=[0.04, 0.06], bl=[-0.06, -0.035]),
    "backlash": dict(m=[0.85, 1.2], cr=[0.04, 0.05], cl=[-0.03, -0.045]),
    "hysteresis": dict(m=[0.9, 1.15], mt=[0.3, 0.25], cr=[0.05, 0.04], cl=[-0.035, -0.05]),
}


def test_the_registry_lists_exactly_the_three_families_in_order():
    assert tuple(FAMILIES) == NAMES
    assert all(isinstance(f, NonlinearityFamily) and f.name == n for n, f in FAMILIES.items())
    with pytest.raises(TypeError):
        FAMILIES["friction"] = FAMILIES["deadzone"]          # read-only


def test_an_unknown_name_is_refused_naming_it_and_the_known_ones():
    with pytest.raises(InvalidValueError, match="unknown nonlinearity 'friction'") as err:
        family("friction")
    for name in NAMES:
        assert repr(name) in str(err.value)
    assert family(FAMILIES["backlash"]) is FAMILIES["backlash"]


@pytest.mark.parametrize("name", NAMES)
def test_theta_is_the_model_classes_theta_in_the_documented_order(name):
    fam = family(name)
    params = PARAMS[name]
    theta = fam.theta(params)
    models = [fam.model(**{k: v[i] for k, v in params.items()}) for i in range(2)]
    np.testing.assert_array_equal(theta, np.vstack([m.theta for m in models]))
    assert theta.shape == (2, fam.n_theta) == (2, len(fam.theta_names))
    np.testing.assert_array_equal(fam.theta(models), theta)        # from the model objects
    assert fam.parameter_names == tuple(models[0].params)            # the factory's order
    # parameters_of inverts theta
    back = fam.parameters_of(theta)
    for key, values in params.items():
        np.testing.assert_allclose(back[key], values, rtol=1e-14)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dt", [0, 0.5])
def test_batch_params_are_the_kernel_parameters_of_the_built_system(name, dt):
    fam = family(name)
    sys = fam.system(**PARAMS[name], dt=dt)
    np.testing.assert_array_equal(fam.batch_params(PARAMS[name], dt=dt), kernel_of(sys).params)
    np.testing.assert_array_equal(fam.kernel_params(**PARAMS[name], **(
        {"dt": dt} if fam.memory else {})), kernel_of(sys).params)
    assert fam.memory == (sys.nstates > 0)


@pytest.mark.parametrize("name", NAMES)
def test_the_inverses_and_the_example_are_built_from_the_description(name):
    fam = family(name)
    params = fam.parameters_of(fam.theta(PARAMS[name]))
    inv = fam.inverse(**params, dt=0.5)
    assert inv.ninputs == inv.noutputs == 2
    adaptive = fam.adaptive_inverse(2, dt=0.5)
    assert adaptive.ninputs == 2 + 2 * fam.n_theta
    example = fam.example(0.1)
    assert tuple(example) == fam.parameter_names
    fam.system(**example)                                   # a valid actuator


@pytest.mark.parametrize("name", NAMES)
def test_nominal_theta_and_layout(name):
    fam = family(name)
    assert len(fam.nominal_theta) == len(fam.identity_theta) == fam.n_theta
    nominal = np.asarray(fam.nominal_theta)
    assert np.all(nominal[list(fam.slope_indices)] > 0)
    assert np.all(nominal[list(fam.offset_indices)] == 0)
    assert sorted(fam.slope_indices + fam.offset_indices) == list(range(fam.n_theta))
    assert fam.theta_entries[fam.outer_slope_index].role == SLOPE
    assert len(fam.activity_scales) == fam.n_theta
    assert {p.role for p in fam.parameters} <= {SLOPE, INNER_SLOPE, BREAK}
    assert {e.role for e in fam.theta_entries} <= {SLOPE, INNER_SLOPE, POSITIVE, NEGATIVE}


def test_the_layouts_as_the_designs_used_them():
    assert family("deadzone").theta_names == ("m_r", "m_r b_r", "m_l", "m_l b_l")
    assert family("deadzone").nominal_theta == (1.0, 0.0, 1.0, 0.0)
    assert family("backlash").nominal_theta == (1.0, 0.0, 0.0)
    assert family("hysteresis").nominal_theta == (1.0, 0.0, 0.0, 0.5)
    assert family("hysteresis").identity_theta == (1.0, 0.0, 0.0, 1.0)
    assert family("deadzone").slope_indices == (0, 2)
    assert family("hysteresis").slope_indices == (0, 3)
    assert family("hysteresis").activity_scales == ((0.7, True), (0.7, False), (0.7, False),
                                                    (0.07, True))


def test_bad_parameters_and_roles_are_refused_by_name():
    fam = family("deadzone")
    with pytest.raises(InvalidValueError, match=r"unknown \['m'\], missing \['mr', 'ml'\]"):
        fam.theta(dict(m=1.0, br=0.1, bl=-0.1))
    with pytest.raises(InvalidValueError, match="expected one DeadZone per channel"):
        fam.theta([family("backlash").model(1.0, 0.1, -0.1)])
    with pytest.raises(InvalidValueError, match="role must be one of"):
        ThetaEntry("m", "gain")


@pytest.mark.parametrize("name", NAMES)
def test_a_design_for_each_family_builds(name):
    nominal = aircraft_lateral(outputs=("psi", "phi"), dt=0.5)
    des = design_mrac(nominal, nonlinearity=name, signal_scale=0.08)
    assert des.inverse.name == f"adaptive_{name}_inverse"
    assert des.initial["inverse"].shape == (2, family(name).n_theta)
    lo, hi = des.bounds["inverse"]
    assert np.all(lo <= des.initial["inverse"]) and np.all(des.initial["inverse"] <= hi)
    fixed = design_mrac(nominal, nonlinearity=name, signal_scale=0.08, adaptive=False,
                        nominal_inverse=family(name).theta(PARAMS[name]))
    assert fixed.inverse.name == "nominal_inverse"
    st = design_state_tracking(aircraft_lateral(outputs=("psi", "phi")), nonlinearity=name,
                               signal_scale=0.02)
    assert st.inverse.name == f"adaptive_{name}_inverse"
