"""Monte Carlo throughput: 200 closed-loop samples serial vs on 2 local worker processes.

Samples perturb the dead-zone parameters of the closed loop by up to +-20 % (uniform). Prints
runs/s serial, runs/s with 2 workers, and their ratio (ideally close to the number of cores).
Both runs use single-threaded BLAS (``OPENBLAS_NUM_THREADS=1`` unless already set): the
parallelism measured is the workers', and BLAS threads of tiny products would only compete with
them for the cores. Run: ``python benchmarks/montecarlo.py [n_samples]``.
"""

from __future__ import annotations

import os
import sys

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from scipy import stats  # noqa: E402

from analysis import SerialExecutor, monte_carlo  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import simulate as cases  # noqa: E402  (the closed loops of benchmarks/simulate.py)

T_FINAL = 20.0
NOMINAL = dict(cases.DZ)
SPEC = {k: stats.uniform(min(0.8 * v, 1.2 * v), 0.4 * abs(v)) for k, v in NOMINAL.items()}


def build(params):
    """The closed-loop problem with the sampled dead-zone parameters."""
    _, problem, _ = cases.aircraft_deadzone_problem(T_FINAL)
    problem["params"] = dict(params)
    return problem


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


def main(n=200):
    serial = monte_carlo(build, SPEC, n_samples=n, seed=2024, executor=SerialExecutor(),
                         keep_response=False)
    parallel = monte_carlo(build, SPEC, n_samples=n, seed=2024, max_workers=2,
                           keep_response=False)
    assert [s.params for s in serial] == [s.params for s in parallel]
    print(f"closed loop: aircraft + dead-zone (representative), t_final={T_FINAL:g} s, "
          f"{n} samples, {len(serial.failures)} failed")
    print(f"serial     {serial.throughput:8.2f} runs/s  ({serial.wall_time:.2f} s)")
    print(f"2 workers  {parallel.throughput:8.2f} runs/s  ({parallel.wall_time:.2f} s)")
    print(f"cores available {os.cpu_count()}; 2-process speed-up of pure CPU work on this "
          f"machine now {machine_ratio():.2f}")
    print(f"ratio {parallel.throughput / serial.throughput:.2f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
