"""Scaling of the interactor matrix and of the H-infinity certificate with system size.

* ``adaptctl.analysis.interactor`` on random square plants with M inputs/outputs and n = 3 M states,
  M = 2 .. 20; half of the inputs enter through the kernel of C (so C B is rank deficient and
  the interactor is non-diagonal, with row degrees 1 and 2).
* ``adaptctl.analysis.hinf_bound`` (bounded-real lemma in cvxpy) on random stable 2x2 plants with
  n = 4 .. 40 states.

* ``adaptctl.analysis.simulate`` of a chain of N first-order LTI blocks each followed by a dead-zone
  (N = 1 .. 64; N states, 2 N blocks), fixed-step RK4, with the Python and the numba engine
  (compile time printed apart, interleaved repeats).

Prints the best-of-3 wall time per size and the growth exponent ``p`` of a least-squares fit
``time ~ c n^p``; checks that the interactor of a 20x20 system takes under 0.2 s.
Run: ``PYTHONPATH=. python benchmarks/scaling.py [--simulation]`` (``--simulation``: only the
chain).
"""

from __future__ import annotations

import time

import control
import numpy as np

from adaptctl import analysis
from adaptctl.analysis import hinf_bound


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


def chain(N):
    """r -> (1/(s+1) -> dead-zone) x N -> y."""
    from adaptctl import blocks
    parts, connections = [], []
    for k in range(N):
        parts += [control.ss(-1.0, 1.0, 1.0, 0.0, inputs="a", outputs="b", name=f"lti{k}"),
                  blocks.deadzone(1.5, 1.5, 0.05, -0.05, name=f"dz{k}")]
        connections.append([f"dz{k}.v[0]", f"lti{k}.b"])
        if k:
            connections.append([f"lti{k}.a", f"dz{k - 1}.u[0]"])
    return control.interconnect(parts, connections=connections, inplist=["lti0.a"],
                                outlist=[f"dz{N - 1}.u[0]"], name=f"chain{N}")


def simulation_scaling():
    from adaptctl.analysis import compile_system, rk4_options, simulate

    print("simulate: chain of N (LTI 1/(s+1) + dead-zone) blocks, RK4 h = 0.01, 5 s")
    print(f"{'N':>4} {'python [s]':>11} {'numba [s]':>10} {'ratio':>7} {'compile [s]':>12}")
    T = np.linspace(0.0, 5.0, 51)
    R = 1.0 + np.sin(T)
    opts = rk4_options(0.01)
    sizes, tp, tn = [], [], []
    for N in (1, 2, 4, 8, 16, 32, 64):
        sys = chain(N)
        start = time.perf_counter()
        fast = compile_system(sys, engine="numba")
        simulate(fast, T, R, solve_ivp_kwargs=opts)
        t_compile = time.perf_counter() - start
        best = {"python": np.inf, "numba": np.inf}
        for _ in range(3):                                  # interleaved repeats
            for name, fn in (("python", lambda sys=sys: simulate(sys, T, R, engine="python",
                                                                  solve_ivp_kwargs=opts)),
                             ("numba", lambda fast=fast: simulate(fast, T, R,
                                                                   solve_ivp_kwargs=opts))):
                start = time.perf_counter()
                fn()
                best[name] = min(best[name], time.perf_counter() - start)
        sizes.append(N)
        tp.append(best["python"])
        tn.append(best["numba"])
        print(f"{N:>4} {best['python']:11.4f} {best['numba']:10.4f} "
              f"{best['python'] / best['numba']:7.1f} {t_compile:12.2f}")
    big = [i for i, n in enumerate(sizes) if n >= 4]
    print(f"simulate growth exponent (time ~ N^p, N >= 4): python p = "
          f"{growth_exponent(np.take(sizes, big), np.take(tp, big)):.2f}, numba p = "
          f"{growth_exponent(np.take(sizes, big), np.take(tn, big)):.2f}")


def main():
    import sys as _sys
    if "--simulation" in _sys.argv:
        simulation_scaling()
        return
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
    print()
    simulation_scaling()


if __name__ == "__main__":
    main()
