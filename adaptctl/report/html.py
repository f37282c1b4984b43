"""The report's ``index.html``: an overview, then per scenario its metrics as tables and its
figures."""

from __future__ import annotations

import argparse
import html
import inspect
import json
import math
import sys
import time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from numbers import Number
from pathlib import Path
from typing import Any

import adaptctl.scenarios as registry
from adaptctl.report.metrics import _json_default, _jsonable, _versions, write_metrics
from adaptctl.report.records import METRICS_FILE, Report, ScenarioRecord
from adaptctl.scenarios import Scenario

__all__ = [
    "Report",
    "ScenarioRecord",
    "render_report",
    "run_scenario",
    "scenario_options",
    "write_html",
    "write_metrics",
]


# --------------------------------------------------------------------------------------------
# running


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
    removed first, so the folder holds exactly this run's figures.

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
    per_scenario = {
        n: scenario_options(available[n], t_final, (options or {}).get(n)) for n in selected
    }
    # absolute, so that plot functions may return paths built from the directory they are given
    outdir = Path(outdir).resolve()
    outdir.mkdir(parents=True, exist_ok=True)

    records = []
    bar = tqdm(
        selected, desc="scenarios", unit="scenario", disable=not _progress_enabled(progress),
        file=sys.stderr, dynamic_ncols=True,
    )
    with bar:
        for name in bar:
            bar.set_postfix_str(name)
            records.append(run_scenario(available[name], outdir, per_scenario[name]))
    report = Report(outdir=outdir, records=records)
    write_metrics(report, t_final=t_final)
    write_html(report)
    return report


# --------------------------------------------------------------------------------------------
# index.html

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 70em; color: #222;
       line-height: 1.4; padding: 0 1em; }
