"""Batch Monte Carlo: reproducibility across executors, failure reporting, Dask."""

from concurrent.futures import ThreadPoolExecutor

import control
import distributed
import numpy as np
import pytest
from scipy import stats

from adaptctl.analysis.simulation import MonteCarloResult, SerialExecutor, monte_carlo

T = np.linspace(0, 2, 21)


def first_order(params):
    """x' = -a x + sat_dz(1): a first-order plant behind a dead-zone with break point br."""
    plant = control.ss([[-params["a"]]], [[1.0]], [[1.0]], 0, inputs="u", outputs="y",
                       name="plant")
    br = params["br"]
    dz = control.nlsys(None, lambda t, x, u, p: np.where(u > br, u - br, 0.0),
                       inputs="v", outputs="u", name="dz")
    return control.interconnect([plant, dz], inplist="v", outlist="y", name="loop")


def closed_form(a, br, t, x0=0.0):
    g = 1.0 - br                                   # constant input 1 through the dead-zone
    return x0 * np.exp(-a * t) + g * (1 - np.exp(-a * t)) / a


def random_start(params, rng):
    """A build that uses the sample's own generator (random initial condition)."""
    return {"sys": first_order(params), "X0": [rng.normal()], "timepts": T, "inputs": 1.0}


def fragile(params):
    if params["a"] > 1.9:
        raise ValueError(f"a={params['a']} outside the model's range")
    return first_order(params)


SPEC = {"a": stats.uniform(0.5, 1.5), "br": stats.uniform(0.0, 0.3)}


def final_value(response):
    return float(np.atleast_1d(response.outputs)[-1])


def assert_same(r1: MonteCarloResult, r2: MonteCarloResult):
    assert len(r1) == len(r2)
    for s1, s2 in zip(r1, r2, strict=True):
        assert s1.index == s2.index and s1.success == s2.success
        assert s1.params == s2.params
        np.testing.assert_array_equal(s1.response.outputs, s2.response.outputs)
        np.testing.assert_array_equal(s1.response.states, s2.response.states)


