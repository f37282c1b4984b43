"""The worst-case L2 family and the reduced linearisation of an adaptive loop."""

import control
import numpy as np
import pytest
import scipy.signal

from adaptctl.analysis import l2_gain, simulate
from adaptctl.mrac.disturbance_decoupling.evidence import (
    CHIRP_BAND,
    disturbance_family,
    reduced_linearization,
    worst_direction_signal,
)

T = np.linspace(0.0, 20.0, 4001)


def test_family_members_have_their_documented_shape():
    fam = disturbance_family(T, [1.0, 0.5], seed=3)
    assert set(fam) == {"chirp", "steps", "noise"}
    for d in fam.values():
        assert d.shape == (2, T.size)
        np.testing.assert_allclose(d[1], 0.5 * d[0])     # channel weights
    # the chirp's instantaneous frequency (phase rate) sweeps the band logarithmically
    phase = np.unwrap(np.angle(scipy.signal.hilbert(fam["chirp"][0])))
    rate = np.gradient(phase, T)
    mid = slice(400, -400)
    assert CHIRP_BAND[0] * 0.8 < np.median(rate[mid][:50]) < 1.0
    assert 10.0 < np.median(rate[mid][-50:]) < CHIRP_BAND[1] * 1.05
    # steps: +A, then -A, then zero
    assert set(np.unique(fam["steps"][0])) == {-1.0, 0.0, 1.0}
    assert fam["steps"][0, -1] == 0.0
    # noise: seeded (reproducible), unit RMS, little power above the band
    again = disturbance_family(T, [1.0, 0.5], seed=3)["noise"]
    np.testing.assert_array_equal(again, fam["noise"])
    assert not np.array_equal(disturbance_family(T, [1.0, 0.5], seed=4)["noise"], again)
    freq, power = scipy.signal.periodogram(fam["noise"][0], fs=1 / (T[1] - T[0]), window="hann")
    omega = 2 * np.pi * freq
    assert power[omega > 3 * CHIRP_BAND[1]].sum() < 1e-3 * power.sum()
    with pytest.raises(ValueError, match="band must satisfy"):
        disturbance_family(T, [1.0], band=(1.0, 0.5))


def test_worst_direction_attains_the_peak_singular_value():
    """For a stable LTI system the worst-direction sinusoid's L2 ratio approaches ||G||_inf."""
    G = control.ss([[-0.5, 2.0], [-2.0, -0.5]], [[1.0, 0.3], [0.0, 1.0]], [[1.0, 0.0], [0.5, 1.0]],
                   np.zeros((2, 2)))
    norm, omega = control.linfnorm(G)
    t = np.linspace(0.0, 60.0, 3001)
    d = worst_direction_signal(G, omega, t, 1.0)
    res = simulate(G, t, d, rtol=1e-8, atol=1e-10)
    ratio = l2_gain(t, d, res.outputs)
    assert 0.9 * norm < ratio <= norm * (1 + 1e-6)
    # any other direction at that frequency does worse
    other = np.vstack([np.sin(omega * t), np.zeros_like(t)])
    assert l2_gain(t, other, simulate(G, t, other, rtol=1e-8, atol=1e-10).outputs) < ratio


def test_reduction_drops_only_the_equilibrium_modes():
    """An integrator whose state never reaches the output is removed; the rest is kept."""
    def upd(t, x, u, p):
        return [-x[0] + x[1] + u[0], -x[1] - x[0], x[0]]  # x[2] integrates but is not seen

    sys = control.nlsys(upd, lambda t, x, u, p: x[:1], states=3, inputs=1, outputs=["y"],
                        name="demo")
    lin = reduced_linearization(sys, [0.0, 0.0, 5.0])
    full = control.linearize(sys, [0.0, 0.0, 5.0], [0.0])
    assert lin.nstates == 2
    for w in (0.1, 1.0, 10.0):
        np.testing.assert_allclose(lin(1j * w), full(1j * w), rtol=1e-9)
    with pytest.raises(ValueError, match="not an equilibrium"):
        reduced_linearization(sys, [1.0, 0.0, 0.0])
