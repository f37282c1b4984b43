"""Numba kernel of the Kalman filter block against its filterpy-based Python functions."""

import warnings

import control
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl import blocks, plants
from adaptctl.analysis import simulate
from adaptctl.analysis.simulation.kernels import kernel_of

DT = 0.1
G = plants.aircraft_lateral(dt=DT, name="aircraft")
N = G.nstates
KF = blocks.kalman_filter(G, 1e-6 * np.eye(N), np.diag([1e-4, 2e-4]), name="kf")
KERNEL = kernel_of(KF)

value = st.floats(-2.0, 2.0, allow_nan=False)


def _prior(xh, factor):
    """A state of the filter: estimate ``xh`` and a symmetric positive definite ``P``."""
    L = np.asarray(factor).reshape(N, N)
    P = L @ L.T + 1e-3 * np.eye(N)
    return np.concatenate([xh, P.reshape(-1, order="F")])


@settings(max_examples=30, deadline=None)
@given(st.lists(value, min_size=N, max_size=N), st.lists(value, min_size=N * N, max_size=N * N),
       st.lists(value, min_size=4, max_size=4))
def test_kernel_equals_python(xh, factor, u):
    x, u = _prior(np.asarray(xh), factor), np.asarray(u)
    np.testing.assert_allclose(KERNEL.output(0.0, x, u, KERNEL.params),
                               KF.outfcn(0.0, x, u, {}), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(KERNEL.update(0.0, x, u, KERNEL.params),
                               KF.updfcn(0.0, x, u, {}), rtol=1e-10, atol=1e-12)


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
