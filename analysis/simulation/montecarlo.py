"""Batch Monte Carlo simulation over sampled parameters, on any executor.

:func:`monte_carlo` draws every sample's parameters (and a per-sample random seed) in the
calling process from one :class:`numpy.random.SeedSequence`, then sends one task per sample to
a :class:`concurrent.futures.Executor`: local processes by default, or any other executor —
threads, :class:`SerialExecutor`, or a cluster through ``distributed.Client(...).get_executor()``.
Because nothing random happens on the workers except through the seed they are handed, the
results depend only on the seed, never on the executor or on the order of completion. A sample
that fails (an exception while building or simulating, a solver failure, a non-finite or
diverging trajectory) is kept in the results, with its parameters and the reason.
"""

from __future__ import annotations

import inspect
import os
import pickle
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from analysis.simulation.response import simulate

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
    seed : int or sequence of int
        Entropy of the campaign's :class:`numpy.random.SeedSequence`; passing it back as
        ``seed`` reproduces the campaign.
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
            raise ValueError(
                "n_samples must be a positive integer when samples is a distribution "
                f"specification, got {n_samples!r}")
        if callable(samples) and not isinstance(samples, Mapping):
            out = []
            for i in range(int(n_samples)):
                drawn = samples(rng)
                if not isinstance(drawn, Mapping):
                    raise ValueError(
                        f"the sampler must return a mapping of parameters, got "
                        f"{type(drawn).__name__} for sample {i}")
                out.append(dict(drawn))
            return out
        return [{name: _draw(spec, rng, name) for name, spec in samples.items()}
                for _ in range(int(n_samples))]
    if isinstance(samples, Sequence) and not isinstance(samples, (str, bytes)):
        if n_samples is not None and n_samples != len(samples):
            raise ValueError(
                f"n_samples={n_samples} disagrees with the {len(samples)} samples given")
        out = []
        for i, s in enumerate(samples):
            if not isinstance(s, Mapping):
                raise ValueError(f"sample {i} must be a mapping of parameters, got {s!r}")
            out.append(dict(s))
        if not out:
            raise ValueError("samples is empty")
        return out
    raise ValueError(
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
            raise ValueError(
                "build must return a system or a mapping with keys sys, timepts, inputs, X0, "
                f"params, solve_ivp_kwargs; got keys {sorted(built)}")
        problem.update({k: v for k, v in built.items() if v is not None})
    else:
        problem["sys"] = built
    if problem.get("timepts") is None:
        raise ValueError("no time points: pass timepts or return them from build")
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


def _run_sample(build: Callable, index: int, params: dict, seed: np.random.SeedSequence,
                defaults: dict, metric: Callable | None, keep_response: bool,
                bound: float | None, simulator: Callable) -> SampleResult:
    """Build and simulate one sample; every failure becomes a result."""
    start = time.perf_counter()

    def failed(reason: str, response=None) -> SampleResult:
        return SampleResult(index, params, False, response if keep_response else None,
                            None, reason, time.perf_counter() - start)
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
        response = simulator(problem["sys"], T, problem.get("inputs", 0.0),
                             problem.get("X0", 0.0), params=problem.get("params"),
                             solve_ivp_kwargs=options, ignore_errors=True)
    except Exception as exc:
        return failed("".join(traceback.format_exception_only(type(exc), exc)).strip())
    if not response.success:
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
    except Exception as exc:
        return failed("metric failed: " + "".join(
            traceback.format_exception_only(type(exc), exc)).strip(), response)
    return SampleResult(index, params, True, response if keep_response else None, metrics,
                        None, time.perf_counter() - start)


def _run_chunk(build, items, *args) -> list[SampleResult]:
    return [_run_sample(build, i, params, seed, *args) for i, params, seed in items]


# --------------------------------------------------------------------------------------------
# Campaign
# --------------------------------------------------------------------------------------------

def monte_carlo(build: Callable, samples, timepts=None, inputs=0.0, X0=0.0, *,
                n_samples: int | None = None, executor: Executor | None = None,
                max_workers: int | None = None, chunksize: int = 1,
                seed: int | np.random.SeedSequence | None = None,
                metric: Callable | None = None, keep_response: bool = True,
                divergence_bound: float | None = None,
                solve_ivp_kwargs: Mapping | None = None,
                simulator: Callable = simulate,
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
        Simulation arguments shared by all samples (see :func:`analysis.simulate`).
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
        default :func:`analysis.simulate` (:func:`control.input_output_response` also fits).
    batch : callable, optional
        ``batch(params) -> {block name: kernel parameter vector}``: run every sample on the one
        numba-compiled model of ``build(first sample)`` in one parallel call
        (:func:`analysis.simulation.batch.simulate_batch`), the samples differing only in
        those blocks' parameters; ``executor``, ``chunksize`` and ``simulator`` are not used.

    Returns
    -------
    MonteCarloResult
        One :class:`SampleResult` per sample in sample order; failures keep their parameters
        and error message.

    Raises
    ------
    ValueError
        On a malformed sample specification, ``n_samples``, ``max_workers`` or
        ``divergence_bound``, or an unpicklable ``build`` for the default process pool.

    Notes
    -----
    The sample parameters are drawn in the calling process from the child ``(0,)`` of
    ``SeedSequence(seed)``; sample ``i`` gets the child ``(i + 1,)`` for its own ``rng``. Hence the
    results are a function of ``seed`` alone, whatever the executor and the completion order.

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
        raise ValueError(f"build must be callable, got {type(build).__name__}")
    if max_workers is not None and (int(max_workers) != max_workers or max_workers < 1):
        raise ValueError(f"max_workers must be a positive integer, got {max_workers!r}")
    if int(chunksize) != chunksize or chunksize < 1:
        raise ValueError(f"chunksize must be a positive integer, got {chunksize!r}")
    chunksize = int(chunksize)
    if divergence_bound is not None and not (np.isfinite(divergence_bound)
                                             and divergence_bound > 0):
        raise ValueError(f"divergence_bound must be positive and finite, got {divergence_bound}")
    if executor is not None and not isinstance(executor, Executor):
        raise ValueError(
            f"executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    start = time.perf_counter()

    def child(k: int) -> np.random.SeedSequence:
        return np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, k))
    draws = _parameter_samples(samples, n_samples, np.random.default_rng(child(0)))
    children = [child(i + 1) for i in range(len(draws))]
    defaults = {"timepts": timepts, "inputs": inputs, "X0": X0,
                "solve_ivp_kwargs": dict(solve_ivp_kwargs or {})}
    if batch is not None:                      # one compiled model, all samples in one call
        from analysis.simulation.batch import batch_campaign
        rows = batch_campaign(_problem(build(draws[0]), defaults), draws, batch, metric,
                              keep_response, divergence_bound)
        return MonteCarloResult([SampleResult(i, draws[i], *row) for i, row in enumerate(rows)],
                                root.entropy, time.perf_counter() - start)
    own = executor is None
    if own:
        try:
            pickle.dumps((build, metric, simulator))
        except Exception as exc:
            raise ValueError(
                "build, metric and simulator must be picklable to run on local processes "
                f"(module-level functions or functools.partial of them): {exc}") from None
    pool = ProcessPoolExecutor(max_workers or os.cpu_count() or 1) if own else executor
    try:
        chunks = [list(range(lo, min(lo + chunksize, len(draws))))
                  for lo in range(0, len(draws), chunksize)]
        futures = [pool.submit(_run_chunk, build, [(i, draws[i], children[i]) for i in chunk],
                               defaults, metric, keep_response, divergence_bound, simulator)
                   for chunk in chunks]
        results = []
        for chunk, fut in zip(chunks, futures, strict=True):
            try:
                results += fut.result()
            except Exception as exc:                      # the worker itself failed
                reason = "worker failed: " + "".join(
                    traceback.format_exception_only(type(exc), exc)).strip()
                results += [SampleResult(i, draws[i], False, None, None, reason)
                            for i in chunk]
    finally:
        if own:
            pool.shutdown()
    return MonteCarloResult(results, root.entropy, time.perf_counter() - start)
