"""Markdown text for Rerun text documents: recording summary and validation table.

Everything read from a file (channel names, units, metadata, model names) goes through
:func:`groanlab.viz.content.markdown_escape`, so ``<script>`` or ``|`` in a channel name
shows literally and cannot break the tables.
"""

from __future__ import annotations

from collections.abc import Mapping
from datetime import UTC, datetime, timedelta
from typing import Any

from groanlab.recording import Recording
from groanlab.viz.content import (
    format_value,
    kind_of,
    markdown_escape,
    metric_status,
    verdict_line,
)

esc = markdown_escape


def number(value: Any, digits: int = 4) -> str:
    """:func:`~groanlab.viz.content.format_value`, with text (not numbers) escaped."""
    text = format_value(value, digits)
    return esc(text) if isinstance(value, str) else text


def iso_start(start_ns: int | None) -> str | None:
    """Absolute start time as ISO 8601 UTC with microseconds, or ``None``."""
    if start_ns is None:
        return None
    seconds, nanos = divmod(int(start_ns), 10**9)
    moment = datetime.fromtimestamp(seconds, tz=UTC) + timedelta(microseconds=nanos // 1000)
    return moment.isoformat(timespec="microseconds")


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


def _scalars(data: Mapping[str, Any]) -> list[list[str]]:
    return [[esc(k), number(v)] for k, v in data.items()
            if isinstance(v, int | float | str | bool) or v is None]


def recording_markdown(rec: Recording, analysis: Any = None) -> str:
    """Summary of a recording: source, start, conditions, channels with their history,
    and the scalar results of its analysis."""
    kind = kind_of(rec)
    meta = rec.meta
    lines = [f"# {kind} recording", ""]
    facts = [["source", esc(meta.get("source") or "-")],
             ["format", esc(meta.get("format") or "-")],
             ["start (UTC)", esc(iso_start(rec.start_ns) or "unknown")],
             ["duration (s)", number(rec.duration)]]
    if meta.get("model"):
        facts.append(["model", esc(meta["model"])])
    for name, value in (meta.get("conditions") or {}).items():
        facts.append([esc(name), number(value)])
    lines += [*_table(["field", "value"], facts), ""]
    rows = [[esc(s.name), esc(s.role or "-"), esc(s.unit or "-"), str(s.n), number(s.rate),
             esc("; ".join(s.history) or "-")] for s in rec]
    lines += ["## Channels", ""]
    lines += _table(["channel", "role", "unit", "samples", "rate (Hz)", "history"], rows)
    for warning in meta.get("warnings") or []:
        lines.append(f"- warning: {esc(warning)}")
    if analysis is not None:
        lines += ["", "## Analysis", "",
                  *_table(["result", "value"], _scalars(analysis.to_dict()))]
    return "\n".join(lines) + "\n"


def validation_markdown(validation: Mapping[str, Any]) -> str:
    """Verdict, model and parameters, and the metric table of a validation result."""
    lines = [f"# Validation: {esc(verdict_line(validation))}", ""]
    model = validation.get("model") or {}
    if model:
        lines.append(f"model **{esc(model.get('name', '-'))}**, friction "
                     f"{esc(model.get('friction', '-'))}")
        lines.append("")
    rows = []
    for name, m in (validation.get("metrics") or {}).items():
        rows.append([esc(name), number(m.get("value")), number(m.get("tolerance")),
                     number(m.get("uncertainty")), esc(m.get("unit") or "-"),
                     {"fail": "**FAIL**"}.get(metric_status(m), metric_status(m)),
                     esc(m.get("description") or "-")])
    lines += _table(["metric", "value", "tolerance", "uncertainty", "unit", "result",
                     "criterion"], rows)
    from groanlab.viz.facts import RULE

    lines += ["", esc(RULE)]
    params = model.get("params") or {}
    if params:
        lines += ["", "## Parameters", ""]
        lines += _table(["parameter", "value"], [[esc(k), number(v)] for k, v in params.items()])
    return "\n".join(lines) + "\n"


def _rows_table(header: list[str], rows: list) -> list[str]:
    return _table(header, [[esc(r.name), esc(r.value), esc(r.unit or "-"), esc(r.note or "-")]
                           for r in rows])


def conditions_markdown(measured: Recording | None, validation: Mapping[str, Any] | None,
                        analysis: Any = None, simulated: Recording | None = None) -> str:
    """Operating conditions with their sources, model parameters and friction
    coefficients with units, and the settings (:mod:`groanlab.viz.facts`)."""
    from groanlab.viz import facts

    lines = ["# Conditions, model and settings", ""]
    lines += _rows_table(["condition", "value", "unit", "source"],
                         facts.conditions(measured, validation))
    structure, friction = facts.parameters(facts.model_of(validation, simulated))
    for title, rows in (("Model parameters", structure), ("Friction coefficients", friction),
                        ("Settings", facts.settings(analysis, validation))):
        if rows:
            lines += ["", f"## {title}", "", *_rows_table(["name", "value", "unit", "meaning"],
                                                           rows)]
    return "\n".join(lines) + "\n"
