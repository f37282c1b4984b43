"""Running the report: each scenario with its options, recorded; :func:`render_report`."""

from __future__ import annotations

import argparse
import inspect
import math
import sys
import time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import adaptctl.scenarios as registry
from adaptctl.report.html import write_html
from adaptctl.report.metrics import _jsonable, write_metrics
from adaptctl.report.records import Report, ScenarioRecord
from adaptctl.report.staging import check_scenario_name, staged_directory
from adaptctl.scenarios import Scenario

__all__ = ["render_report", "run_scenario", "scenario_options"]


def _accepts(run: Any, name: str) -> bool:
    """True if the callable ``run`` takes a keyword argument ``name`` (or ``**kwargs``)."""
    try:
        params = inspect.signature(run).parameters.values()
    except (TypeError, ValueError):
        return True
    return any(p.name == name or p.kind is inspect.Parameter.VAR_KEYWORD for p in params)


def scenario_options(
    scenario: Scenario,
    t_final: float | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Keyword arguments for ``scenario.run`` in the report.

    The defaults of the scenario's own command-line options (as ``adaptctl run NAME`` would
    pass them), updated with ``scenario.report_options``, then with ``overrides``, then with
    ``t_final`` if given.  A scenario whose ``run`` takes no ``t_final`` (a static computation)
    gets none.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    t_final : float, optional
        Horizon override in seconds; must be positive.
    overrides : mapping, optional
        Further options that replace the report defaults.

    Returns
    -------
    dict
        The options.

    Raises
    ------
    ValueError
        If ``t_final`` is not a positive finite number.

    Examples
    --------
    >>> from adaptctl.scenarios import Scenario, ScenarioResult
    >>> s = Scenario("demo", "a demo", run=lambda t_final=10.0: ScenarioResult({}, ""),
    ...              report_options={"t_final": 5.0})
    >>> scenario_options(s)
    {'t_final': 5.0}
    >>> scenario_options(s, t_final=0.5)
    {'t_final': 0.5}
    """
    if t_final is not None and not (math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be a positive finite number of seconds, got {t_final}")
    options: dict[str, Any] = {}
    if scenario.add_arguments is not None:
        parser = argparse.ArgumentParser(add_help=False)
        scenario.add_arguments(parser)
        options.update(vars(parser.parse_args([])))
    options.update(scenario.report_options)
    options.update(overrides or {})
    if t_final is not None:
        options["t_final"] = t_final
    if options.get("t_final") is None:
        options.pop("t_final", None)
    if "t_final" in options and not _accepts(scenario.run, "t_final"):
        options.pop("t_final")
    return options


def _error_text(exc: BaseException) -> str:
    message = str(exc).strip() or repr(exc)
    return f"{type(exc).__name__}: {message}"


def run_scenario(scenario: Scenario, outdir: Path, options: Mapping[str, Any]) -> ScenarioRecord:
    """Run one scenario and write its figures into ``outdir / scenario.name``.

    An exception raised by the run or by the plotting is caught and recorded: the record's
    ``status`` is then ``"failed"`` and ``error`` holds the exception's type and message.
    Metrics that are not JSON-serialisable also mark the scenario failed.  Warnings are
    recorded, not printed.  PNG files left in the scenario's folder by an earlier report are
    removed first, so the folder holds exactly this run's figures; the scenario's name must
    be one safe path component (:func:`~adaptctl.report.staging.check_scenario_name`), so
    nothing outside ``outdir`` is touched.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    outdir : Path
        Report directory.
    options : mapping
        Keyword arguments of ``scenario.run``.

    Returns
    -------
    ScenarioRecord
        The outcome.

    Raises
    ------
    adaptctl.analysis.errors.ReportError
        If the scenario's name is not usable as a folder name (``"../x"``).

    Examples
    --------
    >>> import tempfile
    >>> from adaptctl.scenarios import Scenario, ScenarioResult
    >>> def fails(t_final=1.0):
    ...     raise ValueError(f"horizon {t_final} too short")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     ok = run_scenario(Scenario("ok", "", lambda: ScenarioResult({"x": 1}, "x = 1")),
    ...                       Path(tmp), {})
    ...     bad = run_scenario(Scenario("bad", "", fails), Path(tmp), {"t_final": 0.5})
    >>> ok.status, ok.metrics, bad.status, bad.error
    ('ok', {'x': 1}, 'failed', 'ValueError: horizon 0.5 too short')
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir = Path(outdir)
    check_scenario_name(scenario.name)
    record = ScenarioRecord(
        name=scenario.name, summary=scenario.summary, papers=scenario.papers,
        options=_jsonable(dict(options)),
    )
    start = time.perf_counter()
    figdir = outdir / scenario.name
    with warnings.catch_warnings(record=True) as caught:  # the filters in force still apply
        try:
            result = scenario.run(**options)
            record.text = str(result.summary)
            record.metrics = _jsonable(dict(result.metrics))
            if result.plot is not None:
                figdir.mkdir(parents=True, exist_ok=True)
                for stale in figdir.glob("*.png"):
                    stale.unlink()
                record.plots = _figures(result.plot(figdir), figdir, outdir)
        except Exception as exc:  # a failing scenario is reported, never fatal to the report
            record.status = "failed"
            record.error = _error_text(exc)
        finally:
            plt.close("all")
            record.seconds = time.perf_counter() - start
    record.warnings = list(dict.fromkeys(
        f"{w.category.__name__}: {w.message}" for w in caught
    ))
    return record


