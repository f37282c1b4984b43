"""Backlash model (play operator), fixed and adaptive inverse: identities and systems."""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from adaptctl import blocks
from adaptctl.analysis import compile_system, rk4_options, simulate
from adaptctl.analysis.simulation.batch import simulate_batch
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.blocks.backlash import (
    backlash_inverse_regressor,
    backlash_params,
    play,
    play_response,
)

N = 30
slope = st.floats(0.1, 5.0)
half_gap = st.floats(0.01, 2.0)
signal = arrays(float, N, elements=st.floats(-10.0, 10.0))
# desired inputs with repeated values, so that the inverse's hold branch is exercised
held_signal = arrays(float, N, elements=st.one_of(st.floats(-10.0, 10.0),
                                                  st.sampled_from([-1.0, 0.0, 1.0])))
estimates = arrays(float, (N, 3), elements=st.floats(-3.0, 5.0))


@st.composite
def backlashes(draw):
    c = draw(st.floats(-1.0, 1.0))
    return blocks.Backlash(draw(slope), c + draw(half_gap), c - draw(half_gap))


def run_discrete(bl, ud, theta, u0, w0, m_min=1e-3):
    """Inverse followed by the model, step by step; returns the per-step quantities."""
    x, w, side = u0, w0, 0.0
    rows = []
    for k in range(len(ud)):
        v, omega, a, side = bl.inverse_step(ud[k], w, theta[k], m_min, side)
        omega_s, a_s = bl.model_regressor(v, x)
        u = bl.step(v, x)
        rows.append((float(v), omega, float(a), omega_s, float(a_s), float(u)))
        x, w = u, ud[k]
    return rows


