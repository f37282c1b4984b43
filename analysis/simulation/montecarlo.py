"""Batch Monte Carlo simulation over sampled parameters, on any executor.

:func:`monte_carlo` draws every sample's parameters (and a per-sample random seed) in the
calling process from one :class:`numpy.random.SeedSequence`, then sends one task per sample to
a :class:`concurrent.futures.Executor`: local processes by default, or any other executor —
threads, :class:`SerialExecutor`, or a cluster through ``distributed.Client(...).get_executor()``.
Because nothing random happens on the workers except through the seed they are handed, the
results depend only on the seed, never on the executor or on the order of completion. A sample
that fails (an exception while building or simulating, a solver failure, a non-finite or
diverging trajectory, ``sys.exit()``, a per-sample timeout, a worker process that dies) is kept
in the results, with its parameters and the reason; the other samples are not affected.
"""

from __future__ import annotations

import inspect
import os
import pickle
import signal
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from adaptctl.analysis.errors import InvalidValueError, _SampleTimeout
from adaptctl.analysis.simulation.response import simulate
from adaptctl.analysis.simulation.systems import start_state

__all__ = ["MonteCarloResult", "SampleResult", "SerialExecutor", "monte_carlo"]


class SerialExecutor(Executor):
    """An executor that runs each task immediately in the calling thread.

    Useful as the serial reference of a campaign and for debugging.

    Examples
    --------
    >>> SerialExecutor().submit(pow, 2, 10).result()
    1024
    """

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: B036 - handed to the caller through the future
            future.set_exception(exc)
        return future


@dataclass
class SampleResult:
    """Outcome of one Monte Carlo sample.

    Attributes
    ----------
    index : int
        Position of the sample in the campaign.
    params : dict
        The sampled parameters given to ``build``.
    success : bool
        False if building or simulating failed, or the run diverged.
    response : control.TimeResponseData or None
        The simulation (None on failure before simulating, or if responses are not kept).
    metrics : object
        ``metric(response)`` when a metric was given and the run succeeded, else None.
    error : str or None
        Why the sample failed.
    elapsed : float
        Wall time of the sample on its worker, in seconds.
    """

    index: int
    params: dict
    success: bool
    response: control.TimeResponseData | None = None
    metrics: Any = None
    error: str | None = None
    elapsed: float = 0.0


@dataclass
class MonteCarloResult:
    """All samples of a campaign, in sample order.

    Attributes
    ----------
    samples : list of SampleResult
        One entry per sample, failures included.
    seed : int, sequence of int or numpy.random.SeedSequence
        The campaign's seed: the entropy of its :class:`numpy.random.SeedSequence`, or that
        sequence itself when it was spawned from another (a non-empty ``spawn_key``, which
        the entropy alone would lose); passing it back as ``seed`` reproduces the campaign.
    wall_time : float
        Wall time of the whole campaign, in seconds.

    Examples
    --------
    >>> import control
    >>> res = monte_carlo(lambda p: control.ss([[p["a"]]], [[1.0]], [[1.0]], 0),
    ...                   [{"a": -1.0}, {"a": 40.0}], [0.0, 1.0], 1.0,
    ...                   executor=SerialExecutor(), divergence_bound=1e3)
    >>> [s.success for s in res], res.failures[0].params
    ([True, False], {'a': 40.0})
    """

    samples: list[SampleResult]
    seed: Any
    wall_time: float = 0.0

    def __len__(self) -> int:
        return len(self.samples)

    def __iter__(self) -> Iterator[SampleResult]:
        return iter(self.samples)

    def __getitem__(self, index: int) -> SampleResult:
        return self.samples[index]

    @property
    def timed_out(self) -> list[SampleResult]:
        """The samples stopped by the per-sample timeout, each with its parameters."""
        return [s for s in self.samples if not s.success and s.error is not None
                and s.error.startswith("timed out")]

    @property
    def failures(self) -> list[SampleResult]:
        """The failed samples, each with its parameters and error."""
        return [s for s in self.samples if not s.success]

    @property
    def successes(self) -> list[SampleResult]:
        """The successful samples."""
        return [s for s in self.samples if s.success]

    @property
    def throughput(self) -> float:
        """Samples per second of wall time."""
        return len(self.samples) / self.wall_time if self.wall_time > 0 else float("inf")

    def parameter(self, name: str) -> np.ndarray:
        """Values of parameter ``name`` over all samples."""
        return np.array([s.params[name] for s in self.samples])

    def outputs(self) -> np.ndarray:
        """Outputs of the successful samples, shape ``(n_success, noutputs, ntimes)``."""
        kept = [s.response for s in self.successes if s.response is not None]
        if not kept:
            raise ValueError("no successful sample kept its response")
        return np.stack([np.atleast_2d(r.y) for r in kept])


