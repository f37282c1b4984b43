"""The report's ``index.html``: an overview, then per scenario its metrics as tables and its
figures."""

from __future__ import annotations

import html
import json
import math
from collections.abc import Iterable, Mapping
from datetime import UTC, datetime
from numbers import Number
from pathlib import Path
from typing import Any

from adaptctl.report.metrics import _json_default, _versions
from adaptctl.report.records import METRICS_FILE, Report, ScenarioRecord

__all__ = ["write_html"]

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
