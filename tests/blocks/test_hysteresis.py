"""Piecewise-linear hysteresis model, fixed and adaptive inverse: identities and systems."""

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
from adaptctl.blocks.hysteresis import (
    hysteresis_inverse_regressor,
    hysteresis_params,
    hysteresis_response,
    validate_hysteresis,
)

N = 30
signal = arrays(float, N, elements=st.floats(-10.0, 10.0))
estimates = arrays(float, (N, 4), elements=st.floats(-3.0, 5.0))


@st.composite
def hystereses(draw):
    m = draw(st.floats(0.2, 5.0))
    c = draw(st.floats(-1.0, 1.0))
    return blocks.Hysteresis(m, m * draw(st.floats(0.05, 0.9)), c + draw(st.floats(0.01, 2.0)),
                             c - draw(st.floats(0.01, 2.0)))


def run_discrete(h, ud, theta, q0, q_hat0, m_min=1e-3):
    q, q_hat = q0, q_hat0
    rows = []
    for k in range(len(ud)):
        v, omega, a, q_hat = h.inverse_step(ud[k], q_hat, theta[k], m_min)
        omega_s, a_s = h.model_regressor(v, q)
        u = h.step(v, q)
        q = h.memory(v, q)
        rows.append((float(v), omega, float(a), omega_s, float(a_s), float(u)))
    return rows


@settings(max_examples=60, deadline=None)
@given(hystereses(), signal, signal)
def test_model_parametrization_is_exact(h, v, q):
    omega_s, a_s = h.model_regressor(v, q)
    np.testing.assert_allclose(h.step(v, q), omega_s @ h.theta + a_s, rtol=1e-12, atol=1e-11)
    # the output always lies between the two outer lines
    u = h.step(v, q)
    assert np.all(u >= h.m * (v - h.cr) - 1e-12) and np.all(u <= h.m * (v - h.cl) + 1e-12)


@settings(max_examples=60, deadline=None)
@given(hystereses(), signal, estimates, st.floats(-5, 5), st.floats(-5, 5))
def test_control_error_identity_and_bound(h, ud, theta, q0, q_hat0):
    for k, (v, omega, a, omega_s, a_s, u) in enumerate(run_discrete(h, ud, theta, q0, q_hat0)):
        assert np.isfinite(v)
        assert omega @ theta[k] + a == pytest.approx(ud[k], rel=1e-9, abs=1e-9)
        d_n = (omega_s - omega) @ h.theta + a_s - a  # eq. (11)
        assert u - ud[k] == pytest.approx(-(theta[k] - h.theta) @ omega + d_n, abs=1e-8)
        t_bar = np.maximum(theta[k][[0, 3]], 1e-3)
        line = omega[1] != 0 or omega[2] != 0  # -chi_r, -chi_l
        a_proj = ((t_bar[0] - theta[k][0]) * omega[0] if line
                  else (t_bar[1] - theta[k][3]) * omega[3])
        bound = float(h.disturbance_bound(v, theta[k]))
        assert abs(d_n + a_proj) <= bound * (1 + 1e-9) + 1e-8


@settings(max_examples=60, deadline=None)
@given(hystereses(), signal, st.floats(-5, 5))
def test_exact_parameters_and_initialisation_give_zero_disturbance(h, ud, q0):
    theta = np.tile(h.theta, (N, 1))
    for k, (_, omega, a, omega_s, a_s, u) in enumerate(run_discrete(h, ud, theta, q0, q0)):
        assert u == pytest.approx(ud[k], abs=1e-8)
        assert (omega_s - omega) @ h.theta + a_s - a == pytest.approx(0.0, abs=1e-8)


def test_minor_loop_runs_along_inner_segments():
    h = blocks.Hysteresis(m=2.0, mt=0.5, cr=0.5, cl=-0.5)
    v = np.array([0.0, 2.0, 1.5, 1.0, 1.5, 2.0, 2.5])
    u = h.response(v, q0=0.0)
    np.testing.assert_allclose(u[1], 2.0 * (2.0 - 0.5))  # pushed on the lower line
    np.testing.assert_allclose(np.diff(u[1:6]), 0.5 * np.diff(v[1:6]))  # slope mt inside
    np.testing.assert_allclose(u[6], 2.0 * (2.5 - 0.5))  # back on the lower line


