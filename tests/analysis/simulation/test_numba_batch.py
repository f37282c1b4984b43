"""Batches of one numba-compiled model: identical to the samples run one by one."""

import control
import numpy as np
import pytest
from scipy import stats

from adaptctl import blocks
from adaptctl.analysis import SerialExecutor, compile_system, monte_carlo, rk4_options, simulate
from adaptctl.analysis.simulation.batch import BatchError, simulate_batch
from adaptctl.blocks.deadzone import deadzone_kernel

T = np.linspace(0.0, 3.0, 31)
R = np.vstack([1.0 + 0.5 * np.sin(2.0 * T)])


def loop(width):
    """The loop of the simulate_batch example (one generated module for both)."""
    plant = control.ss(-1.0, 1.0, 1.0, 0.0, inputs="u[0]", outputs="y", name="plant")
    return control.interconnect(
        [plant, blocks.deadzone(1.0, 1.0, width, -width, name="dz"),
         control.summing_junction(["r", "-y"], "v[0]")], inplist="r", outlist="y")


WIDTHS = [0.05, 0.1, 0.3, 0.6]


def dz_params(width):
    return {"dz": deadzone_kernel([1.0], [1.0], [width], [-width]).params}


@pytest.fixture(scope="module")
def fast():
    return compile_system(loop(0.1), engine="numba")


@pytest.mark.parametrize("opts", [rk4_options(0.01),
                                  pytest.param({"rtol": 1e-8, "atol": 1e-10},
                                               marks=pytest.mark.slow)])
def test_batch_equals_one_by_one(fast, opts):
    batch = simulate_batch(fast, T, R, [0.2], [dz_params(w) for w in WIDTHS],
                           solve_ivp_kwargs=opts)
    for w, resp in zip(WIDTHS, batch, strict=True):
        one = simulate(loop(w), T, R, [0.2], engine="numba", solve_ivp_kwargs=opts,
                       return_states=True)
        np.testing.assert_array_equal(resp.states, one.states)
        np.testing.assert_array_equal(resp.outputs, one.outputs)


def test_monte_carlo_batch_equals_the_executor_path():
    spec = {"width": stats.uniform(0.0, 0.5)}

    def build(p):
        return {"sys": loop(p["width"]), "solve_ivp_kwargs": rk4_options(0.01)}
    serial = monte_carlo(build, spec, T, R, 0.2, n_samples=6, seed=3,
                         executor=SerialExecutor(), simulator=_numba_simulate)
    batch = monte_carlo(build, spec, T, R, 0.2, n_samples=6, seed=3,
                        batch=lambda p: dz_params(p["width"]))
    assert [s.params for s in batch] == [s.params for s in serial]
    assert all(s.success for s in batch)
    np.testing.assert_array_equal(batch.outputs(), serial.outputs())


def _numba_simulate(*args, **kwargs):
    return simulate(*args, engine="numba", **kwargs)


def test_unknown_block_and_wrong_size_are_refused(fast):
    with pytest.raises(BatchError, match="'saturation'"):
        simulate_batch(fast, T, R, [0.0], [{"saturation": np.ones(4)}])
    with pytest.raises(BatchError, match="4 entries, got 3"):
        simulate_batch(fast, T, R, [0.0], [{"dz": np.ones(3)}])
