"""The controller kernels and their Python laws agree NaN for NaN at non-finite points.

A non-finite estimate or signal is how a diverging loop shows; the values with a term in it are
NaN or +-inf, the others stay finite. The Python laws evaluate their linear maps as dense
products, where ``0 * NaN`` and ``0 * inf`` are NaN, and evaluate a product whose result is not
finite again over the nonzero coefficients (``structural_dot`` of
:mod:`adaptctl.mrac._output_tracking_plan`), as the kernels' sparse plans do. Least squares
projects a non-finite row without a linear solve, which numba's
``np.linalg`` refuses (:func:`adaptctl.mrac.least_squares.metric_projection`). The box projection
acts at the faces of bounded entries only. ``tests/test_kernel_parity.py`` draws such points for
every kernel; these are the minimal ones of the drifts it found, and what it does not draw:
products that overflow from finite factors, the state-tracking law without an inverse.
"""

import control
import numpy as np
import pytest

from adaptctl.analysis import interactor
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.mrac import (
    LeastSquares,
    Normalisation,
    ldu_adaptive_controller,
    sdu_adaptive_controller,
)
from adaptctl.mrac.kernels import _metric_projection
from adaptctl.mrac.least_squares import metric_projection
from adaptctl.mrac.state_tracking import state_tracking_adaptive_controller
from adaptctl.plants import aircraft_lateral

BOX = ([0.5, 0.0, 0.5, -0.3], [2.0, 0.3, 2.0, 0.0])


def _output_tracking():
    out = {}
    for dt in (None, 0.05):
        P = aircraft_lateral(outputs=("psi", "phi"), dt=dt)
        xi = interactor(P, a=-float(np.exp(-0.5 * dt))) if dt else interactor(P, a=0.5)
        disc = dict(d0=(0.04, 0.05)) if dt else {}
        out[("ldu", dt)] = ldu_adaptive_controller(xi, P.nstates, [-1.0, 1.0], inverse=True,
                                                   theta_n_bounds=BOX, **disc)
        out[("ldu-no-inverse", dt)] = ldu_adaptive_controller(
            xi, P.nstates, [-1.0, 1.0], inverse=False, **disc)
        if dt:
            nt = out[("ldu", dt)].law.n_theta
            nz = Normalisation(constant=[0.02, 0.05], zeta=np.zeros(nt), chi=[1.0, 1.5],
                               eta=[1.2], per_row=True)
            out[("least-squares", dt)] = ldu_adaptive_controller(
                xi, P.nstates, [-1.0, 1.0], inverse=True, theta_n_bounds=BOX, d0=(0.04, 0.05),
                normalisation=nz, least_squares=LeastSquares(weight=[0.03, 0.04],
                                                             rate=[0.02, 0.05], cap=1e3))
        else:
            out[("sdu", dt)] = sdu_adaptive_controller(xi, P.nstates, [-1.0, 1.0],
                                                       inverse=True, theta_n_bounds=BOX)
    return out


def _state_tracking():
    P = aircraft_lateral(outputs=("psi", "phi"))
    A, B, C = (np.asarray(m) for m in (P.A, P.B, P.C))
    K, _, _ = control.lqr(A, B, np.diag([0.1, 1, 1, 4, 4]), np.diag([10.0, 10.0]))
    Am = A - B @ K
    Bm = B @ -np.linalg.inv(C @ np.linalg.inv(Am) @ B)
    L0 = np.array([[1.0, 0.0], [0.4, 1.0]])
    return {"inverse": state_tracking_adaptive_controller(
                Am, Bm, L0, [1, -1], inverse=True, theta_n0=(1.0, 0.0, 0.0, 1.0),
                gamma_theta=[2.0, 0.5], theta_n_bounds=([0.05, -1, -1, -1], [10.0, 1, 1, 1])),
            "no-inverse": state_tracking_adaptive_controller(
                Am, Bm, L0, [1, -1], inverse=False, gamma_theta=[2.0, 0.5])}


OUTPUT_TRACKING = _output_tracking()
STATE_TRACKING = _state_tracking()