h1 { border-bottom: 2px solid #345; padding-bottom: .2em; }
h2 { margin-top: 2.2em; border-bottom: 1px solid #bbb; }
h3 { margin-bottom: .3em; }
table { border-collapse: collapse; margin: .4em 0 1em 0; }
th, td { border: 1px solid #ccc; padding: .2em .6em; text-align: left; vertical-align: top; }
th { background: #eef2f6; }
th a { white-space: nowrap; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
table.matrix td { border: none; padding: 0 .5em; text-align: right; white-space: nowrap;
                  font-variant-numeric: tabular-nums; }
table.matrix { border-left: 2px solid #444; border-right: 2px solid #444; margin: 0; }
.ok { color: #17632a; font-weight: bold; }
.failed { color: #b00020; font-weight: bold; }
pre { background: #f6f6f6; padding: .6em; overflow-x: auto; }
pre.error { background: #fdecee; color: #b00020; }
.figures { display: flex; flex-wrap: wrap; gap: 1em; }
figure { flex: 1 1 28em; max-width: calc(50% - .5em); margin: 0; }
figure img { width: 100%; height: auto; border: 1px solid #ddd; }
.scroll { overflow-x: auto; }
figcaption { font-size: .85em; color: #555; }
.papers { background: #f3f7ee; border-left: 4px solid #6a8f3a; padding: .4em .8em; }
"""

_MAX_INLINE = 8
_MAX_MATRIX = 12
_MAX_CASES = 8
_MAX_COLUMNS = 10


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _is_number(value: Any) -> bool:
    return isinstance(value, Number) and not isinstance(value, bool)


def _fmt_number(value: Any) -> str:
    if isinstance(value, int):
        return str(value)
    if isinstance(value, complex):
        return f"{value.real:.4g}{value.imag:+.4g}j"
    value = float(value)
    if math.isnan(value) or math.isinf(value):
        return str(value)
    if value == 0:
        return "0"
    return f"{value:.4g}"


def _is_matrix(value: Any) -> bool:
    """A short list of equally long short rows of numbers (or of strings, e.g. polynomials)."""
    if not (
        isinstance(value, list | tuple)
        and 0 < len(value) <= _MAX_MATRIX
        and all(isinstance(row, list | tuple) for row in value)
        and len({len(row) for row in value}) == 1
        and 0 < len(value[0]) <= _MAX_MATRIX
    ):
        return False
    entries = [x for row in value for x in row]
    return all(_is_number(x) for x in entries) or all(isinstance(x, str) for x in entries)


def _cell(x: Any) -> str:
    return _e(x) if isinstance(x, str) else _fmt_number(x)


def _is_leaf(value: Any) -> bool:
    return not isinstance(value, Mapping)


def _leaf_html(value: Any) -> str:
    """One metric value as HTML: numbers formatted, short vectors inline, matrices as grids."""
    if value is None:
        return "&mdash;"
    if isinstance(value, bool):
        return "true" if value else "false"
    if _is_number(value):
        return _fmt_number(value)
    if isinstance(value, str):
        return _e(value)
    if _is_matrix(value):
        rows = "".join(
            "<tr>" + "".join(f"<td>{_cell(x)}</td>" for x in row) + "</tr>" for row in value
        )
        return f'<table class="matrix">{rows}</table>'
    if isinstance(value, list | tuple) and all(_is_number(x) for x in value):
        shown = ", ".join(_fmt_number(x) for x in value[:_MAX_INLINE])
        if len(value) > _MAX_INLINE:
            shown += f", &hellip; ({len(value)} values)"
        return f"[{shown}]"
    if isinstance(value, list | tuple) and all(isinstance(x, str) for x in value):
        return _e(", ".join(value))
    text = json.dumps(value, default=_json_default)
    if len(text) > 300:
        text = text[:300] + " …"
    return f"<code>{_e(text)}</code>"


def _is_record_table(value: Any) -> bool:
    """Two or more records (mappings of a few leaf values each), e.g. one per design."""
    return (
        isinstance(value, Mapping)
        and len(value) >= 2
        and all(isinstance(v, Mapping) and v for v in value.values())
        and all(_is_leaf(x) for v in value.values() for x in v.values())
        and len({k for v in value.values() for k in v}) <= _MAX_COLUMNS
    )


def _record_table_html(records: Mapping[str, Mapping[str, Any]]) -> str:
    columns: list[str] = []
    for rec in records.values():
        columns += [k for k in rec if k not in columns]
    head = "<tr><th></th>" + "".join(f"<th>{_e(c)}</th>" for c in columns) + "</tr>"
    body = ""
    for row_name, rec in records.items():
        cells = ""
        for c in columns:
            v = rec.get(c)
            cls = ' class="num"' if _is_number(v) else ""
            cells += f"<td{cls}>{_leaf_html(v)}</td>"
        body += f"<tr><th>{_e(row_name)}</th>{cells}</tr>"
    return f"<table>{head}{body}</table>"


def _flatten(mapping: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """``[(dotted key, leaf value), ...]`` of a nested mapping, in order."""
    out: list[tuple[str, Any]] = []
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            out += _flatten(value, name + ".")
        else:
            out.append((name, value))
    return out


def _is_case_table(value: Any) -> bool:
    """A few named cases (mappings, possibly nested) to compare side by side."""
    return (
        isinstance(value, Mapping)
        and 2 <= len(value) <= _MAX_CASES
        and all(isinstance(v, Mapping) and v for v in value.values())
    )


def _case_table_html(cases: Mapping[str, Mapping[str, Any]]) -> str:
    """One column per case, one row per (dotted) metric."""
    flat = {name: dict(_flatten(case)) for name, case in cases.items()}
    rows: list[str] = []
    for f in flat.values():
        rows += [k for k in f if k not in rows]
    head = "<tr><th></th>" + "".join(f"<th>{_e(c)}</th>" for c in cases) + "</tr>"
    body = ""
    for row in rows:
        cells = ""
        for f in flat.values():
            v = f.get(row)
            cls = ' class="num"' if _is_number(v) else ""
            cells += f"<td{cls}>{_leaf_html(v)}</td>"
        body += f"<tr><th>{_e(row)}</th>{cells}</tr>"
    return f"<table>{head}{body}</table>"


def _metrics_html(metrics: Mapping[str, Any], depth: int = 0) -> str:
    """Leaves in a key/value table; records as a grid (a row per record), a few nested cases
    side by side (a column per case); other mappings as nested sections."""
    leaves = [(k, v) for k, v in metrics.items()
              if _is_leaf(v) and not (depth == 0 and k == "scenario")]
    parts = []
    if leaves:
        rows = "".join(
            f"<tr><th>{_e(k)}</th><td{' class=num' if _is_number(v) else ''}>"
            f"{_leaf_html(v)}</td></tr>"
            for k, v in leaves
        )
        parts.append(f"<table>{rows}</table>")
    level = min(4 + depth, 6)
    for key, value in metrics.items():
        if not isinstance(value, Mapping):
            continue
        parts.append(f"<h{level}>{_e(key)}</h{level}>")
        if _is_record_table(value):
            parts.append(_record_table_html(value))
        elif _is_case_table(value):
            parts.append(_case_table_html(value))
        elif value:
            parts.append(_metrics_html(value, depth + 1))
        else:
            parts.append("<p>&mdash;</p>")
    return "\n".join(parts)


def _options_text(options: Mapping[str, Any]) -> str:
    if not options:
        return "defaults"
    return ", ".join(f"{k} = {v}" for k, v in options.items())


def _scenario_html(record: ScenarioRecord) -> str:
    status = (
        '<span class="ok">ok</span>' if record.status == "ok"
        else '<span class="failed">failed</span>'
    )
    parts = [
        f'<section id="{_e(record.name)}">',
        f"<h2>{_e(record.name)}</h2>",
        f"<p>{_e(record.summary)}</p>",
        f"<p>Status: {status} &middot; {record.seconds:.1f} s &middot; "
        f"options: <code>{_e(_options_text(record.options))}</code></p>",
    ]
    if record.papers:
        parts.append(f'<p class="papers"><b>Paper equations:</b> {_e(record.papers)}</p>')
    if record.error is not None:
        parts.append(f'<pre class="error">{_e(record.error)}</pre>')
    if record.warnings:
        items = "".join(f"<li><code>{_e(w)}</code></li>" for w in record.warnings)
        parts.append(f'<details><summary>{len(record.warnings)} warning(s)</summary>'
                     f"<ul>{items}</ul></details>")
    if record.metrics:
        parts.append("<h3>Metrics</h3>")
        parts.append(f'<div class="scroll">{_metrics_html(record.metrics)}</div>')
    if record.text and record.status == "ok":
        parts.append("<h3>Summary</h3>")
        parts.append(f"<pre>{_e(record.text)}</pre>")
    if record.plots:
        parts.append("<h3>Figures</h3>")
        parts.append('<div class="figures">')
        for rel in record.plots:
            caption = Path(rel).stem.replace("_", " ")
            parts.append(
                f'<figure><a href="{_e(rel)}"><img src="{_e(rel)}" alt="{_e(caption)}" '
                f'loading="eager"></a><figcaption>{_e(caption)}</figcaption></figure>'
            )
        parts.append("</div>")
    parts.append("</section>")
    return "\n".join(parts)


def _overview_html(records: Iterable[ScenarioRecord]) -> str:
    rows = ""
    for r in records:
        cls = "ok" if r.status == "ok" else "failed"
        rows += (
            f'<tr><th><a href="#{_e(r.name)}">{_e(r.name)}</a></th>'
            f'<td class="{cls}">{_e(r.status)}</td><td>{_e(r.summary)}</td>'
            f"<td>{_e(r.papers) or '&mdash;'}</td>"
            f'<td class="num">{r.seconds:.1f}</td><td class="num">{len(r.plots)}</td></tr>'
        )
    return (
        "<table><tr><th>scenario</th><th>status</th><th>what</th>"
        "<th>paper equations and algorithms</th><th>time [s]</th><th>figures</th></tr>"
        f"{rows}</table>"
    )


def write_html(report: Report) -> Path:
    """Write ``index.html``: an overview table, then one section per scenario.

    The page is self-contained: inline style, no script, figures linked by relative paths.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     rec = ScenarioRecord("demo", "a demo", "eq. (1)", {}, metrics={"K": [[1, 0], [0, 2]]})
    ...     page = write_html(Report(Path(tmp), [rec])).read_text()
    >>> 'id="demo"' in page, '<table class="matrix">' in page, "<script" in page
    (True, True, False)
    """
    versions = _versions()
    failed = report.failed
    verdict = (
        f'<p class="ok">All {len(report.records)} scenarios ran.</p>' if not failed
        else f'<p class="failed">{len(failed)} of {len(report.records)} scenarios failed: '
        f"{_e(', '.join(r.name for r in failed))}.</p>"
    )
    version_text = ", ".join(f"{k} {v}" for k, v in versions.items())
    stamp = datetime.now(UTC).isoformat(timespec="seconds")
    body = "\n".join(_scenario_html(r) for r in report.records)
    page = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>adaptctl reference report</title>
<style>{_CSS}</style>
</head>
<body>
<h1>adaptctl reference report</h1>
<p>Reference scenarios of multivariable adaptive control: interactor matrices and
high-frequency gains, MIMO MRAC with adaptive actuator-nonlinearity compensation
(Tao &amp; Burkholder, 2011), adaptive almost disturbance decoupling of a five-bar robot
(Abareghi, 2015). Metrics of every scenario are also in <a href="{METRICS_FILE}">{METRICS_FILE}</a>.
</p>
{verdict}
<div class="scroll">{_overview_html(report.records)}</div>
{body}
<hr>
<p><small>Generated {_e(stamp)} with {_e(version_text)}.</small></p>
</body>
</html>
"""
    report.index.write_text(page, encoding="utf-8")
    return report.index