# --------------------------------------------------------------------------------------------
# Sampling (in the calling process only)
# --------------------------------------------------------------------------------------------

def _draw(spec, rng: np.random.Generator, name: str):
    if hasattr(spec, "rvs"):
        value = spec.rvs(random_state=rng)
    elif callable(spec):
        value = spec(rng)
    else:
        value = spec
    value = np.asarray(value)
    return value.item() if value.ndim == 0 else value


def _parameter_samples(samples, n_samples: int | None, rng: np.random.Generator) -> list[dict]:
    if isinstance(samples, Mapping) or callable(samples):
        if n_samples is None or int(n_samples) != n_samples or n_samples < 1:
            raise InvalidValueError(
                "n_samples must be a positive integer when samples is a distribution "
                f"specification, got {n_samples!r}")
        if callable(samples) and not isinstance(samples, Mapping):
            out = []
            for i in range(int(n_samples)):
                drawn = samples(rng)
                if not isinstance(drawn, Mapping):
                    raise InvalidValueError(
                        f"the sampler must return a mapping of parameters, got "
                        f"{type(drawn).__name__} for sample {i}")
                out.append(dict(drawn))
            return out
        return [{name: _draw(spec, rng, name) for name, spec in samples.items()}
                for _ in range(int(n_samples))]
    if isinstance(samples, Sequence) and not isinstance(samples, (str, bytes)):
        if n_samples is not None and n_samples != len(samples):
            raise InvalidValueError(
                f"n_samples={n_samples} disagrees with the {len(samples)} samples given")
        out = []
        for i, s in enumerate(samples):
            if not isinstance(s, Mapping):
                raise InvalidValueError(f"sample {i} must be a mapping of parameters, got {s!r}")
            out.append(dict(s))
        if not out:
            raise InvalidValueError("samples is empty")
        return out
    raise InvalidValueError(
        "samples must be a sequence of parameter mappings, a mapping of distributions or a "
        f"callable rng -> mapping, got {type(samples).__name__}")


# --------------------------------------------------------------------------------------------
# One sample (runs on a worker)
# --------------------------------------------------------------------------------------------

