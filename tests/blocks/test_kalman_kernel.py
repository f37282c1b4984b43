"""The Kalman filter's law: Python functions and numba kernel alike, filterpy the reference."""

import warnings

import control
import numpy as np
from filterpy.kalman import predict, update
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl import blocks, plants
from adaptctl.analysis import simulate
from adaptctl.analysis.simulation.kernels import kernel_of

DT = 0.1
G = plants.aircraft_lateral(dt=DT, name="aircraft")
N = G.nstates
Q, R = 1e-6 * np.eye(N), np.diag([1e-4, 2e-4])
KF = blocks.kalman_filter(G, Q, R, name="kf")
KERNEL = kernel_of(KF)

value = st.floats(-2.0, 2.0, allow_nan=False)
#: a signal sample that may not be finite
sample = st.one_of(value, st.sampled_from([np.nan, np.inf, -np.inf]))


def _prior(xh, factor):
    """A state of the filter: estimate ``xh`` and a symmetric positive definite ``P``."""
    L = np.asarray(factor).reshape(N, N)
    P = L @ L.T + 1e-3 * np.eye(N)
    return np.concatenate([xh, P.reshape(-1, order="F")])


def _all_forms(x, u):
    """``(output, update)`` of the Python system and of every form of the kernel."""
    out = np.full(N, -1.0)
    KERNEL.output_into(0.0, x, u, KERNEL.params, out, np.full(KERNEL.work_size, np.nan))
    dx = np.full(N + N * N, -1.0)
    KERNEL.update_into(0.0, x, u, KERNEL.params, dx, np.full(KERNEL.work_size, np.nan))
    with np.errstate(all="ignore"):
        python = KF.outfcn(0.0, x, u, {}), KF.updfcn(0.0, x, u, {})
    return python, [(KERNEL.output(0.0, x, u, KERNEL.params),
                     KERNEL.update(0.0, x, u, KERNEL.params)), (out, dx)]


@settings(max_examples=30, deadline=None)
@given(st.lists(value, min_size=N, max_size=N), st.lists(value, min_size=N * N, max_size=N * N),
       st.lists(value, min_size=4, max_size=4))
def test_kernel_equals_python(xh, factor, u):
    """Same law, same numbers: the compiled forms equal the Python functions bit for bit."""
    x, u = _prior(np.asarray(xh), factor), np.asarray(u)
    (y, dx), compiled = _all_forms(x, u)
    for y_k, dx_k in compiled:
        np.testing.assert_array_equal(y_k, y)
        np.testing.assert_array_equal(dx_k, dx)


@settings(max_examples=30, deadline=None)
@given(st.lists(value, min_size=N, max_size=N), st.lists(value, min_size=N * N, max_size=N * N),
       st.lists(value, min_size=4, max_size=4))
def test_law_equals_filterpy(xh, factor, u):
    """The law is filterpy's functional ``update`` (Joseph form) then ``predict``."""
    x, u = _prior(np.asarray(xh), factor), np.asarray(u)
    P = x[N:].reshape(N, N, order="F")
    xc, Pc = update(x[:N], P, u[2:] - G.D @ u[:2], R, G.C)
    xp, Pp = predict(xc, Pc, G.A, Q, u[:2], G.B)
    np.testing.assert_allclose(KF.outfcn(0.0, x, u, {}), xc, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(KF.updfcn(0.0, x, u, {}),
                               np.concatenate([xp, (0.5 * (Pp + Pp.T)).reshape(-1, order="F")]),
                               rtol=1e-10, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.lists(value, min_size=N, max_size=N), st.lists(value, min_size=N * N, max_size=N * N),
       st.lists(sample, min_size=4, max_size=4),
       st.lists(st.tuples(st.integers(0, N + N * N - 1), sample), max_size=3))
def test_nonfinite_signals_give_the_same_result_in_kernel_and_python(xh, factor, u, bad):
    """NaN and infinities in the input (and the prior) propagate alike in both (regression:
    the kernel's ``np.linalg.inv`` raised ``LinAlgError`` on a non-finite ``P`` where Python
    gave NaN)."""
    x, u = _prior(np.asarray(xh), factor), np.asarray(u)
    for i, v in bad:
        x[i] = v
    (y, dx), compiled = _all_forms(x, u)
    for y_k, dx_k in compiled:
        np.testing.assert_array_equal(y_k, y)
        np.testing.assert_array_equal(dx_k, dx)
    if not np.all(np.isfinite(u)) and np.all(np.isfinite(x)):
        assert np.isnan(y).any() or np.isinf(y).any()


def test_singular_innovation_covariance_gives_nan_not_an_exception():
    """``S = C P C^T + R`` exactly singular (only for an invalid prior): a NaN gain in both."""
    G1 = control.ss([[1.0]], [[0.0]], [[1.0]], [[0.0]], dt=1.0)
    kf = blocks.kalman_filter(G1, 0.1, 1.0)
    kernel = kernel_of(kf)
    x, u = np.array([0.0, -1.0]), np.array([0.0, 1.0])        # P = -R
    assert np.isnan(kf.outfcn(0.0, x, u, {})).all()
    np.testing.assert_array_equal(kernel.output(0.0, x, u, kernel.params),
                                  kf.outfcn(0.0, x, u, {}))
    np.testing.assert_array_equal(kernel.update(0.0, x, u, kernel.params),
                                  kf.updfcn(0.0, x, u, {}))


def test_filter_loop_on_the_numba_engine_equals_python():
    """The plant and the filter, composed by signal names, on both engines."""
    loop = control.interconnect([G, KF], inplist=["delta_r", "delta_a"],
                                outlist=[f"kf.xhat[{i}]" for i in range(N)] + ["aircraft.phi"])
    t = np.arange(200) * DT
    u = np.vstack([0.01 * np.ones_like(t), 0.02 * np.sin(0.4 * t)])
    X0 = np.concatenate([[0.5, 0.01, -0.01, 0.05, 0.02], KF.x0])
    ref = simulate(loop, t, u, X0, engine="python")
    with warnings.catch_warnings():
        warnings.simplefilter("error")              # no block falls back to Python
        fast = simulate(loop, t, u, X0, engine="numba")
    np.testing.assert_allclose(fast.outputs, ref.outputs, rtol=1e-9, atol=1e-12)
