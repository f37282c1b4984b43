"""Closed-loop helper, basic designs (a), (c) and the fixed-step integrator."""

import control
import numpy as np
import pytest

from adaptctl.analysis import interactor, simulate
from adaptctl.analysis.errors import InvalidValueError, SimulationDivergedError
from adaptctl.blocks import adaptive_deadzone_inverse, deadzone
from adaptctl.mrac import (
    closed_loop,
    known_plant_inverse_controller,
    nominal_controller,
    output_tracking_gains,
    simulate_loop,
)
from adaptctl.plants import aircraft_lateral


@pytest.fixture(scope="module")
def plant():
    P = aircraft_lateral(outputs=("psi", "phi"))
    xi = interactor(P, a=0.5)
    K1, K2 = output_tracking_gains(P, xi)
    return P, xi, K1, K2


def test_basic_design_a_matches_reference_model(plant):
    """(A, B, C) known, no nonlinearity: y = W_m r exactly (eq. (57))."""
    P, xi, K1, K2 = plant
    loop = closed_loop(P, nominal_controller(K1, K2), xi.reference_model())
    T = np.linspace(0, 20, 201)
    r = 0.02 * np.vstack([np.sin(0.5 * T), np.cos(0.3 * T) - 1])
    resp = simulate_loop(loop, T, r, rtol=1e-10, atol=1e-12)
    e = resp.outputs[[loop.output_labels.index(f"e[{i}]") for i in range(2)]]
    ym = resp.outputs[[loop.output_labels.index(f"y_m[{i}]") for i in range(2)]]
    assert np.abs(ym).max() > 0.01 and np.abs(e).max() < 1e-8


def test_basic_design_c_error_model_and_learning(plant):
    """Known plant, adaptive inverse: frozen at the truth eps = e = 0; adapting, e shrinks."""
    P, xi, K1, K2 = plant
    dz = dict(mr=[1.1, 0.9], ml=[0.95, 1.05], br=[0.03, 0.04], bl=[-0.02, -0.05])
    th = np.array([[dz["mr"][i], dz["mr"][i] * dz["br"][i], dz["ml"][i],
                    dz["ml"][i] * dz["bl"][i]] for i in range(2)])
    T = np.arange(0, 60.0 + 1e-9, 0.05)
    r = 0.25 * 0.08 * np.vstack([np.sin(0.4 * T), np.sin(0.3 * T + 1)])
    out = {}
    for name, gamma, th0 in (("frozen", 0.0, th), ("adapt", 300.0, [1.0, 0.0, 1.0, 0.0])):
        ctrl = known_plant_inverse_controller(xi, K1, K2, gamma=gamma, theta_n0=th0,
                                              common_filter=[1, 10, 25])
        loop = closed_loop(P, ctrl, xi.reference_model(), nonlinearity=deadzone(**dz),
                           inverse=adaptive_deadzone_inverse(2))
        resp = simulate_loop(loop, T, r, step=0.02)
        lab = loop.output_labels
        out[name] = (resp.outputs[[lab.index("e[0]"), lab.index("e[1]")]],
                     resp.outputs[[lab.index("eps[0]"), lab.index("eps[1]")]])
    e, eps = out["frozen"]
    assert np.abs(e).max() < 1e-10 and np.abs(eps).max() < 1e-10
    e, _ = out["adapt"]
    n = T.size // 5
    assert np.sqrt(np.mean(e[:, -n:] ** 2)) < 0.2 * np.sqrt(np.mean(e[:, :n] ** 2))


def test_loop_signals_and_composition(plant):
    """Named signals; a user block (input disturbance source) is attached with interconnect."""
    P, xi, K1, K2 = plant
    loop = closed_loop(P, nominal_controller(K1, K2), xi.reference_model(),
                       nonlinearity=deadzone([1.0] * 2, [1.0] * 2, [0.02] * 2, [-0.02] * 2))
    for name in ("y[0]", "y_m[1]", "e[0]", "v[1]", "u[0]", "ud[1]"):
        assert name in loop.output_labels
    assert loop.input_labels == ["r[0]", "r[1]", "w[0]", "w[1]"]
    gust = control.ss([[-1.0]], [[1.0]], [[0.01], [0.0]], [[0.0], [0.0]], inputs="g",
                      outputs=["w[0]", "w[1]"], name="gust")
    full = control.interconnect([loop, gust], inplist=["r[0]", "r[1]", "g"],
                                outlist=["e[0]", "e[1]"], check_unused=False)
    T = np.linspace(0, 5, 51)
    resp = control.input_output_response(full, T, np.vstack([np.zeros((2, 51)), np.ones(51)]))
    assert np.abs(resp.outputs).max() > 1e-6           # the gust moves the aircraft


