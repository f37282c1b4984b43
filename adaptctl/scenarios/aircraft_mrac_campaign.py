"""``aircraft-mrac-campaign``: the improvement of the adaptive inverse over a Monte Carlo campaign.

``N`` samples (``--samples``, default 100; seed ``--seed``) of the discrete-time
``aircraft-mrac-discrete`` comparison (:mod:`adaptctl.scenarios.aircraft_mrac`, ``dt = 0.5`` s,
horizon 120 s), drawn independently per sample:

* model error ``E ~ U(0, 0.4)`` and the seed of :func:`adaptctl.plants.perturbed_plant`;
* nonlinearity type uniformly among dead-zone, backlash, hysteresis, with half-width scale
  ``W ~ U(0.02, 0.08)`` rad and every slope of the scenario's default truth multiplied by an
  independent ``U(0.8, 1.25)`` factor (hysteresis inner slopes by ``U(0.7, 1.3)``, kept below
  the outer slope);
* reference: peak ``U(0.04, 0.08)`` rad, all frequencies scaled by ``U(0.7, 1.3)``.

Each sample runs the three designs (``adaptive_inverse``, ``no_inverse``, ``fixed_nominal``,
all from :func:`adaptctl.mrac.design_mrac` on the nominal model) through
:func:`adaptctl.analysis.monte_carlo`
(one task per design and sample), and its improvement ratios are the final-window RMS of
``no_inverse`` and of ``fixed_nominal`` over that of ``adaptive_inverse``. Reported: median,
5th percentile and worst ratio (with the worst sample's parameters), the fraction of samples at
or above 5, the number of samples whose baseline is unbounded (its ratio is then a measure of
the baseline's divergence, not of the inverse), and every failed sample (a simulation error, a
diverged or unbounded ``adaptive_inverse``) with its parameters; the plot shows the ratios
against the model error, per nonlinearity. """

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from adaptctl.analysis import SerialExecutor, monte_carlo
from adaptctl.argtypes import seed as seed_arg
from adaptctl.blocks import family
from adaptctl.blocks.family import INNER_SLOPE, SLOPE
from adaptctl.scenarios import Scenario, ScenarioResult
from adaptctl.scenarios import aircraft_mrac as am

__all__ = ["SCENARIO", "N_SAMPLES", "T_FINAL", "draw", "build", "run"]

N_SAMPLES = 100
T_FINAL = 120.0
DT = 0.5
KINDS = tuple(am.TRUTH)     # the families the scenario has a true actuator of
RATIOS = ("no_inverse", "fixed_nominal")


def draw(rng: np.random.Generator) -> dict[str, Any]:
    """One sample's parameters (see the module docstring)."""
    kind = KINDS[int(rng.integers(len(KINDS)))]
    width = float(rng.uniform(0.02, 0.08))
    fam = family(kind)
    base = am.truth_parameters(kind, width)
    factors = {SLOPE: (0.8, 1.25), INNER_SLOPE: (0.7, 1.3)}   # break points: as drawn by W
    truth = {}
    for p in fam.parameters:
        if p.role in factors:
            truth[p.name] = [float(v * rng.uniform(*factors[p.role])) for v in base[p.name]]
    for p in fam.parameters:     # an inner slope stays below the outer (the first) slope
        if p.role == INNER_SLOPE:
            outer = truth[next(q.name for q in fam.parameters if q.role == SLOPE)]
            truth[p.name] = [min(mt, 0.8 * m) for mt, m in zip(truth[p.name], outer, strict=True)]
    return {"model_error": float(rng.uniform(0.0, 0.4)), "plant_seed": int(rng.integers(2**31)),
            "nonlinearity": kind, "width": width, "truth": truth,
            "amplitude": float(rng.uniform(0.04, 0.08)),
            "frequency_scale": float(rng.uniform(0.7, 1.3))}


def build(params: dict[str, Any]) -> dict[str, Any]:
    """The closed-loop problem of one (sample, design) pair.

    For :func:`adaptctl.analysis.monte_carlo`.
    """
    p = dict(params)
    design, t_final = p.pop("design"), p.pop("t_final")
    p.pop("sample")
    prob = am.simulation_problem(t_final, design, None, DT, seed=p.pop("plant_seed"), **p)
    return {k: prob[k] for k in ("sys", "timepts", "inputs", "X0")}


def _metric(resp) -> dict[str, Any]:
    m = am.metrics(resp)
    return {"rms_error_final": m["rms_error_final"], "bounded": m["bounded"]}


