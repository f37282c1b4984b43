"""Numba kernel of the state-tracking controllers against the law's Python functions.

Design (a) (``(A, B)`` known, adaptive inverse) and design (b) with adaptive inverses of 3 and 4
parameters per channel and without inverse (the regressor then holds later rows' ``u_d``), a
non-trivial ``L_0``, a box on every estimate; states inside, on and beyond the box faces.
"""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.mrac.projection import ParameterBox
from adaptctl.mrac.state_tracking import (
    state_tracking_adaptive_controller,
    state_tracking_known_controller,
    state_tracking_parameters,
)
from adaptctl.plants import aircraft_lateral


def _controllers():
    P = aircraft_lateral(outputs=("psi", "phi"))
    A, B, C = (np.asarray(m) for m in (P.A, P.B, P.C))
    K, _, _ = control.lqr(A, B, np.diag([0.1, 1, 1, 4, 4]), np.diag([10.0, 10.0]))
    Am = A - B @ K
    Bm = B @ -np.linalg.inv(C @ np.linalg.inv(Am) @ B)
    out = {"known": state_tracking_known_controller(
        A, B, Am, Bm, gamma=3.0, theta_n_bounds=([0.05, 0.0, 0.05, -1.0], [10.0, 1.0, 10.0, 0.0]))}
    L0 = np.array([[1.0, 0.0], [0.4, 1.0]])
    for p in (4, 3, 0):
        out[f"unknown_p{p}"] = state_tracking_adaptive_controller(
            Am, Bm, L0, [1, -1], n_params=p or 4, inverse=p > 0,
            theta_n0=(1.0, 0.0, 0.0, 1.0)[:p] if p else None, gamma_theta=[2.0, 0.5],
            theta_n_bounds=([0.05] + [-1.0] * (p - 1), [10.0] + [1.0] * (p - 1)) if p else None)
    par = state_tracking_parameters(A, B, Am, Bm)
    boxed = ParameterBox(-0.5, 0.5, par.structure.total)
    out["unknown_boxed"] = state_tracking_adaptive_controller(
        Am, Bm, par.L0, np.sign(par.d), inverse=False, theta_bounds=boxed)
    return out


CONTROLLERS = _controllers()
KEYS = sorted(CONTROLLERS)


@pytest.fixture(scope="module")
def kernels():
    return {key: kernel_of(c) for key, c in CONTROLLERS.items()}


def _check(ctrl, kernel, x, u):
    for got, want in ((kernel.update(0.0, x, u, kernel.params), ctrl.updfcn(0.0, x, u, {})),
                      (kernel.output(0.0, x, u, kernel.params), ctrl.outfcn(0.0, x, u, {}))):
        assert got.shape == want.shape
        np.testing.assert_allclose(got, want, rtol=1e-12,
                                   atol=1e-13 * max(1.0, float(np.max(np.abs(want)))))


@settings(max_examples=30, deadline=None)
@given(key=st.sampled_from(KEYS), seed=st.integers(0, 2**32 - 1),
       scale=st.sampled_from([1e-3, 0.1, 1.0, 10.0]))
def test_kernel_equals_python_law(kernels, key, seed, scale):
    ctrl = CONTROLLERS[key]
    rng = np.random.default_rng(seed)
    x = ctrl.x0 + scale * rng.normal(size=ctrl.nstates)
    u = scale * rng.normal(size=ctrl.ninputs)
    _check(ctrl, kernels[key], x, u)


@pytest.mark.parametrize("key", KEYS)
def test_on_the_box_faces(kernels, key):
    """Estimates exactly on a bound, with the law pointing out of and into the box."""
    ctrl = CONTROLLERS[key]
    box = ctrl.law.box
    rng = np.random.default_rng(3)
    x = np.where(np.isfinite(box.lower), box.lower, ctrl.x0)
    for sign in (1.0, -1.0):
        u = sign * rng.normal(size=ctrl.ninputs)
        _check(ctrl, kernels[key], x, u)
        _check(ctrl, kernels[key], np.where(np.isfinite(box.upper), box.upper, x), u)


def test_frozen_entries_of_the_known_design_stay(kernels):
    """Design (a): the K1*, K2* entries have zero gain, the theta_N entries move."""
    ctrl, kernel = CONTROLLERS["known"], kernels["known"]
    dx = kernel.update(0.0, ctrl.x0, np.linspace(-1.0, 1.0, ctrl.ninputs), kernel.params)
    frozen = ctrl.law.gT_cat == 0
    assert frozen.any() and not np.any(dx[frozen]) and np.any(dx[~frozen])
