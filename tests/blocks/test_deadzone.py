"""Dead-zone model, fixed and adaptive inverse: parametrization identities and systems."""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from adaptctl import blocks
from adaptctl.blocks.deadzone import (
    deadzone_characteristic,
    deadzone_disturbance_bound,
    deadzone_inverse_regressor,
    deadzone_model_regressor,
)

slope = st.floats(0.05, 5.0)
brk = st.floats(0.0, 2.0)
signal = arrays(float, 40, elements=st.floats(-10.0, 10.0))
estimate = st.floats(-3.0, 5.0)


@st.composite
def deadzones(draw):
    return blocks.DeadZone(draw(slope), draw(slope), draw(brk), -draw(brk))


@settings(max_examples=60, deadline=None)
@given(deadzones(), signal)
def test_model_parametrization_is_exact(dz, v):
    omega_s, a_s = dz.model_regressor(v)
    np.testing.assert_allclose(dz(v), omega_s @ dz.theta + a_s, atol=1e-12)


@settings(max_examples=80, deadline=None)
@given(deadzones(), signal, arrays(float, 4, elements=estimate), st.floats(1e-3, 0.5))
def test_control_error_identity_and_bound(dz, ud, theta, m_min):
    v, omega, a = dz.regressor(ud, theta, m_min)
    assert np.all(np.isfinite(v))
    # the inverse is parametrized exactly by its known signals (eq. (9))
    np.testing.assert_allclose(omega @ theta + a, ud, rtol=1e-9, atol=1e-9)
    u = dz(v)
    omega_s, a_s = dz.model_regressor(v)
    d_def = (omega_s - omega) @ dz.theta + a_s - a  # eq. (11)
    # u - ud = -(theta - theta*)^T omega + d_N  (eq. (10))
    np.testing.assert_allclose(u - ud, -omega @ (theta - dz.theta) + d_def, atol=1e-8)
    bound = dz.disturbance_bound(theta, m_min) + np.abs(a)
    assert np.all(np.abs(d_def) <= bound + 1e-9)
    np.testing.assert_allclose(dz.disturbance(ud, theta, m_min), d_def, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(deadzones(), signal)
def test_exact_parameters_give_zero_disturbance(dz, ud):
    d = dz.disturbance(ud, dz.theta, m_min=1e-3)
    np.testing.assert_allclose(d, 0.0, atol=1e-9)
    np.testing.assert_allclose(dz(dz.inverse(ud)), ud, rtol=1e-9, atol=1e-9)
    assert float(dz.disturbance_bound(dz.theta)) == pytest.approx(0.0, abs=1e-12)


def test_bound_for_sign_correct_estimates_is_break_point_term():
    dz = blocks.DeadZone(1.0, 2.0, 0.5, -0.25)
    rng = np.random.default_rng(0)
    ud = rng.normal(scale=3.0, size=2000)
    theta = np.array([1.7, 0.0, 0.6, 0.0])  # b_hat = 0 on both sides
    d = dz.disturbance(ud, theta)
    assert float(dz.disturbance_bound(theta)) == pytest.approx(max(1.0 * 0.5, 2.0 * 0.25))
    assert np.max(np.abs(d)) <= 0.5 + 1e-12
    assert np.max(np.abs(d)) > 0.4  # the bound is attained up to sampling


def test_projection_floor_is_used_and_never_raises():
    ud = np.array([1.0, -1.0, 0.0])
    for slope_estimate in (0.0, -2.0, 1e-3, 1e-9):
        theta = np.array([slope_estimate, 0.1, slope_estimate, -0.1])
        v, omega, a = deadzone_inverse_regressor(ud, theta, m_min=1e-3)
        np.testing.assert_allclose(v, [1.1 / 1e-3, -1.1 / 1e-3, 0.0])
        np.testing.assert_allclose(omega @ theta + a, ud, atol=1e-9)
    v, omega, a = deadzone_inverse_regressor(ud, [0.5, 0.1, 0.25, -0.1], m_min=1e-3)
    np.testing.assert_allclose(v, [2.2, -4.4, 0.0])
    np.testing.assert_array_equal(a, 0.0)
    inv = blocks.adaptive_deadzone_inverse(1, m_min=0.01)
    out = inv.output(0, [], [2.0, 0.0, 0.0, -1.0, 0.0])
    np.testing.assert_allclose(out[0], 200.0)


def test_vectorised_functions_broadcast_over_channels():
    theta = np.array([[1.0, 0.1, 1.0, -0.1], [2.0, 0.4, 3.0, -0.3]])
    ud = np.array([[0.5, -0.5], [1.0, -2.0], [0.0, 0.3]])  # time x channel
    v, omega, a = deadzone_inverse_regressor(ud, theta)
    assert v.shape == (3, 2) and omega.shape == (3, 2, 4) and a.shape == (3, 2)
    u = deadzone_characteristic(v, theta[:, 0], theta[:, 2], theta[:, 1] / theta[:, 0],
                                theta[:, 3] / theta[:, 2])
    np.testing.assert_allclose(u, ud, atol=1e-12)
    om, a_s = deadzone_model_regressor(v, [0.1, 0.2], [-0.1, -0.1])
    assert om.shape == (3, 2, 4) and np.all(a_s == 0)
    assert deadzone_disturbance_bound(theta, 1.0, 1.0, 0.1, -0.1).shape == (2,)


@pytest.mark.parametrize("dt", [0, 0.05])
def test_series_inverse_model_is_identity_multichannel(dt):
    params = dict(mr=[1.0, 2.5], ml=[0.7, 1.5], br=[0.3, 0.1], bl=[-0.2, -0.6])
    model = blocks.deadzone(**params, dt=dt)
    inv = blocks.deadzone_inverse(**params, dt=dt)
    ser = control.series(inv, model)
    t = np.arange(0, 4, 0.05)
    ud = np.vstack([np.sin(2 * t), 0.5 * np.cos(3 * t) - 0.2])
    resp = control.input_output_response(ser, t, ud)
    np.testing.assert_allclose(resp.outputs, ud, atol=1e-12)
    assert model.dt == dt and inv.dt == dt


@pytest.mark.parametrize("dt", [0, 0.1])
def test_adaptive_inverse_in_interconnect_reproduces_identity(dt):
    params = dict(mr=[1.0, 2.0], ml=[1.5, 0.8], br=[0.2, 0.4], bl=[-0.3, -0.1])
    theta_true = np.concatenate([blocks.DeadZone(*p).theta for p in
                                 zip(params["mr"], params["ml"], params["br"], params["bl"],
                                     strict=True)])
    inv = blocks.adaptive_deadzone_inverse(2, dt=dt, name="inv")
    model = blocks.deadzone(**params, dt=dt, name="dz")
    names = blocks.adaptive_signal_names(2, 4)
    loop = control.interconnect(
        [inv, model], inplist=names["ud"] + names["thetaN"],
        outlist=["dz.u[0]", "dz.u[1]"] + ["inv." + s for s in names["omegaN"] + names["aN"]],
        dt=dt,
    )
    t = np.arange(0, 3, 0.1)
    ud = np.vstack([np.sin(t), -np.cos(2 * t)])
    inputs = np.vstack([ud, np.tile(theta_true, (t.size, 1)).T])
    resp = control.input_output_response(loop, t, inputs)
    np.testing.assert_allclose(resp.outputs[:2], ud, atol=1e-12)
    np.testing.assert_allclose(resp.outputs[-2:], 0.0, atol=1e-15)


def test_signal_names_follow_contract():
    inv = blocks.adaptive_deadzone_inverse(2)
    assert inv.input_labels[:3] == ["ud[0]", "ud[1]", "thetaN[0]"]
    assert inv.input_labels[-1] == "thetaN[7]"
    assert inv.output_labels[:2] == ["v[0]", "v[1]"]
    assert inv.output_labels[2] == "omegaN[0]" and inv.output_labels[9] == "omegaN[7]"
    assert inv.output_labels[-2:] == ["aN[0]", "aN[1]"]
    # channel-major flattening: channel 1, parameter 0 is thetaN[4] -> omegaN[4]
    out = inv.output(0, [], [0.0, 1.0, 1, 0, 1, 0, 2.0, 0.0, 1.0, 0.0])
    np.testing.assert_allclose(out[1], 0.5)
    np.testing.assert_allclose(out[2 + 4:2 + 8], [0.5, -1.0, 0.0, -0.0])


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(mr=0.0, ml=1.0, br=0.1, bl=-0.1), "mr"),
        (dict(mr=1.0, ml=-1.0, br=0.1, bl=-0.1), "ml"),
        (dict(mr=1.0, ml=1.0, br=-0.1, bl=-0.1), "br"),
        (dict(mr=1.0, ml=1.0, br=0.1, bl=0.2), "bl"),
        (dict(mr=np.nan, ml=1.0, br=0.1, bl=-0.1), "mr"),
    ],
)
def test_bad_parameters_raise_naming_parameter(kwargs, name):
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        blocks.DeadZone(**kwargs)
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        blocks.deadzone(**kwargs)
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        blocks.deadzone_inverse(**kwargs)


