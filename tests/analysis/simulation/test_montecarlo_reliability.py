"""Monte Carlo campaigns that lose nothing: sys.exit, timeouts, dying or orphaned workers, seeds."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import control
import dask
import distributed
import numpy as np
import pytest
from scipy import stats

from adaptctl.analysis.simulation import SerialExecutor, monte_carlo, montecarlo

T = np.linspace(0.0, 1.0, 11)
#: Dask worker address of each sample's first run, by its parameter ``a``.
WHERE: dict[float, str] = {}
ROOT = Path(__file__).resolve().parents[3]


def lag(params, rng=None):
    """dx/dt = -a x + 1 from a random x(0) when the sample has a generator."""
    if params.get("exit"):
        sys.exit(3)
    if params.get("sleep"):
        time.sleep(params["sleep"])
    if params.get("deaf"):                      # a hang that no alarm can interrupt
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGALRM})
        time.sleep(params["deaf"])
    if params.get("die"):
        os._exit(7)
    if params.get("on_dask"):                   # where the sample ran (threads of one process)
        WHERE.setdefault(params["a"], distributed.get_worker().address)
    if params.get("close_worker"):              # its Dask worker goes away mid-sample
        worker = distributed.get_worker()
        worker.loop.add_callback(worker.close)
        time.sleep(0.5)
    sys_ = control.ss([[-params["a"]]], [[1.0]], [[1.0]], 0, name="lag")
    x0 = [0.0] if rng is None else [rng.normal()]
    return {"sys": sys_, "X0": x0}


def closed_form(a, x0, t):
    return x0 * np.exp(-a * t) + (1.0 - np.exp(-a * t)) / a


def samples(n=6, **special):
    out = [{"a": 1.0 + k} for k in range(n)]
    for index, flag in special.items():
        out[int(index[1:])].update(flag)
    return out


def assert_good(sample, tol=3e-3):   # solve_ivp defaults: rtol 1e-3
    assert sample.success, sample.error
    x0 = sample.response.states[0, 0]
    np.testing.assert_allclose(sample.response.outputs, closed_form(sample.params["a"], x0, T),
                               atol=tol)


@pytest.mark.parametrize("executor", ["serial", "processes"])
def test_sys_exit_in_one_sample_fails_only_that_sample(executor):
    # the defect: SystemExit is no Exception, and it lost every result
    kwargs = {"executor": SerialExecutor()} if executor == "serial" else {"max_workers": 2}
    res = monte_carlo(lag, samples(4, s1={"exit": True}), T, 1.0, **kwargs)
    assert [s.success for s in res] == [True, False, True, True]
    assert res[1].error == "SystemExit: the sample called sys.exit(3)"
    assert res[1].params == {"a": 2.0, "exit": True}
    for s in res.successes:
        assert_good(s)


@pytest.mark.parametrize("executor", ["serial", "processes"])
def test_a_sleeping_sample_times_out_with_its_parameters(executor):
    kwargs = {"executor": SerialExecutor()} if executor == "serial" else {"max_workers": 2}
    res = monte_carlo(lag, samples(4, s2={"sleep": 600}), T, 1.0, timeout=0.5, **kwargs)
    assert [s.success for s in res] == [True, True, False, True]
    assert res.timed_out == [res[2]]
    assert res[2].error == "timed out after 0.5 s (per-sample timeout)"
    assert res[2].params == {"a": 3.0, "sleep": 600}
    for s in res.successes:
        assert_good(s)


def test_a_stalling_simulation_times_out_on_threads():
    # no alarm on a thread: the simulator's own wall-clock budget stops the integration
    stiff = control.ss([[-1e6]], [[1e6]], [[1.0]], [[0.0]], name="stiff")
    res = monte_carlo(lambda p: stiff if p["stiff"] else lag(p)["sys"],
                      [{"a": 1.0, "stiff": False}, {"a": 1.0, "stiff": True}],
                      np.linspace(0.0, 100.0, 11), 1.0, executor=_threads(), timeout=0.3)
    assert res[0].success and not res[1].success
    assert res[1].error.startswith("timed out after 0.3 s") and "wall-clock budget" in \
        res[1].error


def _threads():
    from concurrent.futures import ThreadPoolExecutor

    return ThreadPoolExecutor(1)


def test_a_hang_that_ignores_the_alarm_is_ended_by_the_campaign(monkeypatch):
    monkeypatch.setattr(montecarlo, "_GRACE", 0.5)
    res = monte_carlo(lag, samples(3, s0={"deaf": 600}), T, 1.0, max_workers=1, timeout=0.5)
    assert [s.success for s in res] == [False, True, True]
    assert res[0].error.startswith("timed out: no result within 1 s") and \
        "the worker was stopped" in res[0].error
    assert res.timed_out == [res[0]] and res[0].params["deaf"] == 600
    for s in res.successes:
        assert_good(s)


def test_a_dying_worker_process_costs_only_its_samples():
    res = monte_carlo(lag, samples(6, s2={"die": True}), T, 1.0, max_workers=2)
    assert [s.success for s in res] == [True, True, False, True, True, True]
    assert res[2].error == "worker failed: its process died while running this sample"
    assert res[2].params == {"a": 3.0, "die": True}
    for s in res.successes:
        assert_good(s)


def test_a_spawned_seed_sequence_is_reproduced_by_result_seed():
    # the defect: result.seed kept only the entropy, and the spawn key was lost
    spec = {"a": stats.uniform(1.0, 2.0)}
    spawned = np.random.SeedSequence(5).spawn(2)[1]
    first = monte_carlo(lag, spec, T, 1.0, n_samples=4, seed=spawned, executor=SerialExecutor())
    again = monte_carlo(lag, spec, T, 1.0, n_samples=4, seed=first.seed,
                        executor=SerialExecutor())
    np.testing.assert_array_equal(first.parameter("a"), again.parameter("a"))
    np.testing.assert_array_equal(first.outputs(), again.outputs())
    # the draws do depend on the spawn key: the bare entropy gives other ones
    bare = monte_carlo(lag, spec, T, 1.0, n_samples=4, seed=5, executor=SerialExecutor())
    assert not np.array_equal(bare.parameter("a"), first.parameter("a"))
    assert bare.seed == 5                     # an unspawned seed stays a plain integer
    for s in first:
        assert_good(s)


@pytest.fixture(scope="module")
def dask_client():
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0}), \
            distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                     dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        yield client


def test_same_seed_same_results_on_serial_processes_and_dask(dask_client):
    spec = {"a": stats.uniform(1.0, 2.0)}
    runs = [monte_carlo(lag, spec, T, 1.0, n_samples=4, seed=21, **kwargs)
            for kwargs in ({"executor": SerialExecutor()}, {"max_workers": 2},
                           {"executor": dask_client.get_executor()})]
    for other in runs[1:]:
        np.testing.assert_array_equal(runs[0].parameter("a"), other.parameter("a"))
        for s0, s1 in zip(runs[0], other, strict=True):
            np.testing.assert_array_equal(s0.response.states, s1.response.states)
            np.testing.assert_array_equal(s0.response.outputs, s1.response.outputs)
    x0 = [s.response.states[0, 0] for s in runs[0]]
    assert len(set(x0)) == 4                  # each sample drew its own initial state


def test_a_dask_worker_that_dies_costs_only_its_samples(dask_client):
    serial = monte_carlo(lag, samples(8), T, 1.0, executor=SerialExecutor(), seed=4)
    WHERE.clear()
    spec = [dict(s, on_dask=True) for s in samples(8, s2={"close_worker": True})]
    res = monte_carlo(lag, spec, T, 1.0, executor=dask_client.get_executor(), seed=4)
    dead = WHERE[3.0]                         # the worker of sample 2 (a = 3)
    failed = {s.index for s in res.failures}
    assert 2 in failed
    # a sample that ran on the surviving worker is never lost: the lost ones ran on the dead
    # worker (which held their results) or were waiting in its queue, never started
    survived = {k for k, s in enumerate(spec) if WHERE.get(s["a"]) not in (None, dead)}
    assert not failed & survived and len(failed) <= 3
    for s in res.failures:                    # ... and each is reported with its parameters
        assert s.error.startswith("worker failed: ") and s.params == spec[s.index]
    assert len(res.successes) >= 4
    for s in res.successes:
        np.testing.assert_array_equal(s.response.outputs, serial[s.index].response.outputs)


_ORPHAN_SCRIPT = textwrap.dedent("""
    import os, sys, time
    import numpy as np, control
    from adaptctl.analysis.simulation import monte_carlo

    def build(p):
        with open(os.path.join(sys.argv[1], f"{os.getpid()}.pid"), "w") as f:
            f.write("running")
        time.sleep(600)
        return control.ss([[-1.0]], [[1.0]], [[1.0]], 0)

    if __name__ == "__main__":
        monte_carlo(build, [{"a": 1.0}, {"a": 2.0}], [0.0, 1.0], max_workers=2)