def test_projection_floor_is_used_and_never_raises():
    for mt_hat in (0.0, -1.0, 1e-3):
        theta = [0.0, 0.5, -0.5, mt_hat]
        v, omega, a, q = hysteresis_inverse_regressor([1e-4, -1.0], [0.0, 0.0], theta, 1e-3)
        assert np.all(np.isfinite(v)) and np.all(np.isfinite(q))
        np.testing.assert_allclose(omega @ theta + a, [1e-4, -1.0], atol=1e-9)
    inv = blocks.adaptive_hysteresis_inverse(1, m_min=0.1)
    out = inv.output(0, [0.0, 0.5], [0.01, 1.0, 0.5, -0.5, 0.0])  # mt_hat = 0 -> floor 0.1
    np.testing.assert_allclose(out[0], 0.1)


PARAMS = dict(m=[1.0, 2.0], mt=[0.3, 0.5], cr=[0.2, 0.5], cl=[-0.3, -0.1])


@pytest.mark.parametrize("dt", [0, 0.02])
def test_series_inverse_model_is_identity(dt):
    q0 = [0.1, -0.2]
    inv = blocks.hysteresis_inverse(**PARAMS, q0=q0, dt=dt, tau=0.05)
    model = blocks.hysteresis(**PARAMS, q0=q0, dt=dt, tau=0.05)
    ser = control.series(inv, model)
    t = np.arange(0, 4, 0.02)
    ud = np.vstack([np.sin(2 * t) + 0.3 * np.sin(7 * t), 0.2 - 0.5 * np.sin(1.3 * t)])
    X0 = np.concatenate([sys.x0 for sys in ser.syslist])
    resp = control.input_output_response(ser, t, ud, X0=X0,
                                         solve_ivp_kwargs=dict(rtol=1e-7, atol=1e-9))
    np.testing.assert_allclose(resp.outputs, ud, atol=1e-6)
    plain = control.input_output_response(model, t, ud, X0=q0)
    assert np.max(np.abs(plain.outputs - ud)) > 0.2


@pytest.mark.parametrize("dt", [0, 0.05])
def test_adaptive_inverse_with_exact_estimates_is_identity(dt):
    theta = np.concatenate([blocks.Hysteresis(*p).theta for p in zip(*PARAMS.values(),
                                                                       strict=True)])
    # the model's memories q = [0, 0.1] as anchors on the lower lines: v_r = (q + m cr)/(m - mt)
    inv = blocks.adaptive_hysteresis_inverse(2, anchor0=[0.2 / 0.7, 1.1 / 1.5], side0=1.0,
                                             dt=dt, tau=0.05, name="inv")
    model = blocks.hysteresis(**PARAMS, q0=[0.0, 0.1], dt=dt, tau=0.05, name="hy")
    names = blocks.adaptive_signal_names(2, 4)
    loop = control.interconnect(
        [inv, model], inplist=names["ud"] + names["thetaN"],
        outlist=["hy.u[0]", "hy.u[1]"] + ["inv." + s for s in names["omegaN"] + names["aN"]],
    )
    t = np.arange(0, 4, 0.05)
    ud = np.vstack([np.sin(t), np.cos(1.7 * t)])
    resp = control.input_output_response(loop, t, np.vstack([ud, np.tile(theta, (t.size, 1)).T]),
                                         X0=np.concatenate([s.x0 for s in loop.syslist]),
                                         solve_ivp_kwargs=dict(rtol=1e-7, atol=1e-9))
    np.testing.assert_allclose(resp.outputs[:2], ud, atol=1e-6)
    omega = resp.outputs[2:10].reshape(2, 4, -1)
    recon = np.einsum("ij,ijt->it", theta.reshape(2, 4), omega) + resp.outputs[10:]
    np.testing.assert_allclose(recon, ud, atol=1e-9)


def test_continuous_hysteresis_converges_to_exact_operator():
    h = blocks.Hysteresis(1.5, 0.4, 0.4, -0.4)
    t = np.linspace(0, 4 * np.pi, 801)
    v = 2.0 * np.sin(t) + 0.5 * np.sin(3 * t)  # with minor loops
    exact = hysteresis_response(v, 0.0, h.m, h.mt, h.cr, h.cl)
    errors = []
    for tau in (0.1, 0.03, 0.01):
        sys = blocks.hysteresis(h.m, h.mt, h.cr, h.cl, tau=tau)
        resp = control.input_output_response(sys, t, v, X0=0.0,
                                             solve_ivp_kwargs=dict(rtol=1e-8, atol=1e-10))
        errors.append(float(np.max(np.abs(resp.outputs - exact))))
    assert errors[0] > 2 * errors[1] > 4 * errors[2]
    assert errors[2] < 2e-3


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(m=0.0, mt=0.1, cr=0.1, cl=-0.1), "m"),
        (dict(m=1.0, mt=0.0, cr=0.1, cl=-0.1), "mt"),
        (dict(m=1.0, mt=1.5, cr=0.1, cl=-0.1), "mt"),
        (dict(m=1.0, mt=0.5, cr=-0.1, cl=-0.1), "cr"),
    ],
)
def test_bad_parameters_raise_naming_parameter(kwargs, name):
    for factory in (blocks.Hysteresis, blocks.hysteresis, blocks.hysteresis_inverse):
        with pytest.raises(ValueError, match=rf"\b{name}\b"):
            factory(**kwargs)


