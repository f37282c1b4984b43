"""Reference scenarios of the library: the papers' examples as runnable, checked programs.

Each module in this package that defines ``SCENARIO`` (a :class:`Scenario`) is one scenario;
:func:`scenarios` collects them, so adding a scenario never touches this file.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["Scenario", "ScenarioResult", "scenarios"]


@dataclass
class ScenarioResult:
    """What a scenario run produces.

    Attributes
    ----------
    metrics : dict
        JSON-serialisable payload printed by ``adaptctl run NAME --json``; always holds
        ``"scenario"``.
    summary : str
        Human-readable text printed without ``--json``.
    plot : callable, optional
        ``plot(outdir) -> list[Path]`` writes PNG figures into ``outdir`` and returns their paths.
    """

    metrics: dict[str, Any]
    summary: str
    plot: Callable[[Path], list[Path]] | None = None


@dataclass
class Scenario:
    """A named, runnable reference scenario.

    Attributes
    ----------
    name : str
        Command-line name, e.g. ``"aircraft-mrac"``.
    summary : str
        One line for ``--help`` and the report.
    run : callable
        ``run(**options) -> ScenarioResult``; options are the parsed arguments added by
        ``add_arguments`` (as keyword arguments) plus ``t_final``.
    add_arguments : callable, optional
        ``add_arguments(parser)`` adds scenario-specific options.
    report_options : dict
        Options used by ``adaptctl report`` (e.g. shorter horizons).
    papers : str
        Equations and algorithms of the papers the scenario exercises, for the report.
    """

    name: str
    summary: str
    run: Callable[..., ScenarioResult]
    add_arguments: Callable[[argparse.ArgumentParser], None] | None = None
    report_options: dict[str, Any] = field(default_factory=dict)
    papers: str = ""
    order: int = 100


def scenarios() -> dict[str, Scenario]:
    """All scenarios, by name, in report order."""
    found = []
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        scenario = getattr(module, "SCENARIO", None)
        if isinstance(scenario, Scenario):
            found.append(scenario)
    found.sort(key=lambda s: (s.order, s.name))
    return {s.name: s for s in found}