""")


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")             # a zombie has ended


def _watched_sleep(parent: int) -> None:
    montecarlo._watch_parent(parent)
    time.sleep(600)


def test_a_worker_ends_when_its_campaign_process_is_gone():
    # the short version of the test below: the watch sees a parent that is not its own
    import multiprocessing

    proc = multiprocessing.get_context("fork").Process(target=_watched_sleep, args=(1,))
    proc.start()
    proc.join(timeout=30)
    if proc.is_alive():
        proc.kill()
    assert proc.exitcode == 1


@pytest.mark.slow
def test_workers_end_when_the_campaign_process_is_killed(tmp_path):
    # slow only for the start of a fresh interpreter importing the library
    script = tmp_path / "campaign.py"
    script.write_text(_ORPHAN_SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script), str(tmp_path)], cwd=ROOT,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        deadline = time.monotonic() + 60
        while len(list(tmp_path.glob("*.pid"))) < 2:
            assert time.monotonic() < deadline, "the workers never started"
            assert proc.poll() is None, "the campaign ended early"
            time.sleep(0.05)
        workers = [int(p.stem) for p in tmp_path.glob("*.pid")]
        assert all(_alive(pid) for pid in workers)
    finally:
        proc.kill()
        proc.wait()
    deadline = time.monotonic() + 30
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = [pid for pid in workers if _alive(pid)]
    for pid in left:                           # do not leave them behind if the test fails
        os.kill(pid, signal.SIGKILL)
    assert not left, f"orphaned workers {left}"


def test_bad_timeout_is_refused():
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="timeout must be a positive finite"):
            monte_carlo(lag, samples(1), T, 1.0, executor=SerialExecutor(), timeout=bad)
