"""Simple case G = W_m K_p (Tao & Burkholder (2011), eqs. (28)-(53))."""

import control
import numpy as np
import pytest

from analysis import interactor
from blocks import adaptive_deadzone_inverse, deadzone
from mrac import closed_loop, simulate_loop
from mrac.simple_case import simple_case_controller, simple_case_plant


@pytest.fixture(scope="module")
def xi():
    return interactor(control.tf([[[1], [0]], [[0], [1]]], [[[1, 1], [1]], [[1], [1, 1]]]))


def _run(xi, Kp, kind, signs, t_final=100.0, **kw):
    G = simple_case_plant(xi, Kp)
    # asymmetric unknown slopes, break points at 0 (d_N = 0 with the break-point estimates
    # held at 0 by the box): the theory then gives e -> 0
    ctrl = simple_case_controller(xi, signs, kind=kind, common_filter=[1, 5],
                                  theta_n_bounds=([0.1, 0.0, 0.1, 0.0], [5.0, 0.0, 5.0, 0.0]), **kw)
    loop = closed_loop(G, ctrl, xi.reference_model(),
                       nonlinearity=deadzone([1.2, 0.8], [0.9, 1.1], 0.0, 0.0),
                       inverse=adaptive_deadzone_inverse(2))
    T = np.arange(0, t_final + 1e-9, 0.05)
    r = np.vstack([np.sin(0.7 * T) + 0.5 * np.sin(1.3 * T), np.cos(0.5 * T) + 0.5 * np.sin(T)])
    resp = simulate_loop(loop, T, r, step=0.01)
    e = resp.outputs[[loop.output_labels.index("e[0]"), loop.output_labels.index("e[1]")]]
    n = T.size // 10
    return np.sqrt(np.mean(e[:, :n] ** 2)), np.sqrt(np.mean(e[:, -n:] ** 2)), resp


def test_sds_case_non_diagonal_kp_tracking_error_vanishes(xi):
    Kp = np.array([[2.0, 1.0], [1.0, 3.0]])        # = S D_s with S = Kp > 0, D_s = I
    first, last, resp = _run(xi, Kp, "SDs", [1, 1], gamma_theta=20.0, gamma_P=5.0)
    assert first > 0.1
    assert last < 0.05 * first


@pytest.mark.slow
def test_sds_case_negative_sign(xi):
    Kp = np.array([[2.0, -1.0], [1.0, -3.0]])      # S D_s with D_s = diag(1, -1)
    first, last, _ = _run(xi, Kp, "SDs", [1, -1], t_final=150.0, gamma_theta=20.0,
                          gamma_P=5.0)
    assert last < 0.1 * first


@pytest.mark.slow
def test_diagonal_case_tracking_error_vanishes(xi):
    first, last, _ = _run(xi, np.diag([1.5, -0.7]), "diagonal", [1, -1], t_final=150.0,
                          gamma_theta=20.0,
                          gamma_d=5.0)
    assert first > 0.02
    assert last < 0.03 * first


def test_bad_inputs(xi):
    with pytest.raises(ValueError, match="kind"):
        simple_case_controller(xi, [1, 1], kind="LDU")
    with pytest.raises(ValueError, match="signs of d"):
        simple_case_controller(xi, None)
    with pytest.raises(ValueError, match="theta3_0"):
        simple_case_controller(xi, [1, 1], theta3_0=np.eye(3))
