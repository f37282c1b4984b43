"""Kernels of source systems: compiled fn(t) equals the Python output; fallback otherwise."""

import warnings

import control
import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl import blocks
from adaptctl.analysis import compile_system, simulate
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.analysis.simulation.numba_codegen import NumbaFallbackWarning, NumbaSystem
from adaptctl.blocks.sources import function_key

EMPTY = np.zeros(0)


@numba.njit
def chirp(t):
    return np.array([np.sin(t * t), 0.5 * (t >= 1.0)])


def _make(a):
    return lambda t: a * np.cos(3.0 * t)


SOURCES = {
    "njit": blocks.source(chirp, ["r[0]", "r[1]"]),
    "lambda": blocks.source(lambda t: np.array([np.sin(2 * t) + 1.0, t * t]), 2),
    "scalar closure": blocks.source(_make(2.5), ["d"]),
    "tuple": blocks.source(lambda t: (t, -t, 1.0), 3, dt=0.1),
}


@pytest.mark.parametrize("key", sorted(SOURCES))
def test_kernel_equals_python_output(key):
    src = SOURCES[key]
    kernel = kernel_of(src)
    assert kernel is not None and not kernel.feedthrough and kernel.update is None
    for t in (0.0, 0.3, 1.0, 2.7, -1.5):
        got = kernel.output(t, EMPTY, EMPTY, kernel.params)
        np.testing.assert_allclose(got, src.outfcn(t, EMPTY, EMPTY, {}), rtol=1e-15, atol=0)
    assert kernel_of(src) is kernel                    # compiled once per source


NONFINITE = st.sampled_from([np.nan, np.inf, -np.inf])
#: sources of plain arithmetic: the same numbers for every ``t`` (the others call ``np.sin``
#: and ``np.cos``, which may differ from numba's by an ulp at a finite ``t``)
ARITHMETIC = {
    "tuple": SOURCES["tuple"],
    "arithmetic": blocks.source(
        lambda t: np.array([t - t, 0.0 * t, -t, max(t, 0.0), min(t, 1.0), abs(t),
                            1.0 * (t >= 1.0), t * t]), 8),
    "2-D": blocks.source(lambda t: np.array([[t], [2.0 * t]]), ["a", "b"]),
}


def _outputs(src, t):
    """The Python output of ``src`` at ``t`` and those of its kernel's two forms."""
    kernel = kernel_of(src)
    assert kernel is not None and kernel.output_into is not None
    out = np.full(src.noutputs, -1.0)
    kernel.output_into(t, EMPTY, EMPTY, kernel.params, out, np.zeros(kernel.work_size))
    with np.errstate(all="ignore"):
        python = src.outfcn(t, EMPTY, EMPTY, {})
    return python, [kernel.output(t, EMPTY, EMPTY, kernel.params), out]


@settings(max_examples=40, deadline=None)
@given(st.one_of(NONFINITE, st.floats()), st.sampled_from(sorted(ARITHMETIC)),
       NONFINITE, st.sampled_from(sorted(SOURCES)))
def test_nonfinite_time_gives_the_same_output_in_kernel_and_python(t, key, t_bad, key_bad):
    """NaN and infinities reach the outputs alike in the kernel and in Python."""
    for src, time in ((ARITHMETIC[key], t), (SOURCES[key_bad], t_bad)):
        python, compiled = _outputs(src, time)
        for got in compiled:
            np.testing.assert_array_equal(got, python)


def test_a_function_numba_cannot_compile_has_no_kernel_and_falls_back():
    src = blocks.source(lambda t: blocks.step(t, amplitude=[1.0, 2.0]), ["u[0]", "u[1]"])
    assert kernel_of(src) is None
    plant = control.ss(-np.eye(2), np.eye(2), np.eye(2), 0, inputs=["u[0]", "u[1]"],
                       outputs=["y[0]", "y[1]"], name="plant")
    loop = control.interconnect([src, plant], inplist=[], outlist=["y[0]", "y[1]"])
    with pytest.warns(NumbaFallbackWarning, match="source"):
        fast = compile_system(loop, engine="numba")
    assert not isinstance(fast, NumbaSystem)


def test_keys_tell_captured_constants_apart():
    assert function_key(_make(1.0)) == function_key(_make(1.0))
    assert function_key(_make(1.0)) != function_key(_make(2.0))
    assert function_key(chirp) != function_key(_make(1.0))
    w = np.array([1.0, 2.0])
    assert function_key(lambda t: w * t) == function_key(lambda t: w * t)


@pytest.mark.slow
def test_loop_with_a_compiled_source_matches_python():
    """A first-order plant driven by compiled sources, on both engines (slow: compiles a loop).

    Two sources with the same code and different functions get different compiled code.
    """
    a = 1.5
    src = blocks.source(lambda t: np.array([a * np.sin(t)]), ["u"], name="ref")
    plant = control.ss(-2.0, 1.0, 1.0, 0.0, inputs="u", outputs="y", name="plant")
    loop = control.interconnect([src, plant], inplist=[], outlist=["y"], name="driven")
    T = np.linspace(0.0, 2.0, 41)
    kw = dict(solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
    with warnings.catch_warnings():
        warnings.simplefilter("error", NumbaFallbackWarning)
        got = simulate(loop, T, 0.0, [0.0], engine="numba", **kw)
    ref = simulate(loop, T, 0.0, [0.0], engine="python-control", **kw)
    exact = a * (2 * np.sin(T) - np.cos(T) + np.exp(-2 * T)) / 5
    np.testing.assert_allclose(ref.outputs[0], exact, atol=1e-8)
    np.testing.assert_allclose(got.outputs, ref.outputs, rtol=1e-6, atol=1e-9)
    other = blocks.source(lambda t: np.array([a * np.sin(t)]) * 0 + 1.0, ["u"], name="ref")
    loop2 = control.interconnect([other, plant], inplist=[], outlist=["y"], name="driven")
    got2 = simulate(loop2, T, 0.0, [0.0], engine="numba", **kw)
    np.testing.assert_allclose(got2.outputs[0], (1 - np.exp(-2 * T)) / 2, atol=1e-8)
