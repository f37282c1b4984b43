"""Scaling of the interactor matrix and of the H-infinity certificate with system size.

* ``analysis.interactor`` on random square plants with M inputs/outputs and n = 3 M states,
  M = 2 .. 20; half of the inputs enter through the kernel of C (so C B is rank deficient and
  the interactor is non-diagonal, with row degrees 1 and 2).
* ``analysis.hinf_bound`` (bounded-real lemma in cvxpy) on random stable 2x2 plants with
  n = 4 .. 40 states.

Prints the best-of-3 wall time per size and the growth exponent ``p`` of a least-squares fit
``time ~ c n^p``; checks that the interactor of a 20x20 system takes under 0.2 s.
Run: ``python benchmarks/scaling.py``.
"""

from __future__ import annotations

import time

import control
import numpy as np

import analysis
from analysis import hinf_bound


def best_time(fn, repeats=3):
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def stable_a(n, rng):
    A = rng.normal(size=(n, n)) / np.sqrt(n)
    return A - (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)


def interactor_plant(M, n, rng, deficient=True):
    """Random M x M plant; with ``deficient`` half the inputs act through ker C."""
    A, C = stable_a(n, rng), rng.normal(size=(M, n))
    if not deficient:
        return control.ss(A, rng.normal(size=(n, M)), C, 0)
    kernel = np.linalg.svd(C)[2][M:].T
    h = M // 2
    B = np.hstack([rng.normal(size=(n, M - h)), kernel @ rng.normal(size=(n - M, h))])
    return control.ss(A, B, C, 0)


def growth_exponent(sizes, times):
    return float(np.polyfit(np.log(sizes), np.log(times), 1)[0])


def main():
    rng = np.random.default_rng(0)
    print("interactor (n = 3 M, half the inputs through ker C)")
    print(f"{'M':>4} {'n':>4} {'degrees':>10} {'time [s]':>10}")
    ns, ts = [], []
    for M in (2, 4, 6, 8, 10, 12, 14, 16, 18, 20):
        n = 3 * M
        sys = interactor_plant(M, n, rng)
        xi = analysis.interactor(sys)
        t = best_time(lambda sys=sys: analysis.interactor(sys))
        ns.append(n)
        ts.append(t)
        print(f"{M:>4} {n:>4} {f'{min(xi.degrees)}..{max(xi.degrees)}':>10} {t:10.4f}")
    p = growth_exponent(ns, ts)
    print(f"interactor growth exponent (time ~ n^p): p = {p:.2f}")
    square = interactor_plant(20, 20, rng, deficient=False)
    t20 = best_time(lambda: analysis.interactor(square))
    t20d = best_time(lambda: analysis.interactor(interactor_plant(20, 60, rng)))
    ok = max(t20, t20d) < 0.2
    print(f"20x20 interactor: {t20:.4f} s (n=20, generic), {t20d:.4f} s (n=60, non-diagonal); "
          f"target < 0.2 s: {'met' if ok else 'NOT met'}")

    print()
    print("hinf_bound (2 inputs, 2 outputs)")
    print(f"{'n':>4} {'gamma':>10} {'linfnorm':>10} {'time [s]':>10}")
    ns, ts = [], []
    for n in (4, 8, 12, 16, 24, 32, 40):
        sys = control.ss(stable_a(n, rng), rng.normal(size=(n, 2)), rng.normal(size=(2, n)),
                         0)
        start = time.perf_counter()
        cert = hinf_bound(sys)
        t = time.perf_counter() - start
        ns.append(n)
        ts.append(t)
        print(f"{n:>4} {cert.gamma:10.4f} {control.linfnorm(sys)[0]:10.4f} {t:10.3f}")
    print(f"hinf_bound growth exponent (time ~ n^p): p = {growth_exponent(ns, ts):.2f}")


if __name__ == "__main__":
    main()
