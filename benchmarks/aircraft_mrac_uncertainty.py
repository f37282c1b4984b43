"""Final-window RMS ratios of ``aircraft-mrac`` and ``aircraft-mrac-discrete`` on perturbed plants.

Every design is built from the nominal 747 model (:func:`adaptctl.mrac.design_mrac`) and run on a
true plant with relative model error E (:func:`adaptctl.plants.perturbed_plant`, seed 0), at the
scenarios' default horizons.  Prints, per nonlinearity and time domain, the ratios
``no_inverse / adaptive_inverse`` and ``fixed_nominal / adaptive_inverse`` (``--nonlinearity
none``: ``fixed_nominal / adaptive``) at E = 0.2 and 0.4 (none: 0.3 and 0.4).  Targets: >= 5
(nonlinearities, E = 0.2) and >= 3 (none, E = 0.3).

Then, for the discrete scenario, the same ratios at E = 0.2 over seeds 0..7 (the plant draw)
with their median, for the default least-squares rows and, as the baseline run in the same
process, for the gradient law (86) (``gains={"adaptation": "gradient"}``).

Run:  python benchmarks/aircraft_mrac_uncertainty.py   (slow: about 10 minutes)
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from adaptctl.blocks import FAMILIES  # noqa: E402
from adaptctl.scenarios import aircraft_mrac, aircraft_mrac_discrete  # noqa: E402

SEEDS = 8

CASES = [*((name, (0.2, 0.4)) for name in FAMILIES), ("none", (0.3, 0.4))]


def main() -> None:
    print(f"{'scenario':24s} {'nonlinearity':12s} {'E':>4s}  ratios (final-window RMS)")
    for name, module in (("aircraft-mrac", aircraft_mrac),
                         ("aircraft-mrac-discrete", aircraft_mrac_discrete)):
        for nl, errors in CASES:
            for E in errors:
                res = module.run(nonlinearity=nl, model_error=E)
                ratios = "  ".join(f"{k} = {v:6.2f}" for k, v in res.metrics["ratios"].items())
                print(f"{name:24s} {nl:12s} {E:4.1f}  {ratios}", flush=True)
    for adaptation in ("least_squares", "gradient"):
        print(f"\naircraft-mrac-discrete, E = 0.2, seeds 0..{SEEDS - 1}, adaptation "
              f"{adaptation}: min over the two baselines")
        worst = []
        for nl in FAMILIES:
            row = [min(aircraft_mrac_discrete.run(nonlinearity=nl, model_error=0.2, seed=s,
                                                  gains={"adaptation": adaptation})
                       .metrics["ratios"].values()) for s in range(SEEDS)]
            worst += row
            print(f"{nl:12s} " + " ".join(f"{v:6.2f}" for v in row), flush=True)
        print(f"median {np.median(worst):.2f}, at least 5 in "
              f"{np.mean(np.array(worst) >= 5):.0%} of {len(worst)} runs")

if __name__ == "__main__":
    main()
