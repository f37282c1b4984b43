"""Fixtures of the discrete-time output-tracking tests (normalisation, least squares)."""

import numpy as np
import pytest

from adaptctl.analysis import interactor
from adaptctl.blocks import adaptive_deadzone_inverse, deadzone
from adaptctl.mrac import closed_loop, ldu_parameters
from adaptctl.mrac.closed_loop import simulate_loop
from adaptctl.plants import aircraft_lateral

#: sampling time and true dead-zone slopes of the discrete 747 fixtures
DT = 0.1
MR, ML = np.array([0.8, 1.1]), np.array([1.2, 0.9])


@pytest.fixture(scope="module")
def plant():
    """``(Pd, xi, true, d0)``: the 747 sampled at ``DT``, its interactor, its matching
    parameters with a dead-zone inverse of slopes ``MR``, ``ML`` and the bounds ``2 |d*_i|``."""
    Pd = aircraft_lateral(outputs=("psi", "phi"), dt=DT)
    xi = interactor(Pd)
    th = np.array([[MR[i], 0.0, ML[i], 0.0] for i in range(2)])
    true = ldu_parameters(Pd, xi, theta_n=th)
    return Pd, xi, true, 2 * np.abs(true.d)


@pytest.fixture(scope="module")
def deadzone_loop_run(plant):
    """``run(ctrl) -> (xs, u)``: ``ctrl`` in closed loop with the ``plant`` fixture, its
    dead-zone without break points (``d_N = 0``) and an adaptive dead-zone inverse, 300
    samples of a small two-sine command; ``xs`` are the controller's states and ``u`` its
    inputs ``[e, x, r, omegaN, aN]`` along the run."""
    Pd, xi = plant[:2]

    def run(ctrl):
        loop = closed_loop(Pd, ctrl, xi.reference_model(),
                           nonlinearity=deadzone(MR, ML, 0, 0, dt=DT),
                           inverse=adaptive_deadzone_inverse(2, dt=DT))
        T = np.arange(0, 300) * DT
        r = 0.0025 * np.vstack([np.sin(0.3 * T) + 0.4 * np.sin(0.7 * T), np.sin(0.2 * T + 1)])
        resp = simulate_loop(loop, T, r)
        off = sum(s.nstates for s in loop.syslist[:loop.syslist.index(ctrl)])
        return resp.states[off:off + ctrl.nstates], _controller_inputs(loop, resp, r)

    return run


def _controller_inputs(loop, resp, r):
    """``[e, x, r, omegaN, aN]`` of the controller along a response of a closed loop.

    The loop is one built by :func:`adaptctl.mrac.closed_loop`.
    """
    out = {lab: resp.outputs[i] for i, lab in enumerate(loop.output_labels)}
    blocks = {s.name: s for s in loop.syslist}
    n = blocks["plant"].nstates
    e = np.array([out["e[0]"], out["e[1]"]])
    inv = blocks["adaptive_deadzone_inverse"]
    inv_in = np.array([out[lab] for lab in inv.input_labels])
    inv_out = np.array([inv.output(0.0, [], inv_in[:, k]) for k in range(r.shape[1])]).T
    return np.vstack([e, resp.states[:n], r, inv_out[2:]])

