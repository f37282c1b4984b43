"""NaN and infinities through the laws of the backlash and hysteresis blocks, written once.

Regression: the numba kernels used to repeat the laws with comparisons that drop a NaN
(``min(max(NaN, lo), hi)`` written as ``x if x >= lo else lo`` gave ``lo``: a NaN memory came
out finite, and so did a NaN estimate below the projection floor, a NaN ``sign(ud - ud_mem)``
and a NaN inner-segment candidate of the hysteresis inverse), while the Python blocks, through
``np.minimum``/``np.maximum``/``np.sign``, kept it NaN. Now the blocks and their kernels call
one law; both must equal the vectorised oracle of the module, bit for bit on finite inputs and
NaN for NaN (``np.testing.assert_array_equal`` treats NaN as equal to NaN) with NaN or +-inf
in any state or input.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from adaptctl import blocks
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.blocks.backlash import _play, backlash_inverse_regressor, play
from adaptctl.blocks.hysteresis import (
    _memory,
    hysteresis_anchored_inverse_regressor,
    hysteresis_inverse_regressor,
    hysteresis_memory,
)

M = 2
TAU = 0.02
M_MIN = 0.05
TINY = float(np.finfo(float).tiny)
BL = dict(m=[0.85, 1.2], cr=[0.04, 0.3], cl=[-0.03, -0.5])
HY = dict(m=[0.9, 1.15], mt=[0.3, 0.25], cr=[0.04, 0.3], cl=[-0.03, -0.5])
SPECIALS = (np.nan, np.inf, -np.inf)

FACTORIES = {
    "backlash": lambda dt: blocks.backlash(**BL, dt=dt, tau=TAU),
    "backlash_inverse": lambda dt: blocks.backlash_inverse(**BL, dt=dt, tau=TAU),
    "adaptive_backlash_inverse": lambda dt: blocks.adaptive_backlash_inverse(
        M, m_min=M_MIN, dt=dt, tau=TAU),
    "hysteresis": lambda dt: blocks.hysteresis(**HY, dt=dt, tau=TAU),
    "hysteresis_inverse": lambda dt: blocks.hysteresis_inverse(**HY, dt=dt, tau=TAU),
    "adaptive_hysteresis_inverse": lambda dt: blocks.adaptive_hysteresis_inverse(
        M, m_min=M_MIN, dt=dt, tau=TAU),
}
CASES = [(kind, dt) for kind in FACTORIES for dt in (0, 0.05)]
SYSTEMS = {case: FACTORIES[case[0]](case[1]) for case in CASES}


def _params(table):
    return (np.array(table[k]) for k in table)


def _relax(new, x, dt):
    return new if dt else (new - x) / TAU


def oracle(kind, dt, x, u):
    """``(output, update)`` of a block from the vectorised functions of its module."""
    with np.errstate(invalid="ignore", over="ignore"):
        if kind == "backlash":
            m, cr, cl = _params(BL)
            new = play(u, x, m, cr, cl)
            return new, _relax(new, x, dt)
        if kind.endswith("backlash_inverse"):
            m, cr, cl = _params(BL)
            fixed = kind == "backlash_inverse"
            theta = np.stack([m, m * cr, m * cl], -1) if fixed else u[M:].reshape(M, 3)
            v, omega, a, _ = backlash_inverse_regressor(u[:M], x[:M], theta,
                                                        TINY if fixed else M_MIN,
                                                        x[M:] if dt else 0.0)
            y = v if fixed else np.concatenate((v, omega.reshape(-1), a))
            if not dt:
                return y, (u[:M] - x) / TAU
            sigma = np.sign(u[:M] - x[:M])
            return y, np.concatenate((u[:M], np.where(sigma == 0.0, x[M:], sigma)))
        m, mt, cr, cl = _params(HY)
        if kind == "hysteresis":
            new = hysteresis_memory(u, x, m, mt, cr, cl)
            return mt * u + new, _relax(new, x, dt)
        if kind == "hysteresis_inverse":
            theta = np.stack([m, m * cr, m * cl, mt], -1)
            v, _, _, q_hat = hysteresis_inverse_regressor(u, x, theta, TINY)
            return v, _relax(q_hat, x, dt)
        v, omega, a, anchor, side = hysteresis_anchored_inverse_regressor(
            u[:M], x[:M], x[M:], u[M:].reshape(M, 4), M_MIN)
        return (np.concatenate((v, omega.reshape(-1), a)),
                _relax(np.concatenate((anchor, side)), x, dt))


@pytest.fixture(scope="module")
def kernels():
    return {case: kernel_of(sys) for case, sys in SYSTEMS.items()}


def base_point(sys, rng, tie):
    """A finite state and input of ``sys``; ``tie`` puts ``ud`` in the backlash inverse memory."""
    x = rng.normal(scale=1.5, size=sys.nstates)
    u = rng.normal(scale=1.5, size=sys.ninputs)
    if "side[0]" in sys.state_labels:
        x[M:] = rng.choice([-1.0, 0.0, 1.0], size=M)
    if "lambda[0]" in sys.state_labels:
        x[M:] = rng.uniform(0.0, 1.0, size=M)
    if tie and "ud_mem[0]" in sys.state_labels:
        x[:M] = u[:M]
    return x, u


def special_points(sys, seed):
    """One NaN or +-inf at every state and input entry, on a tie and off it, then a few at once,
    and ``ud = ud_mem = +-inf``."""
    rng = np.random.default_rng(seed)
    n = sys.nstates + sys.ninputs
    for tie, at, value in itertools.product((False, True), range(n), SPECIALS):
        x, u = base_point(sys, rng, tie)
        xu = np.concatenate((x, u))
        xu[at] = value
        if tie and "ud_mem[0]" in sys.state_labels and sys.nstates <= at < sys.nstates + M:
            xu[at - sys.nstates] = value                    # keep the tie: ud = ud_mem = value
        yield xu[:sys.nstates], xu[sys.nstates:]
    for _ in range(40):
        x, u = base_point(sys, rng, rng.random() < 0.3)
        xu = np.concatenate((x, u))
        hit = rng.random(n) < 0.3
        xu[hit] = rng.choice(SPECIALS, size=int(hit.sum()))
        yield xu[:sys.nstates], xu[sys.nstates:]


def assert_same(got, want):
    np.testing.assert_array_equal(got, want)
    assert np.shape(got) == np.shape(want)


@pytest.mark.parametrize("case", CASES, ids=str)
def test_kernel_python_and_oracle_agree_on_nan_and_inf(kernels, case):
    sys, kernel = SYSTEMS[case], kernels[case]
    for x, u in special_points(sys, seed=len(sys.name) + int(100 * case[1])):
        y, dx = oracle(*case, x, u)
        assert_same(sys.outfcn(0.0, x, u, {}), y)
        assert_same(sys.updfcn(0.0, x, u, {}), dx)
        assert_same(kernel.output(0.0, x, u, kernel.params), y)
        assert_same(kernel.update(0.0, x, u, kernel.params), dx)
        out, nxt = np.full(sys.noutputs, 7.0), np.full(sys.nstates, 7.0)
        kernel.output_into(0.0, x, u, kernel.params, out, np.empty(kernel.work_size))
        kernel.update_into(0.0, x, u, kernel.params, nxt, np.empty(kernel.work_size))
        assert_same(out, y)
        assert_same(nxt, dx)


@pytest.mark.parametrize("case", CASES, ids=str)
def test_bit_for_bit_on_finite_inputs(kernels, case):
    sys, kernel = SYSTEMS[case], kernels[case]
    rng = np.random.default_rng(7)
    for k in range(200):
        x, u = base_point(sys, rng, tie=k % 4 == 0)
        if k % 5 == 0 and sys.ninputs > M:        # estimates below the projection floor
            u[M::3] = rng.uniform(-1.0, M_MIN, size=u[M::3].size)
        y, dx = oracle(*case, x, u)
        for got, want in ((sys.outfcn(0.0, x, u, {}), y), (sys.updfcn(0.0, x, u, {}), dx),
                          (kernel.output(0.0, x, u, kernel.params), y),
                          (kernel.update(0.0, x, u, kernel.params), dx)):
            assert got.tobytes() == np.asarray(want, dtype=float).tobytes()


def test_play_keeps_a_nan_memory():
    """The issue's example: the kernel's ``_play(x=NaN)`` was ``lo = m (v - cr) = 0.1``."""
    assert np.isnan(_play(np.nan, 0.2, 1.0, 0.1, -0.1))
    assert np.isnan(play(0.2, np.nan, 1.0, 0.1, -0.1))
    kernel = kernel_of(blocks.backlash(1.0, 0.1, -0.1, dt=1))
    for fn in (kernel.output, kernel.update):
        assert np.isnan(fn(0.0, np.array([np.nan]), np.array([0.2]), kernel.params)).all()
    assert np.isnan(_memory(np.nan, 0.2, 1.0, 0.5, 0.1, -0.1))


@pytest.mark.parametrize("dt", [0, 0.05])
def test_nan_state_or_input_gives_nan(kernels, dt):
    """NaN for NaN: a NaN memory, desired input or estimate makes ``v`` (and the model's output)
    NaN in its channel, in the Python block and in its kernel."""
    rng = np.random.default_rng(11)
    for kind in FACTORIES:
        sys, kernel = SYSTEMS[(kind, dt)], kernels[(kind, dt)]
        # every memory (the backlash inverse's ``side`` only at a tie, where it is read), every
        # input of channel 0 (``ud``/``v`` and its estimates)
        at = [j for j, s in enumerate(sys.state_labels) if s.endswith("[0]")
              and not s.startswith("side")]
        per_channel = (sys.ninputs - M) // M         # estimates per channel (adaptive inverses)
        channel0 = {"v[0]", "ud[0]"} | {f"thetaN[{k}]" for k in range(per_channel)}
        at += [sys.nstates + j for j, s in enumerate(sys.input_labels) if s in channel0]
        assert at
        for j in at:
            x, u = base_point(sys, rng, tie=False)
            xu = np.concatenate((x, u))
            xu[j] = np.nan
            x, u = xu[:sys.nstates], xu[sys.nstates:]
            for y in (sys.outfcn(0.0, x, u, {}), kernel.output(0.0, x, u, kernel.params)):
                assert np.isnan(y[0]), (kind, j)
                assert np.isfinite(y[1]), (kind, j)               # channel 1 is untouched
        if "side[0]" in sys.state_labels:
            x, u = base_point(sys, rng, tie=True)
            x[M] = np.nan
            assert np.isnan(sys.outfcn(0.0, x, u, {})[0])
            assert np.isnan(kernel.output(0.0, x, u, kernel.params)[0])
