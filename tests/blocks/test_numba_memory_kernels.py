"""Numba kernels of the backlash and hysteresis blocks against their Python update/output.

Every block in both time domains: the actuator, its fixed inverse and its adaptive inverse
(estimates below the projection floor included), states and inputs drawn by hypothesis, ties
``ud = ud_mem`` (the held ``side`` of the discrete backlash inverse) drawn on purpose.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl import blocks
from adaptctl.analysis.simulation.kernels import kernel_of

finite = st.floats(-5.0, 5.0, allow_nan=False)
M = 2
BL = dict(m=[0.85, 1.2], cr=[0.04, 0.3], cl=[-0.03, -0.5])
HY = dict(m=[0.9, 1.15], mt=[0.3, 0.25], cr=[0.04, 0.3], cl=[-0.03, -0.5])


def _systems():
    out = {}
    for dt in (0, 0.05):
        tau = 0.02
        out[("backlash", dt)] = blocks.backlash(**BL, u0=[0.1, -0.2], dt=dt, tau=tau)
        out[("backlash_inverse", dt)] = blocks.backlash_inverse(**BL, dt=dt, tau=tau)
        out[("adaptive_backlash_inverse", dt)] = blocks.adaptive_backlash_inverse(
            M, m_min=0.05, dt=dt, tau=tau)
        out[("hysteresis", dt)] = blocks.hysteresis(**HY, dt=dt, tau=tau)
        out[("hysteresis_inverse", dt)] = blocks.hysteresis_inverse(**HY, dt=dt, tau=tau)
        out[("adaptive_hysteresis_inverse", dt)] = blocks.adaptive_hysteresis_inverse(
            M, m_min=0.05, dt=dt, tau=tau)
    return out


SYSTEMS = _systems()
KEYS = sorted(SYSTEMS, key=str)


@pytest.fixture(scope="module")
def kernels():
    return {key: kernel_of(sys) for key, sys in SYSTEMS.items()}


def _point(sys, values, ties, sides):
    """State and input of ``sys`` from drawn values; ``ties`` copies ``ud`` into the memory."""
    x = np.array(values[:sys.nstates], dtype=float)
    u = np.array(values[sys.nstates:sys.nstates + sys.ninputs], dtype=float)
    if "side[0]" in sys.state_labels:
        x[M:] = sides
    if "inverse" in sys.name and "backlash" in sys.name:
        for i in range(M):
            if ties[i]:
                x[i] = u[i]
    return x, u


def same(got, want):
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-300)
    assert got.shape == want.shape


@settings(max_examples=60, deadline=None)
@given(key=st.sampled_from(KEYS), values=st.lists(finite, min_size=16, max_size=16),
       ties=st.lists(st.booleans(), min_size=M, max_size=M),
       sides=st.lists(st.sampled_from([-1.0, 0.0, 1.0]), min_size=M, max_size=M))
def test_kernel_equals_python(kernels, key, values, ties, sides):
    sys, kernel = SYSTEMS[key], kernels[key]
    x, u = _point(sys, values, ties, sides)
    same(kernel.output(0.0, x, u, kernel.params), sys.outfcn(0.0, x, u, {}))
    same(kernel.update(0.0, x, u, kernel.params), sys.updfcn(0.0, x, u, {}))


@pytest.mark.parametrize("key", KEYS, ids=str)
def test_kernel_shapes_and_feedthrough(kernels, key):
    sys, kernel = SYSTEMS[key], kernels[key]
    x, u = sys.x0, np.linspace(-1.0, 1.0, sys.ninputs)
    assert kernel.output(0.0, x, u, kernel.params).shape == (sys.noutputs,)
    assert kernel.update(0.0, x, u, kernel.params).shape == (sys.nstates,)
    assert kernel.feedthrough


def test_at_the_band_edges(kernels):
    """On the lines themselves (``x`` = a band edge) and at ``ud`` = the memory."""
    for dt in (0, 0.05):
        for name in ("backlash", "hysteresis"):
            sys, kernel = SYSTEMS[(name, dt)], kernels[(name, dt)]
            v = np.array([1.0, -1.0])
            m, cr, cl = np.array(BL["m"]), np.array(BL["cr"]), np.array(BL["cl"])
            if name == "hysteresis":
                m, cr, cl = np.array(HY["m"]), np.array(HY["cr"]), np.array(HY["cl"])
                k = m - np.array(HY["mt"])
                edges = (k * v - m * cr, k * v - m * cl)
            else:
                edges = (m * (v - cr), m * (v - cl))
            for x in edges:
                same(kernel.output(0.0, x, v, kernel.params), sys.outfcn(0.0, x, v, {}))
                same(kernel.update(0.0, x, v, kernel.params), sys.updfcn(0.0, x, v, {}))
        key = ("adaptive_hysteresis_inverse", dt)
        sys, kernel = SYSTEMS[key], kernels[key]
        theta = [1.0, 0.5, -0.5, 0.5] * M
        # the inner segment anchored at v_r meets a line (states: anchors, then sides)
        for ud, anchor, side in ((0.5, 0.0, 1.0), (0.0, 0.5, 0.0), (-1.0, 0.25, 0.5)):
            u = np.array([ud, -ud] + theta)
            x = np.array([anchor, -anchor, side, side])
            same(kernel.output(0.0, x, u, kernel.params), sys.outfcn(0.0, x, u, {}))
            same(kernel.update(0.0, x, u, kernel.params), sys.updfcn(0.0, x, u, {}))