def _figures(paths: Iterable[str | Path], figdir: Path, outdir: Path) -> list[str]:
    """Check the figures a plot function returned; their paths relative to ``outdir``."""
    out = []
    for path in paths:
        path = Path(path)
        if not path.is_absolute():
            path = figdir / path
        if not path.is_file():
            raise FileNotFoundError(f"the plot function returned {path}, which is no file")
        try:
            rel = path.resolve().relative_to(outdir.resolve())
        except ValueError:
            raise ValueError(
                f"the plot function wrote {path} outside the report directory {outdir}"
            ) from None
        out.append(rel.as_posix())
    return out


def _progress_enabled(progress: bool | None) -> bool:
    if progress is not None:
        return progress
    return sys.stdout.isatty() and sys.stderr.isatty()


def render_report(
    outdir: str | Path,
    *,
    names: Sequence[str] | None = None,
    t_final: float | None = None,
    options: Mapping[str, Mapping[str, Any]] | None = None,
    progress: bool | None = None,
    scenarios: Mapping[str, Scenario] | None = None,
) -> Report:
    """Run the reference scenarios and write ``index.html`` and ``metrics.json``.

    Parameters
    ----------
    outdir : str or Path
        Report directory, created if needed.
    names : sequence of str, optional
        Scenarios to run, by name (default: every registered scenario, in report order).
    t_final : float, optional
        Horizon override for every scenario that has one (e.g. short runs in tests).
    options : mapping, optional
        Per-scenario option overrides, ``{name: {option: value}}``.
    progress : bool, optional
        Show a progress bar over the scenarios on standard error.  Default: only when standard
        output and standard error are terminals.
    scenarios : mapping, optional
        Scenarios by name, in report order (default: the registry,
        :func:`adaptctl.scenarios.scenarios`); a report of scenarios of your own.

    Returns
    -------
    Report
        Paths and per-scenario records; ``report.ok`` is False if any scenario failed.

    Raises
    ------
    ValueError
        For an unknown scenario name, an override for a scenario not run, or a non-positive
        ``t_final``.
    adaptctl.analysis.errors.ReportError
        If a scenario's name is not usable as a folder name, or ``outdir`` cannot be written
        or holds files that are not part of a report -- checked before any scenario runs.

    Notes
    -----
    The report is written into a staging directory next to ``outdir``, renamed to ``outdir``
    once complete (:func:`~adaptctl.report.staging.staged_directory`).  If the run is
    interrupted (``KeyboardInterrupt``) or fails, the staging directory is deleted and the
    previous report, if any, is left untouched.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from adaptctl.scenarios import Scenario, ScenarioResult
    >>> mine = Scenario("mine", "a scenario of my own",
    ...                 lambda t_final=1.0: ScenarioResult({"scenario": "mine", "T": t_final}, ""))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     report = render_report(tmp, t_final=3.0, progress=False, scenarios={"mine": mine})
    ...     sorted(p.name for p in Path(tmp).iterdir())
    ['index.html', 'metrics.json']
    >>> report.ok, report.records[0].metrics
    (True, {'scenario': 'mine', 'T': 3.0})
    """
    from tqdm import tqdm

    available = dict(registry.scenarios() if scenarios is None else scenarios)
    selected = list(available) if names is None else list(dict.fromkeys(names))
    unknown = [n for n in selected if n not in available]
    if unknown:
        raise ValueError(
            f"unknown scenario {', '.join(map(repr, unknown))}; "
            f"choose from {', '.join(available) or 'none registered'}"
        )
    stray = sorted(set(options or {}) - set(selected))
    if stray:
        raise ValueError(f"options given for scenarios that are not run: {', '.join(stray)}")
    for n in selected:
        check_scenario_name(n)
        check_scenario_name(available[n].name)
    per_scenario = {
        n: scenario_options(available[n], t_final, (options or {}).get(n)) for n in selected
    }
    outdir = Path(outdir).resolve()

    records = []
    # absolute, so that plot functions may return paths built from the directory they are given
    with staged_directory(outdir) as stage:
        bar = tqdm(
            selected, desc="scenarios", unit="scenario",
            disable=not _progress_enabled(progress), file=sys.stderr, dynamic_ncols=True,
        )
        with bar:
            for name in bar:
                bar.set_postfix_str(name)
                records.append(run_scenario(available[name], stage, per_scenario[name]))
        staged = Report(outdir=stage, records=records)
        write_metrics(staged, t_final=t_final)
        write_html(staged)
    return Report(outdir=outdir, records=records)
