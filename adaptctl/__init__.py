"""adaptctl: multivariable adaptive control on python-control.

One package with four library subpackages, in floors (a subpackage imports only from its own
floor or below):

- :mod:`adaptctl.analysis` — interactor matrices and the high-frequency gain, certificates,
  gains and frequency analysis, DAE structure algorithms, the simulation engine;
- :mod:`adaptctl.blocks` — actuator nonlinearities and their inverses, estimators, sources;
- :mod:`adaptctl.plants` — the 747 lateral dynamics and the five-bar robot;
- :mod:`adaptctl.mrac` — MRAC designs (Tao & Burkholder 2011) and adaptive almost disturbance
  decoupling (Abareghi 2015);

and the application on top (``adaptctl.cli``, ``adaptctl.scenarios``, ``adaptctl.report``),
which nothing in the library imports.

The main entry points are importable from here and load their subpackage on first use, so
``import adaptctl`` alone is quick (it loads neither sympy nor cvxpy):

>>> import adaptctl
>>> G = adaptctl.aircraft_lateral(outputs=("phi", "psi"))
>>> adaptctl.interactor(G).degrees
[2, 2]
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: Public name -> the subpackage that defines it (loaded on first access).
_ENTRY_POINTS = {
    "design_mrac": "adaptctl.mrac",
    "design_state_tracking": "adaptctl.mrac",
    "design_add": "adaptctl.mrac",
    "closed_loop": "adaptctl.mrac",
    "simulate_loop": "adaptctl.mrac",
    "ldu": "adaptctl.mrac",
    "sdu": "adaptctl.mrac",
    "interactor": "adaptctl.analysis",
    "high_frequency_gain": "adaptctl.analysis",
    "relative_degrees": "adaptctl.analysis",
    "simulate": "adaptctl.analysis",
    "monte_carlo": "adaptctl.analysis",
    "hinf_bound": "adaptctl.analysis",
    "lyapunov_certificate": "adaptctl.analysis",
    "l2_gain": "adaptctl.analysis",
    "aircraft_lateral": "adaptctl.plants",
    "perturbed_plant": "adaptctl.plants",
    "five_bar_robot": "adaptctl.plants",
    "five_bar_dae": "adaptctl.plants",
    "deadzone": "adaptctl.blocks",
    "backlash": "adaptctl.blocks",
    "hysteresis": "adaptctl.blocks",
    "AdaptctlError": "adaptctl.analysis.errors",
}
_SUBPACKAGES = ("analysis", "blocks", "plants", "mrac")

__all__ = ["__version__", *_SUBPACKAGES, *_ENTRY_POINTS]


def __getattr__(name: str):
    if name in _SUBPACKAGES:
        return importlib.import_module(f"{__name__}.{name}")
    if name in _ENTRY_POINTS:
        value = getattr(importlib.import_module(_ENTRY_POINTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
