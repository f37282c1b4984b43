"""Monte Carlo throughput: 200 aircraft-mrac samples as one numba batch, serial, on 2 workers.

First line ``runs_per_s X``: the 200 samples (random dead-zone widths of the scenario's true
dead-zone, 5-s runs) in one ``monte_carlo(..., batch=...)`` call on the numba engine (one
compiled model, a parallel loop over the samples; compile time printed apart, best of 3 calls,
the whole campaign timed: building the first sample's problem, loading the compiled model,
the runs, the responses), and beside it the serial Python-engine figure on the same loop. Then
``single_thread_runs_per_s`` (the same campaign with numba limited to one thread, for projecting
the figure to a quiet machine) and the load average of the machine (``os.getloadavg()``).
``--no-python`` skips the Python-engine campaigns below.

Each sample is the ``aircraft-mrac`` closed loop (LDU adaptive controller with adaptive
dead-zone inverse, ``adaptctl.scenarios.aircraft_mrac.simulation_problem``) over a short
horizon, with a sampled dead-zone width and a sampled plant input-gain error. Prints runs/s
serial, runs/s with 2 workers, and their ratio (ideally close to the number of cores).
Both runs use single-threaded BLAS (``OPENBLAS_NUM_THREADS=1`` unless already set): the
parallelism measured is the workers', and BLAS threads of tiny products would only compete with
them for the cores. Run: ``python benchmarks/montecarlo.py [n_samples]``.
"""

from __future__ import annotations

import os
import sys

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numba  # noqa: E402
from scipy import stats  # noqa: E402

from adaptctl.analysis import SerialExecutor, monte_carlo  # noqa: E402
from adaptctl.blocks import family  # noqa: E402
from adaptctl.scenarios import aircraft_mrac  # noqa: E402

T_FINAL = 5.0
SPEC = {"deadzone": stats.uniform(0.02, 0.08),        # dead-zone half-width, rad
        "model_error": stats.uniform(0.0, 0.2)}       # relative input-gain error of the plant


KEYS = ("sys", "timepts", "inputs", "X0", "solve_ivp_kwargs")


def _problem(**kwargs):
    """The simulation arguments of ``aircraft_mrac.simulation_problem`` (without the design
    and plant it also returns)."""
    prob = aircraft_mrac.simulation_problem(t_final=T_FINAL, **kwargs)
    return {k: prob[k] for k in KEYS}


def build(params):
    """The aircraft-mrac closed-loop problem with the sampled parameters."""
    return _problem(deadzone=params["deadzone"], model_error=params["model_error"])


def busy(n):
    """Pure-Python CPU work: the ideal parallel workload, as a reference for the machine."""
    total = 0
    for i in range(n):
        total += i * i
    return total


def machine_ratio(tasks=8, n=1_000_000):
    """Speed-up of 2 processes over serial on ``busy`` (what the cores free right now allow)."""
    from concurrent.futures import ProcessPoolExecutor
    from time import perf_counter
    start = perf_counter()
    for _ in range(tasks):
        busy(n)
    serial = perf_counter() - start
    with ProcessPoolExecutor(2) as pool:
        start = perf_counter()
        list(pool.map(busy, [n] * tasks))
        parallel = perf_counter() - start
    return serial / parallel


def build_width(params):
    """The aircraft-mrac problem for a sampled dead-zone width (nominal model error)."""
    return _problem(deadzone=params["deadzone"])


def width_kernel(params):
    """The actuator block's kernel parameters of a sample: the scenario's true dead-zone of
    the sampled width (what ``build_width`` would build, checked in ``batch_figures``)."""
    truth = aircraft_mrac.truth_parameters("deadzone", params["deadzone"])
    return {"actuator": family("deadzone").batch_params(truth)}