def test_engines_agree(plant):
    P, xi, K1, K2 = plant
    ctrl = known_plant_inverse_controller(xi, K1, K2, gamma=300.0, common_filter=[1, 10, 25])
    loop = closed_loop(P, ctrl, xi.reference_model(),
                       nonlinearity=deadzone([1.0] * 2, [1.0] * 2, [0.05] * 2, [-0.05] * 2),
                       inverse=adaptive_deadzone_inverse(2))
    T = np.arange(0, 5.0 + 1e-9, 0.05)
    r = 0.02 * np.vstack([np.sin(0.4 * T), np.sin(0.3 * T + 1)])
    u = np.vstack([r, np.zeros_like(r)])
    a = simulate_loop(loop, T, r, step=0.02)
    b = simulate(loop, T, u, step=0.02, engine="python-control")
    np.testing.assert_allclose(a.outputs, b.outputs, atol=1e-12)
    with pytest.raises(ValueError, match="engine"):
        simulate(loop, T, u, engine="magic")


def test_simulate_loop_stacks_r_and_w_for_analysis_simulate(plant):
    P, xi, K1, K2 = plant
    ctrl = known_plant_inverse_controller(xi, K1, K2, gamma=300.0, common_filter=[1, 10, 25])
    loop = closed_loop(P, ctrl, xi.reference_model(),
                       nonlinearity=deadzone([1.0] * 2, [1.0] * 2, [0.05] * 2, [-0.05] * 2),
                       inverse=adaptive_deadzone_inverse(2))
    T = np.arange(0, 2.0 + 1e-9, 0.05)
    r = 0.02 * np.vstack([np.sin(0.4 * T), np.sin(0.3 * T + 1)])
    w = 0.01 * np.vstack([np.ones_like(T), -np.ones_like(T)])
    got = simulate_loop(loop, T, r, w, step=0.02)
    np.testing.assert_array_equal(got.states, simulate(loop, T, np.vstack([r, w]),
                                                       step=0.02).states)
    got = simulate_loop(loop, T, r, rtol=1e-9, atol=1e-11)
    ref = simulate(loop, T, np.vstack([r, 0 * r]), rtol=1e-9, atol=1e-11)
    np.testing.assert_array_equal(got.states, ref.states)


def test_simulate_loop_forwards_the_budget_and_the_divergence_bound():
    # x' = x + u from x(0) = 1 with u = 0 is e^t: it leaves |x| <= 10 at t = ln 10
    unstable = control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]], states="q", name="unstable")
    T = np.linspace(0.0, 5.0, 51)
    r, w = np.zeros((1, 51)), np.zeros((0, 51))
    with pytest.raises(SimulationDivergedError, match="state q left the divergence bound") as e:
        simulate_loop(unstable, T, r, w, X0=[1.0], divergence_bound=10.0)
    assert e.value.time == pytest.approx(np.log(10.0), abs=1e-3) and e.value.signal == "q"
    with pytest.raises(SimulationDivergedError, match="budget|max_steps|steps"):
        simulate_loop(unstable, T, r, w, X0=[1.0], step=0.01, max_steps=10)
    with pytest.raises(InvalidValueError, match="timeout.*-1"):
        simulate_loop(unstable, T, r, w, X0=[1.0], timeout=-1.0)
    # without a bound the same run reaches t = 5 with x = e^5
    resp = simulate_loop(unstable, T, r, w, X0=[1.0], rtol=1e-10, atol=1e-12)
    assert resp.outputs[-1] == pytest.approx(np.exp(5.0), rel=1e-6)


def test_closed_loop_bad_inputs(plant):
    P, xi, K1, K2 = plant
    Pd = aircraft_lateral(outputs=("psi", "phi"), dt=0.5)
    ctrl = nominal_controller(K1, K2)
    with pytest.raises(ValueError, match=rf"{Pd.name} has dt=0.5, {ctrl.name} has dt=0"):
        closed_loop(Pd, ctrl, xi.reference_model())
    with pytest.raises(ValueError, match="square"):
        closed_loop(aircraft_lateral(outputs=("psi",)), nominal_controller(K1, K2),
                    xi.reference_model())
    bad = control.ss([], [], [], np.ones((2, 1)), inputs=["zz[0]"], outputs=["ud[0]", "ud[1]"])
    with pytest.raises(ValueError, match=r"zz\[0\]"):
        closed_loop(P, bad, xi.reference_model())


def test_non_minimum_phase_plant_refused(plant):
    from adaptctl.mrac import ldu_adaptive_controller

    P, xi, K1, K2 = plant
    Pnmp = aircraft_lateral(outputs=("p", "r"))
    xin = interactor(Pnmp)
    ctrl = ldu_adaptive_controller(xin, 5, [1, 1], inverse=False)
    with pytest.raises(ValueError, match="not minimum phase"):
        closed_loop(Pnmp, ctrl, xin.reference_model())
    loop = closed_loop(Pnmp, ctrl, xin.reference_model(), allow_nonminimum_phase=True)
    assert loop.noutputs > 0