def _agree(got, want, infinite, what):
    """NaN for NaN (with an infinite entry in the point: non-finite for non-finite, as the
    order of a sum decides between NaN and +-inf), the finite entries to round-off."""
    if infinite:
        np.testing.assert_array_equal(np.isfinite(got), np.isfinite(want), err_msg=what)
    else:
        np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=what)
        np.testing.assert_array_equal(np.isinf(got), np.isinf(want), err_msg=what)
    finite = np.isfinite(want)
    scale = max(1.0, float(np.max(np.abs(want[finite]), initial=0.0)))
    np.testing.assert_allclose(got[finite], want[finite], rtol=1e-9, atol=1e-9 * scale,
                               err_msg=what)


def _check(ctrl, x, u):
    k = kernel_of(ctrl)
    infinite = bool(np.any(np.isinf(x)) or np.any(np.isinf(u)))
    for name, python, compiled in (("output", ctrl.outfcn, k.output),
                                   ("update", ctrl.updfcn, k.update)):
        with np.errstate(all="ignore"):
            want = np.asarray(python(0.0, x, u, {}), dtype=float)
        _agree(compiled(0.0, x, u, k.params), want, infinite, name)
    return want


@pytest.mark.parametrize("key", sorted(OUTPUT_TRACKING, key=str))
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("entry", ["Theta[0]", "e[0]", "d[0]", "filter"])
def test_output_tracking_non_finite_entry(key, value, entry):
    """x0 with one entry non-finite (the parity test's minimal drift: Theta[0] = NaN, u = 0,
    gave the Python law NaN u_d[0], u_d[1], eps[1] and filter derivatives, the kernel finite
    ones)."""
    ctrl = OUTPUT_TRACKING[key]
    law = ctrl.law
    x, u = np.array(ctrl.x0, dtype=float), np.zeros(ctrl.ninputs)
    if entry == "Theta[0]":
        x[0] = value
    elif entry == "e[0]":
        u[0] = value
    elif entry == "d[0]":
        if law.estimator != "ldu":
            pytest.skip("the SDU estimator has no d")
        x[law.n_theta] = value
    else:
        x[-1] = value                               # a state no output reads
    _check(ctrl, x, u)
    _check(ctrl, x, np.linspace(-1.0, 1.0, ctrl.ninputs))      # u nonzero: eps nonzero


def test_the_minimal_drift_is_nan_where_it_has_a_term():
    """Theta[0] is theta_N,1[0], which u_d leaves to the inverse (controller (66)): u_d stays
    finite, thetaN[0] and eps[0] (through chi_1) are NaN, eps[1] is not."""
    ctrl = OUTPUT_TRACKING[("ldu", None)]
    x, u = np.array(ctrl.x0, dtype=float), np.zeros(ctrl.ninputs)
    x[0] = np.nan
    y = ctrl.outfcn(0.0, x, u, {})
    nan = [label in ("thetaN[0]", "eps[0]") for label in ctrl.output_labels]
    np.testing.assert_array_equal(np.isnan(y), nan)
    _check(ctrl, x, u)


@pytest.mark.parametrize("key", sorted(OUTPUT_TRACKING, key=str))
def test_a_product_that_overflows_from_finite_factors(key):
    """Theta_k zeta_k = 1e200 * 1e200 = inf: the dense products give NaN where their rows miss
    it, though every entry of the point is finite."""
    ctrl = OUTPUT_TRACKING[key]
    law = ctrl.law
    k = int(np.flatnonzero(np.isinf(law.tbox.upper))[0])      # an unbounded entry
    x = np.array(ctrl.x0, dtype=float)
    x[k] = 1e200
    x[law.plan.zeta_idx[k]] = 1e200
    want = _check(ctrl, x, np.linspace(-1.0, 1.0, ctrl.ninputs))
    assert not np.isfinite(want).all()


@pytest.mark.parametrize("value", [np.inf, -np.inf, np.nan])
def test_least_squares_kernel_does_not_raise_where_python_returns(value):
    """e[0] = +-inf made numba's np.linalg raise 'Array must not contain infs or NaNs' in the
    metric projection."""
    ctrl = OUTPUT_TRACKING[("least-squares", 0.05)]
    rng = np.random.default_rng(3)
    x = _initial_metric(ctrl, ctrl.x0 + 0.1 * rng.normal(size=ctrl.nstates))
    u = rng.normal(size=ctrl.ninputs)
    u[0] = value
    _check(ctrl, x, u)