def test_bad_lengths_and_options_raise():
    with pytest.raises(ValueError, match="parameter ml has 3 entries but mr has 2"):
        blocks.deadzone([1.0, 1.0], [1.0, 1.0, 1.0], 0.1, -0.1)
    with pytest.raises(ValueError, match="parameter bl has 3 entries"):
        blocks.deadzone_inverse([1.0, 1.0], 1.0, 0.1, [-0.1, -0.2, -0.3])
    with pytest.raises(ValueError, match="m_min"):
        blocks.adaptive_deadzone_inverse(1, m_min=0.0)
    with pytest.raises(ValueError, match="channels"):
        blocks.adaptive_deadzone_inverse(0)
    with pytest.raises(ValueError, match="dt"):
        blocks.deadzone(1.0, 1.0, 0.1, -0.1, dt=-1.0)


def test_channel_parameters_build_multichannel_blocks_from_models():
    dzs = [blocks.DeadZone(1.0, 2.0, 0.1, -0.2), blocks.DeadZone(0.5, 0.7, 0.0, -0.4)]
    model = blocks.deadzone(**blocks.channel_parameters(dzs))
    v = np.array([1.0, -1.0])
    np.testing.assert_allclose(model.output(0, [], v), [dzs[0](1.0), dzs[1](-1.0)])
    theta = blocks.stacked_theta(dzs)
    np.testing.assert_allclose(theta[4:], dzs[1].theta)
    with pytest.raises(ValueError, match="one kind"):
        blocks.channel_parameters([dzs[0], blocks.Backlash(1.0, 0.1, -0.1)])
    with pytest.raises(ValueError, match="at least one"):
        blocks.stacked_theta([])