@settings(max_examples=60, deadline=None)
@given(backlashes(), signal, signal)
def test_model_parametrization_is_exact(bl, v, x):
    omega_s, a_s = bl.model_regressor(v, x)
    np.testing.assert_allclose(bl.step(v, x), omega_s @ bl.theta + a_s, rtol=1e-12, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(backlashes(), held_signal, estimates, st.floats(-5, 5), st.floats(-5, 5))
def test_control_error_identity_and_uniform_bound(bl, ud, theta, u0, w0):
    gap = bl.m * (bl.cr - bl.cl)
    for k, (v, omega, a, omega_s, a_s, u) in enumerate(run_discrete(bl, ud, theta, u0, w0)):
        assert np.isfinite(v)
        assert omega @ theta[k] + a == pytest.approx(ud[k], rel=1e-9, abs=1e-9)
        d_n = (omega_s - omega) @ bl.theta + a_s - a  # eq. (11)
        assert u - ud[k] == pytest.approx(-(theta[k] - bl.theta) @ omega + d_n, abs=1e-8)
        assert abs(d_n + a) <= gap + 1e-9


@settings(max_examples=60, deadline=None)
@given(backlashes(), held_signal, st.floats(-5, 5))
def test_exact_parameters_and_initialisation_give_zero_disturbance(bl, ud, u0):
    theta = np.tile(bl.theta, (N, 1))
    for k, (_, omega, a, omega_s, a_s, u) in enumerate(run_discrete(bl, ud, theta, u0, u0)):
        assert u == pytest.approx(ud[k], abs=1e-9)
        assert (omega_s - omega) @ bl.theta + a_s - a == pytest.approx(0.0, abs=1e-9)


def test_wrong_initialisation_gives_nonzero_but_bounded_disturbance():
    bl = blocks.Backlash(1.0, 0.5, -0.5)
    ud = np.concatenate([np.zeros(3), np.linspace(0, 2, 10)])
    rows = run_discrete(bl, ud, np.tile(bl.theta, (ud.size, 1)), u0=-0.5, w0=0.0)
    d = np.array([r[5] for r in rows]) - ud
    assert np.max(np.abs(d)) == pytest.approx(0.5)
    assert np.max(np.abs(d)) <= 1.0
    np.testing.assert_allclose(d[-3:], 0.0, atol=1e-12)  # pushed back onto the line


def test_inverse_holds_for_constant_ud_and_jumps_gap_on_reversal():
    bl = blocks.Backlash(2.0, 0.3, -0.2)
    ud = np.array([0.0, 0.0, 1.0, 1.0, 1.0, 0.8, 0.8])
    v = bl.inverse_response(ud, w0=0.0)
    np.testing.assert_allclose(v[:2], (0.0 + 0.5 * 0.6 - 0.5 * 0.4) / 2.0)  # band centre
    np.testing.assert_allclose(v[2:5], 1.0 / 2.0 + 0.3)  # right line, held
    np.testing.assert_allclose(v[5:], 0.8 / 2.0 - 0.2)  # left line after reversal
    np.testing.assert_allclose(bl.response(v, u0=0.0), ud, atol=1e-12)


def test_projection_floor_is_used_and_never_raises():
    for m_hat in (0.0, -1.0, 1e-3):
        v, omega, a, _ = backlash_inverse_regressor([1.0, -1.0], [0.0, 0.0], [m_hat, 0.2, -0.1],
                                                    m_min=1e-3)
        np.testing.assert_allclose(v, [1.2 / 1e-3, -1.1 / 1e-3])
        np.testing.assert_allclose(omega @ [m_hat, 0.2, -0.1] + a, [1.0, -1.0], atol=1e-9)
    inv = blocks.adaptive_backlash_inverse(1, m_min=0.1, dt=0.1)
    out = inv.output(0, [0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(out[0], 10.0)


def _x0(loop):
    """Initial state of an interconnection from its blocks' documented ``x0``."""
    return np.concatenate([np.asarray(sys.x0, float) for sys in loop.syslist])


PARAMS = dict(m=[1.0, 2.0], cr=[0.2, 0.5], cl=[-0.3, -0.1])


@pytest.mark.parametrize("dt", [0, 0.02])
def test_series_inverse_model_is_identity(dt):
    inv = blocks.backlash_inverse(**PARAMS, u0=0.3, dt=dt, tau=0.05, name="inv")
    model = blocks.backlash(**PARAMS, u0=0.3, dt=dt, tau=0.05, name="bl")
    ser = control.series(inv, model)
    assert inv.x0.shape == (inv.nstates,) and model.x0.tolist() == [0.3, 0.3]
    t = np.arange(0, 4, 0.02)
    ud = np.vstack([0.3 + np.sin(2 * t), 0.3 - 0.5 * np.sin(1.3 * t) + 0.2 * np.sin(5 * t)])
    resp = control.input_output_response(ser, t, ud, X0=_x0(ser),
                                         solve_ivp_kwargs=dict(rtol=1e-7, atol=1e-9))
    np.testing.assert_allclose(resp.outputs, ud, atol=1e-6)
    # the inverse really works: without it the backlash loses the signal
    plain = control.input_output_response(model, t, ud, X0=0.3)
    assert np.max(np.abs(plain.outputs - ud)) > 0.3


@pytest.mark.parametrize("dt", [0, 0.05])
def test_adaptive_inverse_with_exact_estimates_is_identity(dt):
    theta = np.concatenate([blocks.Backlash(*p).theta for p in zip(*PARAMS.values(),
                                                                     strict=True)])
    inv = blocks.adaptive_backlash_inverse(2, u0=[0.0, 1.0], dt=dt, tau=0.05, name="inv")
    model = blocks.backlash(**PARAMS, u0=[0.0, 1.0], dt=dt, tau=0.05, name="bl")
    names = blocks.adaptive_signal_names(2, 3)
    loop = control.interconnect(
        [inv, model], inplist=names["ud"] + names["thetaN"],
        outlist=["bl.u[0]", "bl.u[1]"] + ["inv." + s for s in names["omegaN"] + names["aN"]],
    )
    t = np.arange(0, 4, 0.05)
    ud = np.vstack([np.sin(t), np.cos(1.7 * t)])
    resp = control.input_output_response(loop, t, np.vstack([ud, np.tile(theta, (t.size, 1)).T]),
                                         X0=_x0(loop), solve_ivp_kwargs=dict(rtol=1e-7, atol=1e-9))
    np.testing.assert_allclose(resp.outputs[:2], ud, atol=1e-6)
    omega = resp.outputs[2:8].reshape(2, 3, -1)
    # ud = theta^T omega + a along the trajectory
    recon = np.einsum("ij,ijt->it", theta.reshape(2, 3), omega) + resp.outputs[8:]
    np.testing.assert_allclose(recon, ud, atol=1e-9)


def test_continuous_backlash_converges_to_play_operator():
    bl = blocks.Backlash(1.5, 0.4, -0.4)
    t = np.linspace(0, 4 * np.pi, 801)  # the sine's extrema lie on the grid
    v = 2.0 * np.sin(t)
    exact = play_response(v, 0.0, bl.m, bl.cr, bl.cl)
    errors = []
    for tau in (0.1, 0.03, 0.01):
        sys = blocks.backlash(bl.m, bl.cr, bl.cl, tau=tau)
        resp = control.input_output_response(sys, t, v, X0=0.0,
                                             solve_ivp_kwargs=dict(rtol=1e-8, atol=1e-10))
        errors.append(float(np.max(np.abs(resp.outputs - exact))))
    assert errors[0] > 3 * errors[1] > 9 * errors[2]
    assert errors[2] < 1e-3


def test_play_functions_broadcast_over_channels():
    v = np.array([[0.0, 0.0], [1.0, -1.0], [0.5, 0.5]])
    out = play_response(v, [0.0, 0.0], np.array([1.0, 2.0]), np.array([0.2, 0.1]),
                        np.array([-0.2, -0.1]))
    assert out.shape == (3, 2)
    np.testing.assert_allclose(out[1], play(v[1], out[0], [1.0, 2.0], [0.2, 0.1], [-0.2, -0.1]))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(m=0.0, cr=0.1, cl=-0.1), "m"),
        (dict(m=-1.0, cr=0.1, cl=-0.1), "m"),
        (dict(m=1.0, cr=0.1, cl=0.1), "cr"),
        (dict(m=1.0, cr=-0.2, cl=0.1), "cr"),
    ],
)
def test_bad_parameters_raise_naming_parameter(kwargs, name):
    for factory in (blocks.Backlash, blocks.backlash, blocks.backlash_inverse):
        with pytest.raises(ValueError, match=rf"\b{name}\b"):
            factory(**kwargs)