def test_bad_lengths_raise():
    with pytest.raises(ValueError, match="parameter cr has 3 entries but m has 2"):
        blocks.hysteresis([1.0, 1.0], 0.5, [0.1, 0.1, 0.1], -0.1)
    with pytest.raises(ValueError, match="parameter q0 has 2 entries"):
        blocks.hysteresis_inverse(1.0, 0.5, 0.1, -0.1, q0=[0.0, 1.0])
    with pytest.raises(ValueError, match="2 channels"):
        validate_hysteresis(1.0, 0.5, [0.1, 0.2, 0.3], -0.1, channels=2)


def test_identity_along_continuous_trajectory_with_wrong_estimates():
    h = blocks.Hysteresis(1.5, 0.4, 0.3, -0.2)
    theta = np.array([1.2, 0.5, -0.1, 0.6])
    inv = blocks.adaptive_hysteresis_inverse(1, dt=0, tau=0.02, name="inv")
    model = blocks.hysteresis(**h.params, tau=0.02, name="hy")
    loop = control.interconnect(
        [inv, model], inplist=["ud[0]"] + [f"thetaN[{j}]" for j in range(4)],
        outlist=["hy.u[0]", "inv.v[0]"] + [f"inv.omegaN[{j}]" for j in range(4)] + ["inv.aN[0]"],
    )
    t = np.linspace(0, 8, 801)
    ud = np.sin(t) + 0.3 * np.sin(4 * t)
    resp = control.input_output_response(loop, t, np.vstack([ud, np.tile(theta, (t.size, 1)).T]),
                                         X0=np.concatenate([s.x0 for s in loop.syslist]),
                                         return_x=True)
    u, v, omega, a = resp.outputs[0], resp.outputs[1], resp.outputs[2:6].T, resp.outputs[6]
    q_model = resp.states[loop.state_labels.index("hy_q[0]")]
    side = resp.states[loop.state_labels.index("inv_lambda[0]")]
    omega_s, a_s = h.anchored_model_regressor(v, q_model, side)
    np.testing.assert_allclose(omega @ theta + a, ud, atol=1e-12)
    d_n = (omega_s - omega) @ h.theta + a_s - a
    np.testing.assert_allclose(u - ud, -omega @ (theta - h.theta) + d_n, atol=1e-10)
    assert np.all(np.abs(d_n) <= h.anchored_disturbance_bound(theta) + 1e-9)
    assert np.max(np.abs(u - ud)) > 0.05


def test_hysteresis_params_are_the_kernel_parameters():
    for dt in (0, 0.02):
        sys = blocks.hysteresis(**PARAMS, dt=dt, tau=0.05)
        np.testing.assert_array_equal(kernel_of(sys).params,
                                      hysteresis_params(**PARAMS, dt=dt, tau=0.05))
    with pytest.raises(ValueError, match=r"\bmt\b"):
        hysteresis_params(1.0, 1.5, 0.1, -0.1)


def test_batch_of_hystereses_from_hysteresis_params_equals_one_by_one():
    t = np.linspace(0.0, 3.0, 31)
    r = np.vstack([np.sin(2.0 * t)])

    def loop(gap):
        plant = control.ss(-1.0, 1.0, 1.0, 0.0, inputs="u[0]", outputs="y", name="plant")
        return control.interconnect(
            [plant, blocks.hysteresis(1.5, 0.4, gap, -gap, name="hy"),
             control.summing_junction(["r", "-y"], "v[0]")], inplist="r", outlist="y")

    gaps = [0.05, 0.3]
    opts = rk4_options(0.01)
    batch = simulate_batch(compile_system(loop(0.1), engine="numba"), t, r, None,
                           [{"hy": hysteresis_params(1.5, 0.4, g, -g)} for g in gaps],
                           solve_ivp_kwargs=opts)
    for g, resp in zip(gaps, batch, strict=True):
        one = simulate(loop(g), t, r, None, engine="numba", solve_ivp_kwargs=opts)
        np.testing.assert_array_equal(resp.outputs, one.outputs)
    assert not np.array_equal(batch[0].outputs, batch[1].outputs)