def test_metric_projection_of_a_non_finite_point():
    """The entries outside the box stay at the bound they overshoot, the others are NaN; the
    compiled projection (no np.linalg on a non-finite matrix) gives the same."""
    G = np.array([[2.0, 0.5, 0.1], [0.5, 1.0, 0.2], [0.1, 0.2, 1.5]])
    lo, hi = np.array([0.5, -np.inf, -1.0]), np.array([2.0, np.inf, 1.0])
    for x, want in (([np.inf, 0.3, -5.0], [2.0, np.nan, -1.0]),
                    ([3.0, np.nan, 0.0], [2.0, np.nan, np.nan]),
                    ([3.0, np.inf, 0.0], [2.0, np.nan, np.nan]),
                    ([0.7, np.nan, 0.0], [0.7, np.nan, 0.0])):     # inside the box: as it is
        x = np.array(x)
        for projection in (metric_projection, _metric_projection):
            out = np.empty(3)
            with np.errstate(invalid="ignore"):
                projection(x, G, lo, hi, out)
            np.testing.assert_array_equal(out, want)
    out = np.empty(3)
    _metric_projection(np.array([3.0, 0.0, 0.0]), np.where(G == 0.5, np.nan, G), lo, hi, out)
    np.testing.assert_array_equal(out, [2.0, np.nan, np.nan])


@pytest.mark.parametrize("key", sorted(STATE_TRACKING))
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_state_tracking_every_entry_non_finite(key, value):
    ctrl = STATE_TRACKING[key]
    rng = np.random.default_rng(5)
    x0 = ctrl.x0 + 0.1 * rng.normal(size=ctrl.nstates)
    u0 = rng.normal(size=ctrl.ninputs)
    for i in range(ctrl.nstates + ctrl.ninputs):
        x, u = x0.copy(), u0.copy()
        (x if i < ctrl.nstates else u)[i % ctrl.nstates if i < ctrl.nstates
                                       else i - ctrl.nstates] = value
        _check(ctrl, x, u)


def test_an_unbounded_estimate_at_infinity_is_not_projected():
    """Theta_4 has no bound: +inf is at no face, so its law is the unprojected rate (the
    kernel's box projection took inf >= inf for a face and gave 0)."""
    ctrl = STATE_TRACKING["inverse"]
    rng = np.random.default_rng(0)
    x, u = ctrl.x0 + 0.1 * rng.normal(size=ctrl.nstates), rng.normal(size=ctrl.ninputs)
    assert np.isinf(ctrl.law.box.upper[4])
    x[4] = np.inf
    k = kernel_of(ctrl)
    rate = k.update(0.0, x, u, k.params)
    with np.errstate(all="ignore"):
        want = ctrl.updfcn(0.0, x, u, {})
    assert np.isfinite(want[4]) and want[4] != 0.0
    np.testing.assert_allclose(rate, want, rtol=1e-12)


def test_finite_points_agree_and_stay_finite():
    """At a finite point the laws keep their dense products (the structural evaluation is for
    a product whose result is not finite): kernel and law agree to round-off."""
    for ctrl in (*OUTPUT_TRACKING.values(), *STATE_TRACKING.values()):
        rng = np.random.default_rng(11)
        x = ctrl.x0 + 0.1 * rng.normal(size=ctrl.nstates)
        if getattr(ctrl.law, "ls", None) is not None:
            x = _initial_metric(ctrl, x)
        want = _check(ctrl, x, rng.normal(size=ctrl.ninputs))
        assert np.isfinite(want).all()


def _initial_metric(ctrl, x):
    """``x`` with the learned metrics ``G_i`` of its initial state (positive definite)."""
    law = ctrl.law
    for i, q in enumerate(law.s.sizes):
        g = slice(law.plan.G_rows[i], law.plan.G_rows[i] + q * q)
        x[g] = ctrl.x0[g]
    return x