def test_bad_lengths_and_options_raise():
    with pytest.raises(ValueError, match="parameter cr has 3 entries but m has 2"):
        blocks.backlash([1.0, 1.0], [0.1, 0.1, 0.1], -0.1)
    with pytest.raises(ValueError, match="parameter u0 has 3 entries"):
        blocks.adaptive_backlash_inverse(2, u0=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="tau"):
        blocks.backlash(1.0, 0.1, -0.1, tau=0.0)
    with pytest.raises(ValueError, match="m_min"):
        blocks.adaptive_backlash_inverse(2, m_min=-1.0)


def test_identity_along_continuous_trajectory_with_wrong_estimates():
    bl = blocks.Backlash(1.5, 0.3, -0.2)
    theta = np.array([1.1, 0.5, -0.1])  # wrong slope and crossings
    inv = blocks.adaptive_backlash_inverse(1, dt=0, tau=0.02, name="inv")
    model = blocks.backlash(**bl.params, tau=0.02, name="bl")
    loop = control.interconnect(
        [inv, model], inplist=["ud[0]", "thetaN[0]", "thetaN[1]", "thetaN[2]"],
        outlist=["bl.u[0]", "inv.v[0]", "inv.omegaN[0]", "inv.omegaN[1]", "inv.omegaN[2]",
                 "inv.aN[0]"],
    )
    t = np.linspace(0, 8, 801)
    ud = np.sin(t) + 0.3 * np.sin(4 * t)
    resp = control.input_output_response(loop, t, np.vstack([ud, np.tile(theta, (t.size, 1)).T]),
                                         X0=[0.0, 0.0], return_x=True)
    u, v, omega, a = resp.outputs[0], resp.outputs[1], resp.outputs[2:5].T, resp.outputs[5]
    x_model = resp.states[loop.state_labels.index("bl_u_mem[0]")]
    omega_s, a_s = bl.model_regressor(v, x_model)
    np.testing.assert_allclose(omega @ theta + a, ud, atol=1e-12)
    d_n = (omega_s - omega) @ bl.theta + a_s - a
    np.testing.assert_allclose(u - ud, -omega @ (theta - bl.theta) + d_n, atol=1e-10)
    assert np.all(np.abs(d_n + a) <= bl.disturbance_bound() + 1e-12)
    assert np.max(np.abs(u - ud)) > 0.05  # the estimates really are wrong


def test_backlash_params_are_the_kernel_parameters():
    for dt in (0, 0.02):
        sys = blocks.backlash(**PARAMS, dt=dt, tau=0.05)
        np.testing.assert_array_equal(kernel_of(sys).params,
                                      backlash_params(**PARAMS, dt=dt, tau=0.05))
    with pytest.raises(ValueError, match=r"\bm\b"):
        backlash_params(0.0, 0.1, -0.1)
    with pytest.raises(ValueError, match="tau"):
        backlash_params(1.0, 0.1, -0.1, tau=0.0)


def test_batch_of_backlashes_from_backlash_params_equals_one_by_one():
    t = np.linspace(0.0, 3.0, 31)
    r = np.vstack([np.sin(2.0 * t)])

    def loop(gap):
        plant = control.ss(-1.0, 1.0, 1.0, 0.0, inputs="u[0]", outputs="y", name="plant")
        return control.interconnect(
            [plant, blocks.backlash(1.5, gap, -gap, name="bl"),
             control.summing_junction(["r", "-y"], "v[0]")], inplist="r", outlist="y")

    gaps = [0.05, 0.3]
    opts = rk4_options(0.01)
    batch = simulate_batch(compile_system(loop(0.1), engine="numba"), t, r, None,
                           [{"bl": backlash_params(1.5, g, -g)} for g in gaps],
                           solve_ivp_kwargs=opts)
    for g, resp in zip(gaps, batch, strict=True):
        one = simulate(loop(g), t, r, None, engine="numba", solve_ivp_kwargs=opts)
        np.testing.assert_array_equal(resp.outputs, one.outputs)
    assert not np.array_equal(batch[0].outputs, batch[1].outputs)
