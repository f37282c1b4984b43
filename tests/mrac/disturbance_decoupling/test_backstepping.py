"""Symbolic ADD backstepping designer (Abareghi (2015), Ch. 3): dissipation, L2 gain, errors."""

import dataclasses

import control
import numpy as np
import pytest
import sympy as sp

from adaptctl.analysis import l2_gain
from adaptctl.analysis.simulation import AdaptiveIOSystem, JointIOSystem, simulate
from adaptctl.mrac.disturbance_decoupling import LowerTriangularSystem, design_add_backstepping

x, x1, x2, x3, x4 = sp.symbols("x x1 x2 x3 x4")
th, th1, th2 = sp.symbols("theta theta1 theta2")
w, w1, w2 = sp.symbols("w w1 w2")


def scalar():
    sys = LowerTriangularSystem([[x]], [[[x**2]]], [[[1 + sp.sin(x) / 2]]], [th], [w])
    return sys, {"gamma": 0.3, "c": 1.0, "adaptation_gain": 2.0}, np.array([0.8])


def strict_feedback():
    sys = LowerTriangularSystem(
        [[x1, x2]],
        [[[sp.sin(x1), 0], [x1**2, x1 * x2]]],
        [[[sp.Rational(1, 2)], [x1]]],
        [th1, th2], [w],
    )
    opts = {"gamma": 0.4, "c": [[1.0, 2.0]], "adaptation_gain": [1.0, 0.5]}
    return sys, opts, np.array([0.5, -1.0])


def three_step():
    """Three integrators: the tuning-function corrections of steps 2 and 3 are all active."""
    sys = LowerTriangularSystem(
        [[x1, x2, x3]],
        [[[x1**2, 0], [0, x1 * x2], [x3, sp.sin(x1)]]],
        [[[sp.Rational(1, 2)], [x1], [1]]],
        [th1, th2], [w],
    )
    return sys, {"gamma": 0.5, "c": 1.0, "adaptation_gain": [1.0, 0.5]}, np.array([0.5, -0.4])


def mimo():
    sys = LowerTriangularSystem(
        [[x1, x2], [x3, x4]],
        [[[x1, 0], [0, x1 * x3]], [[0, sp.sin(x1)], [x2 * x3, 0]]],
        [[[sp.Rational(1, 2), 0], [0, x2]], [[0, sp.Rational(3, 10)], [x4 / 5, 0]]],
        [th1, th2], [w1, w2],
    )
    opts = {"gamma": 0.5, "c": [[1.0, 1.5], [1.0, 1.5]], "adaptation_gain": 1.0,
            "gamma_split": [1.0, 1.0, 2.0, 2.0]}
    return sys, opts, np.array([-0.7, 1.2])


SYSTEMS = {"scalar": scalar, "strict_feedback": strict_feedback, "three_step": three_step,
           "mimo": mimo}


def _disturbance(T, q, seed):
    rng = np.random.default_rng(seed)
    amp = rng.uniform(0.2, 1.0, (q, 3))
    om = rng.uniform(0.5, 4.0, (q, 3))
    ph = rng.uniform(0, 2 * np.pi, (q, 3))
    return np.array([sum(amp[k, m] * np.sin(om[k, m] * T + ph[k, m]) for m in range(3))
                     for k in range(q)])


def _simulate(design, theta, x0, theta_hat0, T, wsig):
    loop = design.closed_loop(theta)
    return simulate(loop, T, wsig, np.concatenate([x0, theta_hat0]), return_x=True,
                    method="Radau", rtol=1e-8, atol=1e-10)