def run_time(n):
    """CPU seconds of the ``n`` runs alone on the current numba threads (best of 3):
    ``simulate_batch`` on the compiled model, without building or loading it."""
    from time import thread_time

    import numpy as np
    from scipy.stats import qmc

    from adaptctl.analysis import compile_system
    from adaptctl.analysis.simulation.batch import simulate_batch
    prob = build_width({"deadzone": 0.05})
    fast = compile_system(prob["sys"], engine="numba")
    widths = 0.02 + 0.08 * qmc.Halton(1, seed=0).random(n)[:, 0]
    over = [width_kernel({"deadzone": w}) for w in widths]
    best = np.inf
    for _ in range(3):
        start = thread_time()
        simulate_batch(fast, prob["timepts"], prob["inputs"], prob["X0"], over,
                       solve_ivp_kwargs=prob["solve_ivp_kwargs"])
        best = min(best, thread_time() - start)
    return best


def batch_figures(n, n_python):
    """runs/s of the numba batch (best of 3) and of the serial Python engine on the same loop."""
    from time import perf_counter

    from adaptctl.analysis.simulation.kernels import kernel_of
    block, _ = aircraft_mrac.true_nonlinearity("deadzone", 0.037)
    assert (width_kernel({"deadzone": 0.037})["actuator"] == kernel_of(block).params).all()
    spec = {"deadzone": SPEC["deadzone"]}
    start = perf_counter()
    first = monte_carlo(build_width, spec, n_samples=n, seed=2024, batch=width_kernel,
                        keep_response=False)
    t_first = perf_counter() - start
    load = os.getloadavg()

    def batch_time():
        return min(monte_carlo(build_width, spec, n_samples=n, seed=2024, batch=width_kernel,
                               keep_response=False).wall_time for _ in range(3))
    threads = numba.get_num_threads()
    best = batch_time()
    numba.set_num_threads(1)                  # the same campaign on one thread
    single = batch_time()
    runs = run_time(n)                        # its runs alone (simulate_batch)
    numba.set_num_threads(threads)
    python = monte_carlo(build_width, spec, n_samples=n_python, seed=2024,
                         executor=SerialExecutor(), keep_response=False)
    print(f"runs_per_s {n / best:.1f}   (numba batch, {n} samples, {len(first.failures)} "
          f"failed, {threads} threads; first call with compile {t_first:.2f} s; serial Python "
          f"engine {python.throughput:.2f} runs/s over {n_python} samples; ratio "
          f"{n / best / python.throughput:.0f})")
    fixed = max(single - runs, 0.0)
    print(f"single_thread_runs_per_s {n / single:.1f}   ({1e3 * single / n:.2f} ms per sample "
          f"with the campaign's overhead, {1e3 * runs / n:.2f} ms per run alone (CPU time), "
          f"fixed overhead {fixed:.2f} s; projected on {threads} free cores "
          f"{n / (fixed + runs / threads):.1f} runs/s)")
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (1/5/15 min) on "
          f"{os.cpu_count()} cores, now {os.getloadavg()[0]:.2f}")


def main(n=200):
    batch_figures(n, max(n // 10, 4))
    if "--no-python" in sys.argv:
        return
    serial = monte_carlo(build, SPEC, n_samples=n, seed=2024, executor=SerialExecutor(),
                         keep_response=False)
    parallel = monte_carlo(build, SPEC, n_samples=n, seed=2024, max_workers=2,
                           keep_response=False)
    assert [s.params for s in serial] == [s.params for s in parallel]
    print(f"closed loop: aircraft-mrac (adaptive inverse), t_final={T_FINAL:g} s, "
          f"{n} samples, {len(serial.failures)} failed")
    print(f"serial     {serial.throughput:8.2f} runs/s  ({serial.wall_time:.2f} s)")
    print(f"2 workers  {parallel.throughput:8.2f} runs/s  ({parallel.wall_time:.2f} s)")
    print(f"cores available {os.cpu_count()}; 2-process speed-up of pure CPU work on this "
          f"machine now {machine_ratio():.2f}")
    print(f"ratio {parallel.throughput / serial.throughput:.2f}")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(int(args[0]) if args else 200)
