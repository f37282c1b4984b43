"""Scenario ``aircraft-mrac-campaign``: improvement ratios over sampled plants and actuators."""

import json

import numpy as np
import pytest

from adaptctl.scenarios import aircraft_mrac_campaign as camp
from adaptctl.scenarios import scenarios


def test_draws_are_seeded_and_within_the_documented_ranges():
    a = [camp.draw(np.random.default_rng(5)) for _ in range(3)]
    b = [camp.draw(np.random.default_rng(5)) for _ in range(3)]
    assert a == b
    rng = np.random.default_rng(1)
    for _ in range(30):
        d = camp.draw(rng)
        assert 0 <= d["model_error"] <= 0.4 and 0.02 <= d["width"] <= 0.08
        assert d["nonlinearity"] in camp.KINDS
        if d["nonlinearity"] == "hysteresis":
            assert all(mt < m for mt, m in zip(d["truth"]["mt"], d["truth"]["m"], strict=True))


def test_small_campaign_reports_the_ratio_distribution(tmp_path):
    assert "aircraft-mrac-campaign" in scenarios()
    res = camp.run(t_final=10.0, samples=2, seed=3)
    m = res.metrics
    assert m["samples"] == 2 and m["succeeded"] + len(m["failures"]) == 2
    for k in camp.RATIOS:
        st = m["ratios"][k]
        assert st["worst"] <= st["p5"] <= st["median"]
        assert set(st["worst_params"]) >= {"model_error", "nonlinearity", "width", "truth"}
    json.dumps(m)
    paths = res.plot(tmp_path)
    assert paths and all(p.exists() for p in paths)


def test_failed_samples_keep_their_parameters(monkeypatch):
    real = camp.build

    def broken(params):
        if params["sample"] == 1 and params["design"] == "adaptive_inverse":
            raise RuntimeError("solver exploded")
        return real(params)

    monkeypatch.setattr(camp, "build", broken)
    m = camp.run(t_final=2.0, samples=2, seed=0).metrics
    assert m["succeeded"] == 1 and len(m["failures"]) == 1
    assert "solver exploded" in m["failures"][0]["errors"][0]
    assert m["failures"][0]["params"]["nonlinearity"] in camp.KINDS


def test_a_diverged_baseline_is_counted(monkeypatch):
    """Dead-zone at model error 0.4, plant seed 0: the fixed nominal design diverges (its
    ratio then measures the divergence); the campaign counts it, the adaptive designs stay
    bounded."""
    def diverging(rng):
        return {"model_error": 0.4, "plant_seed": 0, "nonlinearity": "deadzone",
                "width": 0.05, "truth": {}, "amplitude": 0.06, "frequency_scale": 1.0}

    monkeypatch.setattr(camp, "draw", diverging)
    res = camp.run(t_final=120.0, samples=1, seed=0)
    m = res.metrics
    assert m["succeeded"] == 1
    assert m["ratios"]["fixed_nominal"]["baseline_unbounded"] == 1
    assert m["ratios"]["no_inverse"]["baseline_unbounded"] == 0
    assert "fixed_nominal unbounded in 1 samples" in res.summary


def test_bad_sample_count():
    with pytest.raises(ValueError, match="samples must be a positive integer"):
        camp.run(samples=0)
