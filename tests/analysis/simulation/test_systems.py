"""AdaptiveIOSystem and initial_state: every block with memory carries its initial state."""

import control
import numpy as np
import pytest

from adaptctl import blocks
from adaptctl.analysis import interactor
from adaptctl.analysis.simulation import AdaptiveIOSystem, initial_state, simulate
from adaptctl.mrac import ldu_adaptive_controller
from adaptctl.plants import aircraft_lateral


def integrator(name, x0, inputs=None, outputs=None):
    n = len(x0)
    return AdaptiveIOSystem(lambda t, x, u, p: u, lambda t, x, u, p: x, x0=x0,
                            inputs=inputs or [f"{name}_in[{i}]" for i in range(n)],
                            outputs=outputs or [f"{name}_out[{i}]" for i in range(n)],
                            states=[f"{name}_x[{i}]" for i in range(n)], name=name)


@pytest.mark.parametrize("x0, match", [
    ([1.0, 2.0, 3.0], "2 finite values"),
    ([1.0], "2 finite values"),
    ([1.0, np.nan], "2 finite values"),
    ([np.inf, 0.0], "2 finite values"),
])
def test_adaptive_system_validates_x0_and_names_the_block(x0, match):
    with pytest.raises(ValueError, match=rf"'memory'.*{match}"):
        AdaptiveIOSystem(lambda t, x, u, p: u, None, x0=x0, inputs=2, states=2, outputs=2,
                         name="memory")


def test_adaptive_system_x0_defaults_to_zeros():
    block = AdaptiveIOSystem(lambda t, x, u, p: -x, None, inputs=0, states=3, outputs=3,
                             name="decay")
    np.testing.assert_array_equal(block.x0, np.zeros(3))


def test_initial_state_of_a_nested_interconnection_follows_the_state_order():
    a = integrator("a", [1.0, 2.0], inputs=["s1", "r2"], outputs=["a0", "a1"])
    b = integrator("b", [3.0], inputs=["r1"], outputs=["s1"])
    lin = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="a1", outputs="s2",
                     states="lin_x", name="lin")
    inner = control.interconnect([a, lin], inplist=["s1", "r2"], outlist=["a0", "s2"],
                                 inputs=["s1", "r2"], outputs=["a0", "s2"], name="inner")
    c = integrator("c", [-4.0, 5.0], inputs=["s2", "a0"], outputs=["y1", "y2"])
    outer = control.interconnect([b, inner, c], inplist=["r1", "r2"], outlist=["y1", "y2"],
                                 name="outer")
    assert any(isinstance(sub, control.InterconnectedSystem) for sub in outer.syslist)
    x0 = initial_state(outer)
    # python-control prefixes each state with the names of the systems holding it
    expected = {"b_b_x[0]": 3.0, "inner_a_a_x[0]": 1.0, "inner_a_a_x[1]": 2.0,
                "inner_lin_lin_x": 0.0, "c_c_x[0]": -4.0, "c_c_x[1]": 5.0}
    assert sorted(outer.state_labels) == sorted(expected)
    np.testing.assert_array_equal(x0, [expected[lab] for lab in outer.state_labels])
    # simulate starts there by default
    resp = simulate(outer, np.linspace(0, 1, 5), 0.0)
    np.testing.assert_array_equal(resp.states[:, 0], x0)


def memory_blocks():
    bl = dict(m=[1.0, 2.0], cr=[0.2, 0.5], cl=[-0.3, -0.1])
    hy = dict(m=[1.0, 2.0], mt=[0.3, 0.5], cr=[0.2, 0.5], cl=[-0.3, -0.1])
    P = aircraft_lateral(outputs=("psi", "phi"))
    return {
        "backlash": (blocks.backlash(**bl, u0=[0.1, 0.2]), [0.1, 0.2]),
        "backlash_inverse": (blocks.backlash_inverse(**bl, u0=[0.1, 0.2]), None),
        "adaptive_backlash_inverse": (blocks.adaptive_backlash_inverse(2, u0=0.3), None),
        "hysteresis": (blocks.hysteresis(**hy, q0=[0.05, -0.05]), [0.05, -0.05]),
        "hysteresis_inverse": (blocks.hysteresis_inverse(**hy, q0=[0.05, -0.05]), None),
        "adaptive_hysteresis_inverse": (
            blocks.adaptive_hysteresis_inverse(2, anchor0=0.1, side0=1.0), [0.1, 0.1, 1.0, 1.0]),
        "kalman_filter": (blocks.kalman_filter(control.c2d(P, 0.1), 1e-4, 1e-4), None),
        "ldu_controller": (ldu_adaptive_controller(interactor(P, a=0.5), 5, [1.0, 1.0]), None),
    }


@pytest.mark.parametrize("name", list(memory_blocks()))
def test_library_memory_blocks_are_adaptive_systems_with_their_x0(name):
    block, x0 = memory_blocks()[name]
    assert isinstance(block, AdaptiveIOSystem)
    assert block.nstates > 0 and block.x0.shape == (block.nstates,)
    assert np.all(np.isfinite(block.x0))
    np.testing.assert_array_equal(initial_state(block), block.x0)
    if x0 is not None:
        np.testing.assert_array_equal(block.x0, x0)