def run(t_final: float | None = None, samples: int = N_SAMPLES, seed: int = 0,
        workers: int = 1) -> ScenarioResult:
    """Run the campaign (``workers`` local processes; 1 runs serially).

    Examples
    --------
    >>> SCENARIO.name
    'aircraft-mrac-campaign'
    """
    n = int(samples)
    if n < 1:
        raise ValueError(f"samples must be a positive integer, got {samples}")
    tf = T_FINAL if t_final is None else am._positive(t_final, "t_final")
    rng = np.random.default_rng(seed)
    drawn = [draw(rng) for _ in range(n)]
    tasks = [{**d, "sample": i, "design": des, "t_final": tf}
             for i, d in enumerate(drawn) for des in am.DESIGNS]
    kw = {"executor": SerialExecutor()} if int(workers) <= 1 else {"max_workers": int(workers)}
    res = monte_carlo(build, tasks, seed=seed, metric=_metric, keep_response=False, **kw)
    per: dict[int, dict[str, Any]] = {i: {} for i in range(n)}
    errors: dict[int, list[str]] = {i: [] for i in range(n)}
    unbounded: dict[str, set[int]] = {k: set() for k in RATIOS}   # diverged baselines
    for sr in res.samples:
        i, des = sr.params["sample"], sr.params["design"]
        if not sr.success:
            errors[i].append(f"{des}: {sr.error.splitlines()[-1] if sr.error else 'failed'}")
        elif not sr.metrics["bounded"] and des == "adaptive_inverse":
            errors[i].append(f"{des}: unbounded")
        else:
            per[i][des] = sr.metrics["rms_error_final"]
            if not sr.metrics["bounded"]:
                unbounded[des].add(i)
    ratios = {k: [] for k in RATIOS}
    ok, failures = [], []
    for i in range(n):
        if errors[i] or "adaptive_inverse" not in per[i]:
            failures.append({"params": drawn[i], "errors": errors[i]})
            continue
        ok.append(i)
        for k in RATIOS:
            ratios[k].append(per[i].get(k, np.inf) / max(per[i]["adaptive_inverse"], 1e-300))
    summary_stats = {}
    for k, vals in ratios.items():
        v = np.asarray(vals)
        if v.size == 0:
            summary_stats[k] = None
            continue
        worst = int(np.argmin(v))
        summary_stats[k] = {
            "median": float(np.median(v)), "p5": float(np.percentile(v, 5)),
            "worst": float(v[worst]), "worst_params": drawn[ok[worst]],
            "fraction_at_least_5": float(np.mean(v >= 5.0)),
            "baseline_unbounded": sum(1 for i in ok if i in unbounded[k])}
    metrics = {"scenario": "aircraft-mrac-campaign", "samples": n, "seed": int(seed),
               "t_final": tf, "succeeded": len(ok), "ratios": summary_stats,
               "failures": failures}
    lines = [f"aircraft-mrac-campaign: {n} samples (seed {seed}) of the discrete 747 "
             f"comparison, horizon {tf:g} s; {len(ok)} succeeded, {len(failures)} failed"]
    for k, st in summary_stats.items():
        if st is None:
            continue
        wp = st["worst_params"]
        lines.append(f"{k}/adaptive_inverse: median {st['median']:.2f}, 5th percentile "
                     f"{st['p5']:.2f}, worst {st['worst']:.2f} ({wp['nonlinearity']}, "
                     f"E = {wp['model_error']:.2f}), >= 5 in "
                     f"{100 * st['fraction_at_least_5']:.0f} %; {k} unbounded in "
                     f"{st['baseline_unbounded']} samples")
    for f in failures:
        lines.append(f"failed: {f['params']['nonlinearity']} E = "
                     f"{f['params']['model_error']:.2f}: {'; '.join(f['errors'])}")
    kinds = [drawn[i]["nonlinearity"] for i in ok]
    errs = [drawn[i]["model_error"] for i in ok]

    def plot(outdir: Path) -> list[Path]:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True)
        for ax, k in zip(axes, RATIOS, strict=True):
            for kind in KINDS:
                sel = [j for j, kk in enumerate(kinds) if kk == kind]
                ax.scatter([errs[j] for j in sel], [ratios[k][j] for j in sel], s=12,
                           label=kind)
            ax.axhline(5.0, color="k", ls=":", lw=1)
            ax.set_yscale("log")
            ax.set_xlabel("model error E")
            ax.set_title(f"{k} / adaptive_inverse")
            ax.grid(True, which="both", alpha=0.3)
        axes[0].set_ylabel("final-window RMS ratio")
        axes[0].legend(fontsize=7)
        fig.tight_layout()
        path = Path(outdir) / "aircraft_mrac_campaign_ratios.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        return [path]

    return ScenarioResult(metrics=metrics, summary="\n".join(lines), plot=plot)


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--samples N``, ``--seed S``, ``--workers W``."""
    parser.add_argument("--samples", type=_positive_int, default=N_SAMPLES, metavar="N",
                        help=f"number of samples (default {N_SAMPLES})")
    parser.add_argument("--seed", type=seed_arg, default=0, help="seed of the campaign")
    parser.add_argument("--workers", type=_positive_int, default=1, metavar="W",
                        help="local worker processes (default 1: serial)")


SCENARIO = Scenario(
    name="aircraft-mrac-campaign",
    summary="Monte Carlo campaign of the 747 MRAC: improvement ratios of the adaptive inverse "
            "over model errors, nonlinearities and references",
    run=run,
    add_arguments=add_arguments,
    report_options={"samples": 20},
    papers="Tao & Burkholder (2011): eqs. (54)-(93), discrete-time version",
    order=22,
)