def test_samples_match_the_closed_form_solution():
    res = monte_carlo(first_order, SPEC, T, 1.0, n_samples=6, seed=3,
                      executor=SerialExecutor(), solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
    assert len(res.successes) == 6 and res.failures == []
    for s in res:
        np.testing.assert_allclose(s.response.outputs, closed_form(s.params["a"],
                                                                     s.params["br"], T),
                                   rtol=1e-7, atol=1e-10)
    assert res.outputs().shape == (6, 1, T.size)
    assert 0.5 <= res.parameter("a").min() and res.parameter("a").max() <= 2.0


def test_reproducible_from_the_seed_whatever_the_executor():
    serial = monte_carlo(random_start, SPEC, n_samples=6, seed=11, executor=SerialExecutor())
    with ThreadPoolExecutor(2) as pool:
        threads = monte_carlo(random_start, SPEC, n_samples=6, seed=11, executor=pool)
    processes = monte_carlo(random_start, SPEC, n_samples=6, seed=11, max_workers=2)
    chunked = monte_carlo(random_start, SPEC, n_samples=6, seed=11, max_workers=2,
                          chunksize=4)
    assert_same(serial, threads)
    assert_same(serial, processes)
    assert_same(serial, chunked)
    again = monte_carlo(random_start, SPEC, n_samples=6, seed=serial.seed,
                        executor=SerialExecutor())
    assert_same(serial, again)
    other = monte_carlo(random_start, SPEC, n_samples=6, seed=12, executor=SerialExecutor())
    assert not np.array_equal(other.parameter("a"), serial.parameter("a"))
    # each sample has its own stream: distinct random initial states
    x0 = [s.response.states[0, 0] for s in serial]
    assert len(set(x0)) == len(x0)
    fresh = monte_carlo(first_order, SPEC, T, 1.0, n_samples=2, executor=SerialExecutor())
    assert isinstance(fresh.seed, int)


def test_dask_local_cluster_executor_gives_the_same_results():
    serial = monte_carlo(first_order, SPEC, T, 1.0, n_samples=4, seed=5,
                         executor=SerialExecutor())
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        res = monte_carlo(first_order, SPEC, T, 1.0, n_samples=4, seed=5,
                          executor=client.get_executor())
    assert_same(serial, res)


def test_failing_samples_are_reported_with_their_parameters():
    samples = [{"a": 1.0, "br": 0.1}, {"a": -3.0, "br": 0.0}, {"a": 1.95, "br": 0.1},
               {"a": 2.0, "br": 0.1}]
    res = monte_carlo(fragile, samples, T, 1.0, executor=SerialExecutor(),
                      divergence_bound=50.0)
    assert len(res) == 4
    ok, diverged, raised, raised_too = res.samples
    assert ok.success and ok.error is None
    assert not diverged.success and diverged.params == {"a": -3.0, "br": 0.0}
    assert "diverged" in diverged.error
    assert diverged.response.time[-1] < T[-1]            # stopped where it left the bound
    assert np.max(np.abs(diverged.response.states)) <= 50.0 * (1 + 1e-6)
    assert not raised.success and "a=1.95 outside the model's range" in raised.error
    assert raised.params["a"] == 1.95 and raised.response is None
    assert [s.index for s in res.failures] == [1, 2, 3]


def test_a_user_event_stop_is_not_called_divergence():
    def reaches(t, x):
        return x[0] - 0.3
    reaches.terminal = True
    res = monte_carlo(first_order, [{"a": 1.0, "br": 0.0}], T, 1.0, executor=SerialExecutor(),
                      divergence_bound=50.0, solve_ivp_kwargs={"events": reaches})
    assert not res[0].success and res[0].error.startswith("stopped at")


def test_unbounded_divergence_without_a_bound_is_still_a_failure():
    def blowup(params):
        return control.nlsys(lambda t, x, u, p: x ** 2, None, inputs=0, states=["x"],
                             outputs=["x"], name="blowup")
    res = monte_carlo(blowup, [{"x0": 1.0}], T, np.zeros((0, T.size)), [1.0],
                      executor=SerialExecutor())
    assert not res[0].success and "solve_ivp failed" in res[0].error


def test_metric_only_campaign_and_sampler_callable():
    def sampler(rng):
        return {"a": float(rng.uniform(1, 2)), "br": 0.0}
    res = monte_carlo(first_order, sampler, T, 1.0, n_samples=5, seed=2,
                      executor=SerialExecutor(), metric=final_value, keep_response=False,
                      solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
    assert all(s.response is None for s in res)
    for s in res:
        assert s.metrics == pytest.approx(closed_form(s.params["a"], 0.0, T[-1]), rel=1e-7)
    assert res.throughput > 0


def test_python_control_simulator_gives_the_same_campaign():
    tight = dict(rtol=1e-10, atol=1e-12)
    fast = monte_carlo(first_order, SPEC, T, 1.0, n_samples=3, seed=9,
                       executor=SerialExecutor(), solve_ivp_kwargs=tight)
    ref = monte_carlo(first_order, SPEC, T, 1.0, n_samples=3, seed=9,
                      executor=SerialExecutor(), solve_ivp_kwargs=tight,
                      simulator=control.input_output_response)
    np.testing.assert_allclose(fast.outputs(), ref.outputs(), rtol=1e-6)


@pytest.mark.parametrize("kwargs, match", [
    (dict(samples=SPEC), "n_samples must be a positive integer"),
    (dict(samples=SPEC, n_samples=0), "n_samples must be a positive integer"),
    (dict(samples=[{"a": 1.0}, 3]), "sample 1 must be a mapping"),
    (dict(samples=[]), "samples is empty"),
    (dict(samples=[{"a": 1.0}], n_samples=2), "disagrees"),
    (dict(samples=42), "samples must be"),
    (dict(samples=[{"a": 1.0}], executor="pool"), "concurrent.futures.Executor"),
    (dict(samples=[{"a": 1.0}], divergence_bound=-1.0), "divergence_bound"),
    (dict(samples=[{"a": 1.0}], max_workers=0), "max_workers"),
    (dict(samples=[{"a": 1.0}], chunksize=0), "chunksize"),
])
def test_bad_campaigns_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        monte_carlo(first_order, timepts=T, **kwargs)


def test_unpicklable_build_is_refused_for_local_processes():
    with pytest.raises(ValueError, match="picklable"):
        monte_carlo(lambda p: first_order(p), [{"a": 1.0, "br": 0.0}], T, 1.0)


def test_missing_time_points_are_reported():
    res = monte_carlo(first_order, [{"a": 1.0, "br": 0.0}], executor=SerialExecutor())
    assert not res[0].success and "no time points" in res[0].error
