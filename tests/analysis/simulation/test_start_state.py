"""One initial-state default: ``simulate``, ``monte_carlo`` and ``simulate_batch`` start an
adaptive loop from the blocks' designed initial state; a static block joins a discrete loop
without ``dt=``."""

from __future__ import annotations

import control
import numpy as np

from adaptctl import blocks
from adaptctl.analysis import compile_system, monte_carlo, simulate, start_state
from adaptctl.analysis.simulation import AdaptiveIOSystem, SerialExecutor
from adaptctl.analysis.simulation.batch import simulate_batch
from adaptctl.analysis.simulation.kernels import Kernel, attach_kernel
from adaptctl.blocks.deadzone import deadzone_params

T = np.linspace(0.0, 2.0, 21)
K0 = 2.0                                    # the designed initial gain, far from 0


def _gain_update(t, x, u, p):
    return -0.5 * u * u * x                  # k' = -g e^2 k (numba-compatible)


def _gain_output(t, x, u, p):
    return x * u


def gain_loop(params=None, kernel=False):
    """A plant behind an adaptive gain that starts at ``K0`` (not at python-control's 0)."""
    gain = AdaptiveIOSystem(_gain_update, _gain_output, x0=[K0], inputs="e",
                            outputs="v[0]", states="k", name="gain")
    if kernel:
        attach_kernel(gain, lambda: Kernel(_compiled(_gain_output), _compiled(_gain_update),
                                           np.zeros(0)))
    plant = control.ss(-1.0, 1.0, 1.0, 0.0, inputs="u[0]", outputs="y", name="plant")
    dz = blocks.deadzone(1.0, 1.0, 0.1, -0.1, name="dz")
    return control.interconnect(
        [gain, dz, plant, control.summing_junction(["r", "-y"], "e")],
        inplist="r", outlist=["y", "v[0]"], name="loop")


def test_the_default_is_the_designed_initial_state():
    loop = gain_loop()
    np.testing.assert_array_equal(start_state(loop), [K0, 0.0])
    assert start_state(loop, [0.0, 1.0]) == [0.0, 1.0]


def test_simulate_and_monte_carlo_start_from_the_same_state():
    loop = gain_loop()
    one = simulate(loop, T, 1.0, solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
    campaign = monte_carlo(lambda p: gain_loop(p), [{}], timepts=T, inputs=1.0,
                           executor=SerialExecutor(),
                           solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
    many = campaign.samples[0].response
    assert one.outputs[1, 0] == K0 and many.outputs[1, 0] == K0   # v = k e, e(0) = 1
    np.testing.assert_allclose(many.outputs, one.outputs, rtol=0, atol=1e-12)
    # python-control's zero state is a different run: the default matters
    zero = simulate(loop, T, 1.0, X0=np.zeros(2))
    assert np.max(np.abs(zero.outputs[0] - one.outputs[0])) > 0.1


def test_simulate_batch_starts_from_the_designed_state():
    loop = gain_loop(kernel=True)
    fast = compile_system(loop, engine="numba")
    over = [{"dz": deadzone_params(1.0, 1.0, w, -w)} for w in (0.1, 0.3)]
    default = simulate_batch(fast, T, np.ones((1, T.size)), None, over)
    explicit = simulate_batch(fast, T, np.ones((1, T.size)), start_state(loop), over)
    for a, b in zip(default, explicit, strict=True):
        assert a.outputs[1, 0] == K0
        np.testing.assert_array_equal(a.outputs, b.outputs)


def _compiled(law):
    from numba import njit
    return njit(cache=True)(law)


def test_static_blocks_join_a_discrete_loop_without_dt():
    plant = control.ss(0.5, 1.0, 1.0, 0.0, dt=0.1, inputs="u[0]", outputs="y", name="plant")
    dz = blocks.deadzone(1.0, 1.0, 0.1, -0.1, name="dz")
    inverse = blocks.adaptive_deadzone_inverse(1)
    assert dz.dt is None and inverse.dt is None
    assert blocks.source(lambda t: np.array([1.0]), ["r"]).dt is None
    loop = control.interconnect([plant, dz], inplist="v[0]", outlist="y", name="loop")
    assert loop.dt == 0.1
    res = control.input_output_response(loop, np.arange(5) * 0.1, np.ones(5))
    np.testing.assert_allclose(res.outputs, [0.0, 0.9, 1.35, 1.575, 1.6875])