def _takes_rng(build: Callable) -> bool:
    try:
        sig = inspect.signature(build)
    except (TypeError, ValueError):
        return False
    if "rng" in sig.parameters:
        return True
    positional = [p for p in sig.parameters.values()
                  if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    return len(positional) >= 2 or any(p.kind == p.VAR_POSITIONAL
                                       for p in sig.parameters.values())


def _problem(built, defaults: dict) -> dict:
    problem = dict(defaults)
    if isinstance(built, Mapping):
        unknown = set(built) - {"sys", "timepts", "inputs", "X0", "params", "solve_ivp_kwargs"}
        if unknown or "sys" not in built:
            raise InvalidValueError(
                "build must return a system or a mapping with keys sys, timepts, inputs, X0, "
                f"params, solve_ivp_kwargs; got keys {sorted(built)}")
        problem.update({k: v for k, v in built.items() if v is not None})
    else:
        problem["sys"] = built
    if problem.get("timepts") is None:
        raise InvalidValueError("no time points: pass timepts or return them from build")
    return problem


def _diverged_event(bound: float):
    """Terminal event ``max|x_i| = bound``; ``event.hit[0]`` records that it was reached."""
    hit = [False]

    def event(t, x):
        value = bound - np.max(np.abs(x))
        if value <= 0:
            hit[0] = True
        return value
    event.terminal = True
    event.direction = -1
    event.hit = hit
    return event


@contextmanager
def _alarm(timeout: float | None):
    """Interrupt the block after ``timeout`` seconds, where a signal can do it.

    ``SIGALRM`` reaches only the main thread of a process: samples on local processes and
    on :class:`SerialExecutor` in the main thread are interrupted (a ``time.sleep`` too); on
    threads (a thread pool, Dask workers) the campaign's own wait for the result is the limit.
    """
    usable = (timeout is not None and hasattr(signal, "setitimer")
              and threading.current_thread() is threading.main_thread())
    if not usable:
        yield
        return

    def ring(signum, frame):
        raise _SampleTimeout

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _accepts_timeout(simulator: Callable) -> bool:
    try:
        return "timeout" in inspect.signature(simulator).parameters
    except (TypeError, ValueError):
        return False


def _failure_text(exc: BaseException) -> str:
    if isinstance(exc, SystemExit):
        return f"SystemExit: the sample called sys.exit({exc.code!r})"
    return "".join(traceback.format_exception_only(type(exc), exc)).strip()


def _run_sample(build: Callable, index: int, params: dict, seed: np.random.SeedSequence,
                defaults: dict, metric: Callable | None, keep_response: bool,
                bound: float | None, simulator: Callable,
                timeout: float | None = None) -> SampleResult:
    """Build and simulate one sample; every failure becomes a result."""
    start = time.perf_counter()

    def failed(reason: str, response=None) -> SampleResult:
        return SampleResult(index, params, False, response if keep_response else None,
                            None, reason, time.perf_counter() - start)
    try:
        with _alarm(timeout):
            return _sample_body(build, index, params, seed, defaults, metric, keep_response,
                                bound, simulator, timeout, start, failed)
    except _SampleTimeout:
        return failed(f"timed out after {timeout:g} s (per-sample timeout)")
    except (Exception, SystemExit) as exc:           # sys.exit() in a sample fails only it
        return failed(_failure_text(exc))


def _sample_body(build, index, params, seed, defaults, metric, keep_response, bound,
                 simulator, timeout, start, failed) -> SampleResult:
    try:
        rng = np.random.default_rng(seed)
        built = build(params, rng) if _takes_rng(build) else build(params)
        problem = _problem(built, defaults)
        options = dict(problem.get("solve_ivp_kwargs") or {})
        guard = None
        if bound is not None and control.isctime(problem["sys"]):
            events = options.get("events")
            events = [] if events is None else list(np.atleast_1d(events))
            guard = _diverged_event(bound)
            options["events"] = [*events, guard]
        T = np.asarray(problem["timepts"], dtype=float)
        extra = {}
        if timeout is not None and _accepts_timeout(simulator):   # also on threads
            extra["timeout"] = max(timeout - (time.perf_counter() - start), 1e-3)
        response = simulator(problem["sys"], T, problem.get("inputs", 0.0),
                             start_state(problem["sys"], problem.get("X0")),
                             params=problem.get("params"),
                             solve_ivp_kwargs=options, ignore_errors=True, **extra)
    except (Exception, SystemExit) as exc:
        return failed(_failure_text(exc))
    if not response.success:
        if "wall-clock budget" in str(response.message):
            return failed(f"timed out after {timeout:g} s (per-sample timeout): "
                          f"{response.message}", response)
        return failed(str(response.message), response)
    states = np.asarray(response.x) if response.x is not None else np.zeros((0, 0))
    finite = np.all(np.isfinite(np.asarray(response.y))) and np.all(np.isfinite(states))
    if not finite:
        return failed("diverged: non-finite trajectory", response)
    if bound is not None and states.size and np.max(np.abs(states)) > bound:
        return failed(f"diverged: |x| exceeded {bound:g}", response)
    if response.time[-1] < T[-1] - 1e-12 * max(1.0, abs(T[-1])):
        reason = f"stopped at t={response.time[-1]:g} before t={T[-1]:g}"
        if guard is not None and guard.hit[0]:
            reason = f"diverged: |x| reached {bound:g} after t={response.time[-1]:g}"
        return failed(reason, response)
    try:
        metrics = metric(response) if metric is not None else None
    except (Exception, SystemExit) as exc:
        return failed("metric failed: " + _failure_text(exc), response)
    return SampleResult(index, params, True, response if keep_response else None, metrics,
                        None, time.perf_counter() - start)


def _run_chunk(build, items, *args) -> list[SampleResult]:
    return [_run_sample(build, i, params, seed, *args) for i, params, seed in items]


# --------------------------------------------------------------------------------------------
# Local processes: never orphaned, ended when they hang, isolated when one dies
# --------------------------------------------------------------------------------------------

#: Seconds the campaign waits for a chunk beyond the per-sample timeouts of its samples
#: before it gives the chunk up (and, on its own processes, ends the workers).
_GRACE = 10.0
#: Seconds between two checks of a local worker that its campaign's process is still alive.
_WATCH_PERIOD = 0.5


def _watch_parent(parent: int) -> None:
    """Initializer of local workers: end the worker as soon as the campaign's process is gone."""
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(_WATCH_PERIOD)
        os._exit(1)
    threading.Thread(target=watch, daemon=True, name="monte-carlo-parent-watch").start()


def _local_pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(workers, initializer=_watch_parent, initargs=(os.getpid(),))


def _end_pool(pool: ProcessPoolExecutor) -> None:
    """End a local pool now, killing its workers (a hung sample never returns by itself)."""
    # Python < 3.14 has no public way to end the workers of a ProcessPoolExecutor
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for proc in processes:
        proc.kill()
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        proc.join(timeout=5)


def _finished(fut: Future) -> bool:
    return fut.done() and not fut.cancelled() and fut.exception() is None


# --------------------------------------------------------------------------------------------
# Campaign
# --------------------------------------------------------------------------------------------

def monte_carlo(build: Callable, samples, timepts=None, inputs=0.0, X0=None, *,
                n_samples: int | None = None, executor: Executor | None = None,
                max_workers: int | None = None, chunksize: int = 1,
                seed: int | np.random.SeedSequence | None = None,
                metric: Callable | None = None, keep_response: bool = True,
                divergence_bound: float | None = None,
                solve_ivp_kwargs: Mapping | None = None,
                simulator: Callable = simulate,
                timeout: float | None = None,
                batch: Callable | None = None) -> MonteCarloResult:
    """Simulate a closed loop over sampled parameters, on local processes or any executor.

    Parameters
    ----------
    build : callable
        ``build(params)`` or ``build(params, rng)`` returns the system to simulate, or a mapping
        with keys ``sys`` and optionally ``timepts``, ``inputs``, ``X0``, ``params``,
        ``solve_ivp_kwargs`` (the ``simulation_problem()`` form of the scenarios), which
        override the arguments below. ``rng`` is the sample's own
        :class:`numpy.random.Generator`. Must be picklable for process executors (a
        module-level function or a :func:`functools.partial` of one).
    samples : sequence of dict, dict of distributions, or callable
        The parameters: an explicit sequence of mappings; a mapping ``name -> distribution``
        (a frozen :mod:`scipy.stats` distribution, a callable ``rng -> value`` or a constant);
        or a callable ``rng -> mapping``. The last two need ``n_samples``.
    timepts, inputs, X0 : optional
        Simulation arguments shared by all samples (see :func:`adaptctl.analysis.simulate`);
        ``X0=None`` (default) starts each sample from its system's designed initial state,
        :func:`adaptctl.analysis.simulation.systems.start_state`, as :func:`simulate` does.
    n_samples : int, optional
        Number of samples to draw from a distribution specification.
    executor : concurrent.futures.Executor, optional
        Where the samples run. Default: a :class:`~concurrent.futures.ProcessPoolExecutor` with
        ``max_workers`` local processes, created and shut down by this call. Any executor is
        accepted, e.g. ``distributed.Client(...).get_executor()`` or :class:`SerialExecutor`.
    max_workers : int, optional
        Size of the default process pool (default: the number of CPUs).
    chunksize : int, optional
        Samples per task (default 1); larger chunks amortise the per-task cost of short runs.
    seed : int or numpy.random.SeedSequence, optional
        Seed of the campaign; None draws fresh entropy (recorded in ``result.seed``).
    metric : callable, optional
        ``metric(response)`` evaluated on the worker for successful samples.
    keep_response : bool, optional
        Keep each sample's :class:`control.TimeResponseData` (default True); False ships only
        the metrics back.
    divergence_bound : float, optional
        A continuous-time run whose state leaves ``max|x_i| <= divergence_bound`` is stopped
        there (a terminal solver event) and reported as diverged (discrete-time runs are
        checked after the run). Any run that fails in the solver, ends before the last time
        point or has non-finite values is reported as failed too.
    solve_ivp_kwargs : dict, optional
        Solver keywords shared by all samples.
    simulator : callable, optional
        ``simulator(sys, timepts, inputs, X0, params=, solve_ivp_kwargs=, ignore_errors=True)``;
        default :func:`adaptctl.analysis.simulate` (:func:`control.input_output_response` also
        fits). Its own budgets apply to every sample (:func:`adaptctl.analysis.simulate`'s step
        budget).
    timeout : float, optional
        Per-sample wall-clock limit in seconds (default None: none).  A sample that exceeds
        it is reported as failed, ``"timed out ..."``, with its parameters
        (:attr:`MonteCarloResult.timed_out`), and the campaign goes on.  It is enforced in
        the sample by an alarm signal where one can be delivered (local processes, the main
        thread), by the simulator's wall-clock budget when it takes ``timeout=`` (as
        :func:`adaptctl.analysis.simulate` does), and by the campaign, which waits at most
        ``timeout * chunksize + 10`` s for a chunk: on its own processes it then ends the
        hung worker; on another executor it cancels the task.
    batch : callable, optional
        ``batch(params) -> {block name: kernel parameter vector}``: run every sample on the one
        numba-compiled model of ``build(first sample)`` in one parallel call
        (:func:`adaptctl.analysis.simulation.batch.simulate_batch`), the samples differing only in
        those blocks' parameters; ``executor``, ``chunksize`` and ``simulator`` are not used.

    Returns
    -------
    MonteCarloResult
        One :class:`SampleResult` per sample in sample order; failures keep their parameters
        and error message.

    Raises
    ------
    ValueError
        On a malformed sample specification, ``n_samples``, ``max_workers``, ``timeout`` or
        ``divergence_bound``, or an unpicklable ``build`` for the default process pool.

    Notes
    -----
    The sample parameters are drawn in the calling process from the child ``(0,)`` of
    ``SeedSequence(seed)``; sample ``i`` gets the child ``(i + 1,)`` for its own ``rng``. Hence the
    results are a function of ``seed`` alone, whatever the executor and the completion order.

    The default local processes watch the calling process and end when it dies (they are
    never orphaned).  If one of them dies (``os._exit``, a crash, the out-of-memory killer),
    the unfinished chunks of the pool are run again, one process each, so that only the
    samples of the chunk whose process dies are lost; they are reported as failed with their
    parameters.  On Dask, the scheduler reschedules the tasks of a dead worker and reports a
    task that kills its workers as ``KilledWorker``, which fails only that task's samples.

    Examples
    --------
    >>> import control
    >>> from scipy import stats
    >>> def build(p):
    ...     return control.ss([[-p["a"]]], [[1.0]], [[1.0]], 0)
    >>> res = monte_carlo(build, {"a": stats.uniform(1, 2)}, [0, 0.5, 1.0], 1.0,
    ...                   n_samples=4, seed=7, executor=SerialExecutor())
    >>> len(res.successes), res.outputs().shape
    (4, (4, 1, 3))
    >>> again = monte_carlo(build, {"a": stats.uniform(1, 2)}, [0, 0.5, 1.0], 1.0,
    ...                     n_samples=4, seed=res.seed, executor=SerialExecutor())
    >>> bool((again.parameter("a") == res.parameter("a")).all())
    True
    """
    if not callable(build):
        raise InvalidValueError(f"build must be callable, got {type(build).__name__}")
    if max_workers is not None and (int(max_workers) != max_workers or max_workers < 1):
        raise InvalidValueError(f"max_workers must be a positive integer, got {max_workers!r}")
    if int(chunksize) != chunksize or chunksize < 1:
        raise InvalidValueError(f"chunksize must be a positive integer, got {chunksize!r}")
    chunksize = int(chunksize)
    if divergence_bound is not None and not (np.isfinite(divergence_bound)
                                             and divergence_bound > 0):
        raise InvalidValueError(
            f"divergence_bound must be positive and finite, got {divergence_bound}")
    if executor is not None and not isinstance(executor, Executor):
        raise InvalidValueError(
            f"executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    if timeout is not None and not (np.isfinite(timeout) and timeout > 0):
        raise InvalidValueError(
            f"timeout must be a positive finite number of seconds, got {timeout!r}")
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    start = time.perf_counter()

    def child(k: int) -> np.random.SeedSequence:
        return np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, k))
    draws = _parameter_samples(samples, n_samples, np.random.default_rng(child(0)))
    children = [child(i + 1) for i in range(len(draws))]
    defaults = {"timepts": timepts, "inputs": inputs, "X0": X0,
                "solve_ivp_kwargs": dict(solve_ivp_kwargs or {})}
    if batch is not None:                      # one compiled model, all samples in one call
        from adaptctl.analysis.simulation.batch import batch_campaign
        rows = batch_campaign(_problem(build(draws[0]), defaults), draws, batch, metric,
                              keep_response, divergence_bound)
        return MonteCarloResult([SampleResult(i, draws[i], *row) for i, row in enumerate(rows)],
                                root.entropy if not root.spawn_key else root,
                                time.perf_counter() - start)
    own = executor is None
    if own:
        try:
            pickle.dumps((build, metric, simulator))
        except Exception as exc:
            raise InvalidValueError(
                "build, metric and simulator must be picklable to run on local processes "
                f"(module-level functions or functools.partial of them): {exc}") from None
    workers = max_workers or os.cpu_count() or 1
    chunks = [list(range(lo, min(lo + chunksize, len(draws))))
              for lo in range(0, len(draws), chunksize)]

    def submit(pool: Executor, chunk: list[int]) -> Future:
        return pool.submit(_run_chunk, build, [(i, draws[i], children[i]) for i in chunk],
                           defaults, metric, keep_response, divergence_bound, simulator,
                           timeout)

    def lost(chunk: list[int], reason: str) -> list[SampleResult]:
        return [SampleResult(i, draws[i], False, None, None, reason) for i in chunk]

    def patience(chunk: list[int]) -> float | None:
        return None if timeout is None else timeout * len(chunk) + _GRACE

    def timed_out(chunk: list[int]) -> list[SampleResult]:
        return lost(chunk, f"timed out: no result within {patience(chunk):g} s (per-sample "
                    f"timeout {timeout:g} s; the worker was stopped)")

    pool = _local_pool(workers) if own else executor
    results: dict[int, list[SampleResult]] = {}
    suspects: list[int] = []           # chunks of a local pool broken by a dying worker
    try:
        futures = [submit(pool, chunk) for chunk in chunks]
        for k, chunk in enumerate(chunks):
            if k in suspects:
                continue
            try:
                results[k] = futures[k].result(timeout=patience(chunk))
            except FutureTimeout:
                futures[k].cancel()
                results[k] = timed_out(chunk)
                if own:                # end the hung worker, go on with a fresh pool
                    _end_pool(pool)
                    pool = _local_pool(workers)
                    for j in range(k + 1, len(chunks)):
                        if not _finished(futures[j]):
                            futures[j] = submit(pool, chunks[j])
            except BrokenProcessPool:
                if not own:
                    results[k] = lost(chunk, "worker failed: the process pool broke (a "
                                      "worker process died)")
                    continue
                # every unfinished chunk of the pool is broken with it: rerun them one per
                # process below, so that only the chunk that kills its worker is lost
                suspects += [j for j in range(k, len(chunks)) if not _finished(futures[j])]
                _end_pool(pool)
                pool = _local_pool(workers)
            except (Exception, SystemExit) as exc:            # the worker itself failed
                results[k] = lost(chunk, "worker failed: " + _failure_text(exc))
        for lo in range(0, len(suspects), workers):
            group = suspects[lo:lo + workers]
            alone = {k: _local_pool(1) for k in group}
            try:
                pending = {k: submit(alone[k], chunks[k]) for k in group}
                for k in group:
                    try:
                        results[k] = pending[k].result(timeout=patience(chunks[k]))
                    except FutureTimeout:
                        results[k] = timed_out(chunks[k])
                    except BrokenProcessPool:
                        results[k] = lost(chunks[k], "worker failed: its process died while "
                                          "running this sample")
                    except (Exception, SystemExit) as exc:
                        results[k] = lost(chunks[k], "worker failed: " + _failure_text(exc))
            finally:
                for one in alone.values():
                    _end_pool(one)
    except BaseException:
        if own:
            _end_pool(pool)
        raise
    if own:
        pool.shutdown(wait=True)
    ordered = [r for k in range(len(chunks)) for r in results[k]]
    recorded = root.entropy if not root.spawn_key else root
    return MonteCarloResult(ordered, recorded, time.perf_counter() - start)