def _outputs(design, states):
    """y_i = first state of chain i."""
    flat = design.system.state_symbols
    idx = [flat.index(chain[0]) for chain in design.system.states]
    return states[idx]


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_dissipation_inequality_pointwise_with_random_disturbance(name):
    sys, opts, theta = SYSTEMS[name]()
    design = design_add_backstepping(sys, **opts)
    n = len(sys.state_symbols)
    rng = np.random.default_rng(7)
    T = np.linspace(0.0, 4.0, 201)
    wsig = _disturbance(T, sys.n_disturbances, seed=3)
    res = _simulate(design, theta, rng.uniform(-1, 1, n), theta + 0.5, T, wsig)
    X = res.states
    y = _outputs(design, X[:n])
    gamma = opts["gamma"]
    for k in range(T.size):
        xs, ths, wk = X[:n, k], X[n:, k], wsig[:, k]
        vdot = design.storage_rate(xs, ths, theta, wk)
        ident = design.dissipation_identity(xs, ths, theta, wk)
        assert abs(vdot - ident) <= 1e-8 * max(1.0, abs(vdot))
        assert vdot + y[:, k] @ y[:, k] - gamma**2 * wk @ wk <= 1e-8


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_l2_gain_from_zero_state_is_below_gamma(name):
    sys, opts, theta = SYSTEMS[name]()
    design = design_add_backstepping(sys, **opts)
    n = len(sys.state_symbols)
    T = np.linspace(0.0, 6.0, 601)
    wsig = _disturbance(T, sys.n_disturbances, seed=11)
    res = _simulate(design, theta, np.zeros(n), theta, T, wsig)
    gain = l2_gain(T, wsig, _outputs(design, res.states[:n]))
    assert 0 < gain <= opts["gamma"]


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_state_converges_without_disturbance(name):
    sys, opts, theta = SYSTEMS[name]()
    design = design_add_backstepping(sys, **opts)
    n = len(sys.state_symbols)
    T = np.linspace(0.0, 25.0, 251)
    x0 = np.linspace(0.6, -0.6, n)
    res = _simulate(design, theta, x0, theta - 0.4, T, np.zeros((sys.n_disturbances, T.size)))
    norms = np.linalg.norm(res.states[:n], axis=0)
    assert norms[-1] < 1e-2 * norms[0]
    V = [design.storage(res.states[:n, k], res.states[n:, k], theta) for k in range(T.size)]
    assert np.all(np.diff(V) <= 1e-9)


def test_scalar_law_matches_closed_form():
    sys, opts, _ = scalar()
    d = design_add_backstepping(sys, **opts)
    k, g, G = opts["c"], opts["gamma"], opts["adaptation_gain"]
    psi = 1 + sp.sin(x) / 2
    th_hat = d.theta_hat[0]
    expected_u = -k * x - th_hat * x**2 - psi**2 * x / (4 * g**2)
    assert sp.simplify(d.control_laws[0] - expected_u) == 0
    assert sp.simplify(d.tuning[0] - x * x**2) == 0
    assert sp.simplify(d.V - (x**2 / 2 + (th - th_hat) ** 2 / (2 * G))) == 0


def test_controller_interconnection_matches_closed_loop():
    sys, opts, theta = mimo()
    design = design_add_backstepping(sys, **opts)
    plant = sys.plant(theta)
    ctrl = design.controller
    assert ctrl.input_labels == ["x1", "x2", "x3", "x4"]
    assert ctrl.output_labels == ["u1", "u2"]
    inter = control.interconnect([plant, ctrl], inplist=["w1", "w2"],
                                 outlist=["x1", "x2", "x3", "x4", "u1", "u2"])
    T = np.linspace(0.0, 1.0, 51)
    wsig = _disturbance(T, 2, seed=5)
    x0 = np.array([0.3, -0.2, 0.1, 0.4])
    th0 = theta + 0.2
    kw = {"solve_ivp_kwargs": {"rtol": 1e-9, "atol": 1e-11}}
    r1 = control.input_output_response(inter, T, wsig, np.concatenate([x0, th0]), **kw)
    r2 = control.input_output_response(design.closed_loop(theta), T, wsig,
                                       np.concatenate([x0, th0]), **kw)
    np.testing.assert_allclose(r1.outputs, r2.outputs, atol=1e-6)


def test_young_split_sums_to_gamma_squared():
    sys, opts, _ = mimo()
    d = design_add_backstepping(sys, **opts)
    assert np.isclose(np.sum(d.gammas**2), opts["gamma"] ** 2)
    assert d.steps == [(0, 0), (1, 0), (0, 1), (1, 1)]  # level by level, input steps last