def assert_bitwise_equal(actual, expected):
    """Equal as IEEE bit patterns (tells -0.0 from 0.0)."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    assert actual.shape == expected.shape
    np.testing.assert_array_equal(actual.view(np.int64), expected.view(np.int64))


channel_signal = st.one_of(st.floats(-10.0, 10.0), st.just(0.0), st.just(-0.0))


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(deadzones(), channel_signal, st.floats(-3.0, 5.0),
                          st.floats(-1.0, 1.0), st.floats(-3.0, 5.0), st.floats(-1.0, 1.0)),
                min_size=1, max_size=4))
def test_systems_evaluate_exactly_the_vectorised_model_functions(channels):
    """The blocks' per-channel evaluation equals the array functions, bit for bit."""
    dzs = [c[0] for c in channels]
    v = np.array([c[1] for c in channels])
    theta = np.array([c[2:] for c in channels])          # slopes may sit below the floor
    params = blocks.channel_parameters(dzs)
    mr, ml, br, bl = (np.array(params[k]) for k in ("mr", "ml", "br", "bl"))
    n = len(channels)
    u = blocks.deadzone(**params).output(0.0, [], v)
    assert_bitwise_equal(u, deadzone_characteristic(v, mr, ml, br, bl))
    v_fixed = blocks.deadzone_inverse(**params).output(0.0, [], v)
    theta_true = np.stack([mr, mr * br, ml, ml * bl], axis=-1)
    assert_bitwise_equal(v_fixed, deadzone_inverse_regressor(v, theta_true)[0])
    out = blocks.adaptive_deadzone_inverse(n).output(0.0, [], np.concatenate([v, theta.ravel()]))
    v_a, omega, a = deadzone_inverse_regressor(v, theta)
    assert_bitwise_equal(out, np.concatenate([v_a, omega.ravel(), a]))


def test_systems_refuse_inputs_of_the_wrong_length():
    """Every dead-zone block raises on an input vector without one entry per input signal."""
    params = dict(mr=[0.8, 1.1], ml=[1.2, 0.9], br=[0.1, 0.05], bl=[-0.1, -0.05])
    systems = [blocks.deadzone(**params), blocks.deadzone_inverse(**params),
               blocks.adaptive_deadzone_inverse(2)]
    for sys in systems:
        n = sys.ninputs
        u = np.linspace(-0.5, 0.5, n)
        assert sys.output(0.0, [], u).shape == (sys.noutputs,)
        for bad in (0, n - 1, n + 1):
            with pytest.raises(ValueError, match=rf"{sys.name}: input u must have shape "
                                                 rf"\({n},\), got \({bad},\)"):
                sys.output(0.0, [], np.full(bad, 0.5))
            with pytest.raises(ValueError, match=rf"shape \({n},\)"):
                sys.outfcn(0.0, [], np.full(bad, 0.5), {})
