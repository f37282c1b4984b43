"""``dae-add``: the pendulum DAE through design_add, checked against the theory's claims."""

from __future__ import annotations

import io
import json
from contextlib import redirect_stdout

import numpy as np
import pytest
import sympy as sp

from adaptctl.analysis import l2_gain
from adaptctl.analysis.dae import differential_index, regularize
from adaptctl.cli import main
from adaptctl.scenarios import scenarios
from adaptctl.scenarios.dae_add import (
    LENGTH,
    REFERENCE,
    THETA,
    THETA_HAT0,
    _consistent,
    _run_dae,
    burst,
    design,
    disturbance_family,
    pendulum_dae,
    run,
)


def test_registered():
    assert "dae-add" in scenarios()


def test_the_plant_is_an_index_3_constrained_pendulum():
    dae = pendulum_dae()
    assert differential_index(dae) == 3
    px, py, vx, vy = dae.x
    hidden = list(regularize(dae).hidden_constraints)
    assert sp.expand(hidden[0] - (px**2 + py**2 - LENGTH**2)) == 0
    assert sp.expand(hidden[1] - 2 * (px * vx + py * vy)) == 0


def test_entries_in_zeta_match_the_hand_derivation():
    # on the manifold the rod force is lam = |v|^2 - g py + px w (unit length, unit mass),
    # so vx'' picks up theta^T (-vx, px py) and (1 - px^2) w, py = -sqrt(1 - px^2)
    d = design()
    z1, z2 = d.standardized.state_symbols
    phi, psi = d.standardized.phi[0][1], d.standardized.psi[0][1]
    got = sp.lambdify((z1, z2), [phi[0], phi[1], psi[0]])
    for a in np.linspace(-0.95, 0.95, 7):
        for b in (-1.0, 0.5):
            np.testing.assert_allclose(
                got(a, b), [-b, -a * np.sqrt(1 - a**2), 1 - a**2], rtol=1e-12, atol=1e-14)


def test_disturbance_family_is_as_documented():
    t = np.linspace(0.0, 20.0, 2001)
    fam = disturbance_family(t, omega_peak=0.0)
    assert "sine_peak" not in fam
    assert np.sqrt(np.mean(fam["noise"] ** 2)) == pytest.approx(0.5)
    spectrum = np.abs(np.fft.rfft(fam["noise"]))
    omega = 2 * np.pi * np.fft.rfftfreq(t.size, t[1] - t[0])
    assert spectrum[omega > 20.0].max() < 0.05 * spectrum.max()      # band-limited, 5 rad/s
    assert np.abs(fam["chirp"]).max() == pytest.approx(0.5, rel=1e-3)
    assert fam["step"][t < 0.5].max() == 0.0 and fam["step"][t >= 0.5].min() == 0.5


def test_zero_storage_step_stays_below_gamma():
    d = design()
    t = np.linspace(0.0, 1.0, 101)
    w = np.where(t >= 0.1, 0.5, 0.0)
    resp = _run_dae(d, t, w, _consistent(d, REFERENCE), np.array(THETA))
    assert 0.0 < l2_gain(t, w, resp.outputs[0] - REFERENCE) <= d.gamma


def test_dissipation_from_the_hanging_start_holds_pointwise():
    d = design()
    t = np.linspace(0.0, 1.0, 101)
    w = burst(t, window=(0.2, 0.8))
    x0 = _consistent(d, 0.0)
    resp = _run_dae(d, t, w, x0, np.array(THETA_HAT0))
    n = d.dae.n
    V = np.array([d.storage(s[:n], s[n:], THETA, REFERENCE) for s in resp.states.T])
    from scipy.integrate import cumulative_trapezoid

    e = resp.outputs[0] - REFERENCE
    running = (d.gamma**2 * cumulative_trapezoid(w**2, t, initial=0.0) + V[0] - V
               - cumulative_trapezoid(e**2, t, initial=0.0))
    assert running.min() >= -1e-6
    assert V[-1] < V[0]


@pytest.mark.slow
def test_full_run_reports_the_evidence():
    res = run()
    m = res.metrics
    assert m["index"] == 3 and m["characteristic_numbers"] == [2]
    assert m["l2_gain"] <= m["gamma"] and m["l2_gain_linearized"] <= m["gamma"]
    assert m["l2_gain"] == max(m["l2_gains"].values())
    assert set(m["l2_gains"]) >= {"sine_0.5", "sine_3", "chirp", "step", "noise"}
    assert m["dissipation"]["slack"] >= 0.0 and m["dissipation"]["min_running_slack"] >= -1e-6
    assert m["final_error"] < 1e-3
    assert m["max_constraint_drift"] < 1e-6
    assert m["max_output_difference_ode"] < 1e-5
    assert abs(m["theta_hat_final"][1] - THETA[1]) < 0.05


@pytest.mark.slow
def test_cli_json_and_plots(tmp_path):
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(["run", "dae-add", "--json", "--t-final", "2.5"]) == 0
    assert json.loads(out.getvalue())["scenario"] == "dae-add"
    paths = run(t_final=2.5).plot(tmp_path)
    assert [p.name for p in paths] == ["dae_add_response.png", "dae_add_l2.png"]
    assert all(p.stat().st_size > 0 for p in paths)