def test_bad_input_is_rejected_with_clear_messages():
    sys, opts, _ = strict_feedback()
    with pytest.raises(ValueError, match="gamma must be finite and positive, got 0.0"):
        design_add_backstepping(sys, gamma=0.0)
    with pytest.raises(ValueError, match="gamma must be finite and positive, got -1.0"):
        design_add_backstepping(sys, gamma=-1.0)
    with pytest.raises(ValueError, match=r"c\[0\]\[1\] must be finite and positive, got -2.0"):
        design_add_backstepping(sys, gamma=0.5, c=[[1.0, -2.0]])
    with pytest.warns(UserWarning, match=r"L2-gain bound from w to y is gamma / sqrt\(0.5\)"):
        design_add_backstepping(sys, gamma=0.5, c=[[0.5, 1.0]])
    with pytest.raises(ValueError, match="c must be a scalar or per-subsystem lists"):
        design_add_backstepping(sys, gamma=0.5, c=[[1.0]])
    with pytest.raises(ValueError, match="adaptation_gain must have length 2"):
        design_add_backstepping(sys, gamma=0.5, adaptation_gain=[1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="adaptation_gain must be finite and positive"):
        design_add_backstepping(sys, gamma=0.5, adaptation_gain=[1.0, 0.0])
    with pytest.raises(ValueError, match="gamma_split must have length 2"):
        design_add_backstepping(sys, gamma=0.5, gamma_split=[1.0])
    with pytest.raises(ValueError, match=r"phi\[0\]\[1\] must have length 2, got 1"):
        LowerTriangularSystem([[x1, x2]], [[[0, 0], [x1]]], [[[0], [0]]], [th1, th2], [w])
    # step 1 depending on x2 breaks the triangular structure: the message names the term
    with pytest.raises(ValueError, match=r"phi\[0\]\[0\]\[0\] = x2\*\*2 depends on x2: not "
                                         r"lower triangular \(step 1 of subsystem 1 may "
                                         r"depend only on x1\)"):
        LowerTriangularSystem([[x1, x2]], [[[x2**2, 0], [0, 0]]], [[[0], [0]]], [th1, th2], [w])
    with pytest.raises(ValueError, match=r"psi\[0\]\[0\]\[0\] = x1\*x2 depends on x2"):
        LowerTriangularSystem([[x1, x2]], [[[0, 0], [0, 0]]], [[[x1 * x2], [0]]],
                              [th1, th2], [w])
    with pytest.raises(ValueError, match=r"psi\[0\]\[1\]\[0\] = theta1\*x1 depends on the "
                                         r"parameters or disturbances"):
        LowerTriangularSystem([[x1, x2]], [[[0, 0], [0, 0]]], [[[0], [th1 * x1]]],
                              [th1, th2], [w])
    with pytest.raises(ValueError, match="input names must be distinct"):
        LowerTriangularSystem([[x1]], [[[x1]]], [[[0]]], [th1], [w], inputs=["x1"])
    with pytest.raises(ValueError, match="unknown symbols"):
        LowerTriangularSystem([[x1]], [[[sp.Symbol("k") * x1]]], [[[0]]], [th1], [w])
    # unequal chain lengths: step 1 of the long chain depends on the short chain's input state
    coupled = LowerTriangularSystem([[x1, x2], [x3]], [[[x3], [0]], [[0]]],
                                    [[[0], [0]], [[0]]], [th1], [w])
    with pytest.raises(ValueError, match="depends on x3, whose derivative contains a control"):
        design_add_backstepping(coupled, gamma=0.5)


def test_design_is_a_frozen_record_and_its_loop_carries_it_as_law():
    sys, opts, theta = strict_feedback()
    design = design_add_backstepping(sys, **opts)
    np.testing.assert_array_equal(design.adaptation_gain, opts["adaptation_gain"])
    with pytest.raises(dataclasses.FrozenInstanceError):
        design.gamma = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        sys.inputs = ["v"]
    assert isinstance(design.controller, JointIOSystem)
    loop = design.closed_loop(theta)
    assert isinstance(loop, AdaptiveIOSystem) and loop.law is design
    np.testing.assert_array_equal(loop.x0, np.zeros(4))
    # the controller's joint law gives the same update and control as the design's expressions
    xs, th_hat = np.array([0.3, -0.2]), np.array([0.1, 0.4])
    subs = dict(zip([*sys.state_symbols, *design.theta_hat], [*xs, *th_hat], strict=True))
    rate, u = design.controller.law(0.0, th_hat, xs, {})
    expected_rate = design.adaptation_gain * np.array(
        [float(e.subs(subs)) for e in design.tuning], dtype=float)
    np.testing.assert_allclose(rate, expected_rate, rtol=1e-12)
    np.testing.assert_allclose(u, [float(design.control_laws[0].subs(subs))], rtol=1e-12)
