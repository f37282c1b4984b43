"""Signal sources: arrays for input_output_response and source systems for interconnect."""

import control
import numpy as np
import pytest

from adaptctl import blocks


def test_step_response_matches_python_control():
    G = control.tf([2.0], [1.0, 3.0, 2.0])
    t = np.linspace(0, 8, 401)
    ours = control.forced_response(G, t, blocks.step(t)).outputs
    ref = control.step_response(G, t).outputs
    np.testing.assert_allclose(ours, ref, atol=1e-10)


def test_vector_parameters_give_channel_rows():
    t = np.linspace(0, 10, 1001)
    s = blocks.sine(t, amplitude=[1.0, 0.5], frequency=[1.0, 3.0], phase=[0.0, np.pi / 2],
                    offset=[0.0, 1.0])
    assert s.shape == (2, t.size)
    np.testing.assert_allclose(s[1], 1.0 + 0.5 * np.cos(3.0 * t), atol=1e-12)
    st = blocks.step(t, amplitude=[1.0, 2.0], t0=[1.0, 5.0])
    assert st.shape == (2, t.size)
    np.testing.assert_array_equal(st[1, t < 5.0], 0.0)
    np.testing.assert_array_equal(st[1, t >= 5.0], 2.0)
    assert blocks.step(3.0, amplitude=[1.0, 2.0], t0=[1.0, 5.0]).tolist() == [1.0, 0.0]


def test_periodic_pulse_duty_cycle_and_edges():
    t = np.arange(0.0, 100.0, 0.01)
    p = blocks.pulse(t, amplitude=3.0, t0=2.0, width=0.5, period=2.0, offset=-1.0)
    assert set(np.unique(p)) == {-1.0, 2.0}
    np.testing.assert_array_equal(p[t < 2.0], -1.0)
    duty = np.mean(p[t >= 2.0] == 2.0)
    assert duty == pytest.approx(0.25, abs=1e-3)
    single = blocks.pulse(t, t0=1.0, width=2.0)
    assert np.sum(single) * 0.01 == pytest.approx(2.0, abs=0.011)


@pytest.mark.parametrize("dt", [0, 0.05])
def test_source_system_drives_a_diagram_by_name(dt):
    ref = blocks.source(lambda t: blocks.sine(t, amplitude=[1.0, 2.0], frequency=0.7),
                        ["r[0]", "r[1]"], dt=dt, name="ref")
    gain = control.NonlinearIOSystem(None, lambda t, x, u, p: 3.0 * u, inputs=["r[0]", "r[1]"],
                                     outputs=["y[0]", "y[1]"], dt=dt, name="gain")
    loop = control.interconnect([ref, gain], inplist=[], outlist=["gain.y[0]", "gain.y[1]"])
    t = np.arange(0, 5, 0.05)
    resp = control.input_output_response(loop, t, np.zeros((0, t.size)))
    np.testing.assert_allclose(resp.outputs, 3.0 * blocks.sine(t, [1.0, 2.0], 0.7), atol=1e-12)


def test_bad_source_parameters_raise():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="width"):
        blocks.pulse(t, width=0.0)
    with pytest.raises(ValueError, match="period"):
        blocks.pulse(t, width=1.0, period=0.5)
    with pytest.raises(ValueError, match="inconsistent lengths"):
        blocks.sine(t, amplitude=[1.0, 2.0], frequency=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="amplitude must be finite"):
        blocks.step(t, amplitude=np.inf)
    with pytest.raises(ValueError, match="timepts"):
        blocks.step(np.ones((2, 2)))
    with pytest.raises(ValueError, match="2 outputs"):
        blocks.source(lambda t: 1.0, ["a", "b"])
