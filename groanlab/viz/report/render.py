"""HTML of the validation report and the batch index, from the package's jinja2 templates.

Autoescaping is on for every template, so channel names, units, metadata and model names
read from files show literally; the figures are matplotlib SVG (their text escaped by
matplotlib) marked safe. A Content-Security-Policy meta tag forbids scripts and every
network request: the page is one self-contained file.
"""

from __future__ import annotations

import io
import platform
from collections.abc import Callable, Mapping
from datetime import UTC, datetime
from importlib import metadata
from typing import Any

from groanlab import __version__
from groanlab.errors import GroanlabError
from groanlab.recording import Recording
from groanlab.viz import content, plots
from groanlab.viz.content import format_value
from groanlab.viz.markdown import iso_start

#: Libraries whose versions every report lists (distribution names).
SOFTWARE = ("numpy", "scipy", "numba", "rerun-sdk", "matplotlib", "pandas")


def environment():
    """The jinja2 environment over ``report/templates`` (autoescape on, strict undefined)."""
    import jinja2

    return jinja2.Environment(loader=jinja2.PackageLoader("groanlab.viz.report", "templates"),
                              autoescape=True, undefined=jinja2.StrictUndefined,
                              trim_blocks=True, lstrip_blocks=True)


def svg_markup(fig, *, salt: str) -> Any:
    """A matplotlib figure as inline ``<svg>`` markup (text as paths: no fonts to load).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    salt : str
        Makes the SVG's internal ids unique within the page.
    """
    import matplotlib
    from markupsafe import Markup

    buf = io.StringIO()
    with matplotlib.rc_context({"svg.hashsalt": salt, "svg.fonttype": "path"}):
        fig.savefig(buf, format="svg", metadata={"Date": None})
    text = buf.getvalue()
    return Markup(text[text.index("<svg"):])


def software_versions(extra: Mapping[str, Any] | None = None) -> dict[str, str]:
    """groanlab, Python and library versions (``extra`` entries, e.g. from the validation
    result, win)."""
    found = {"groanlab": __version__, "python": platform.python_version()}
    for dist in SOFTWARE:
        try:
            found[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            found[dist] = "not installed"
    found.update({str(k): str(v) for k, v in (extra or {}).items()})
    return found


def _channels(rec: Recording) -> list[dict[str, Any]]:
    return [{"name": s.name, "role": s.role or "-", "unit": s.unit or "-", "samples": s.n,
             "rate": format_value(s.rate), "calibration": s.meta.get("calibration", "-"),
             "history": list(s.history)} for s in rec]


def _figures(measured: Recording | None, simulated: Recording | None,
             analyses: Mapping[str, Any]) -> tuple[list[dict], list[tuple[str, str]]]:
    pair = {"measured": measured, "simulated": simulated}
    makers: list[tuple[str, str, Callable[[], Any]]] = [
        ("traces", "Time traces: pad and disc acceleration, relative velocity, friction force",
         lambda: plots.time_traces(**pair)),
        *((f"psd_{part}", f"Welch PSD of the {what}",
           lambda role=role: plots.psd_overlay(**pair, analyses=analyses, role=role))
          for part, role, what in (("pad", "pad_accel", "pad acceleration"),
                                   ("disc", "disc_accel", "disc acceleration"),
                                   ("force", "friction_force", "friction force"))),
        ("stick", "Stick phases and breakaways",
         lambda: plots.stick_timeline(**pair, analyses=analyses)),
        ("phase", "Phase portrait (limit cycle)",
         lambda: plots.phase_portrait(**pair, analyses=analyses)),
    ]
    figures, missing = [], []
    for key, caption, make in makers:
        try:
            fig = make()
        except GroanlabError as exc:
            missing.append((key, str(exc)))
            continue
        figures.append({"key": key, "caption": caption, "svg": svg_markup(fig, salt=key)})
    return figures, missing


def _metrics(validation: Mapping[str, Any]) -> list[dict[str, Any]]:
    return [{"name": name, "value": format_value(m.get("value")),
             "tolerance": format_value(m.get("tolerance")),
             "uncertainty": format_value(m.get("uncertainty")), "unit": m.get("unit") or "-",
             "passed": bool(m.get("pass")), "status": content.metric_status(m),
             "description": m.get("description") or ""}
            for name, m in (validation.get("metrics") or {}).items()]


def _verdict(validation: Mapping[str, Any] | None) -> tuple[str, str]:
    if not validation:
        return "no validation", "none"
    verdict = str(validation.get("verdict", "")).lower()
    return content.verdict_line(validation), verdict if verdict in content.VERDICTS else "none"


def report_context(*, title: str, measured: Recording | None, simulated: Recording | None,
                   analyses: Mapping[str, Any] | None,
                   validation: Mapping[str, Any] | None) -> dict[str, Any]:
    """Everything the report template shows, as plain values (escaped by the template)."""
    analyses = analyses or {}
    main = measured if measured is not None else simulated
    meta = main.meta
    summary = [("source", meta.get("source") or "-"), ("format", meta.get("format") or "-"),
               ("start (UTC)", iso_start(main.start_ns) or "unknown"),
               ("duration (s)", format_value(main.duration)), ("channels", str(len(main)))]
    conditions = meta.get("conditions") or {}
    summary += [(f"condition: {k}", format_value(v)) for k, v in conditions.items()]
    for kind, analysis in analyses.items():
        data = analysis if isinstance(analysis, Mapping) else analysis.to_dict()
        summary += [(f"{kind}: {k}", format_value(v)) for k, v in data.items()
                    if isinstance(v, int | float) and not isinstance(v, bool)]
    figures, missing = _figures(measured, simulated, analyses)
    verdict, verdict_class = _verdict(validation)
    model = (validation or {}).get("model") or {}
    if not model and simulated is not None and simulated.meta.get("model"):
        model = {"name": simulated.meta["model"], "params": simulated.meta.get("params", {})}
    return {
        "title": title, "verdict": verdict, "verdict_class": verdict_class,
        "generated": datetime.now(UTC).isoformat(timespec="seconds"),
        "summary": summary, "warnings": list(meta.get("warnings") or []),
        "channel_groups": [{"kind": kind, "channels": _channels(rec)}
                           for kind, rec in (("measured", measured), ("simulated", simulated))
                           if rec is not None],
        "figures": figures, "missing_figures": missing,
        "metrics": _metrics(validation or {}),
        "model": [(k, format_value(v)) for k, v in model.items() if k != "params"
                  and not isinstance(v, Mapping | list)],
        "params": [(k, format_value(v)) for k, v in (model.get("params") or {}).items()],
        "software": software_versions((validation or {}).get("software")),
        "has_junit": validation is not None,
    }


def render_report(**context_args: Any) -> str:
    """The report's HTML; arguments as for :func:`report_context`."""
    return environment().get_template("report.html.j2").render(**report_context(**context_args))


def render_index(entries: list[dict[str, Any]]) -> str:
    """The batch index page; ``entries`` as built by :func:`groanlab.viz.report.write_index`."""
    passed = sum(1 for e in entries if e["verdict_class"] == "pass")
    from groanlab import __version__

    return environment().get_template("index.html.j2").render(
        entries=entries, passed=passed, version=__version__,
        generated=datetime.now(UTC).isoformat(timespec="seconds"))
