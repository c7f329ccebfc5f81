"""HTML of the validation report and the batch index, from the package's jinja2 templates.

Autoescaping is on for every template, so channel names, units, metadata and model names
read from files show literally; the figures are matplotlib SVG (their text escaped by
matplotlib) marked safe. A Content-Security-Policy meta tag forbids scripts and every
network request: the page is one self-contained file. The only interactivity is CSS's:
``<details>`` parts (full-band spectra, channel tables) open and close without script.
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
from groanlab.viz import content, facts, nvh_figures
from groanlab.viz.content import format_value
from groanlab.viz.markdown import iso_start
from groanlab.viz.zoom import ZoomWindow, choose_zoom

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


def caption(description: str, drawn: nvh_figures.PanelFigure) -> str:
    """The caption of a figure, from the panels and channels it draws."""
    return (f"{description}. Panels: {'; '.join(drawn.panels)}. "
            f"Channels: {'; '.join(drawn.channels)}.")


def _band(analyses: Mapping[str, Any]) -> tuple[float, float] | None:
    for analysis in analyses.values():
        band = analysis.features.get("groan_band_hz")
        if band:
            return float(band[0]), float(band[1])
    return None


def figure_makers(recordings: Mapping[str, Recording | None], analyses: Mapping[str, Any],
                  zoom: ZoomWindow) -> list[tuple[str, str, bool, Callable[[], Any]]]:
    """``(key, description, full_band, make)`` of every report figure, in page order;
    ``full_band`` figures go in the collapsed "full band" part."""
    band = _band(analyses)
    markers = {k: a.features.get("groan_frequency_hz") for k, a in analyses.items()}
    nf = nvh_figures
    makers = [
        ("overview", "Whole record: min/max envelope (the bursts; accelerations "
         "high-passed), the zoom window shaded", False,
         lambda: nf.overview(recordings, zoom)),
        ("traces", f"Zoom {zoom.t_from:.4g}-{zoom.t_to:.4g} s ({zoom.reason}): measured and "
         "simulated overlaid, accelerations high-passed", False,
         lambda: nf.zoom_traces(recordings, analyses, zoom)),
    ]
    for part, role in (("pad", "pad_accel"), ("disc", "disc_accel")):
        makers.append((f"psd_{part}", "Welch PSD in dB on a log-frequency axis over the groan "
                       "band; dashed lines: groan frequency of each analysis", False,
                       lambda role=role: nf.psd_db(recordings, analyses, role=role,
                                                   band_hz=band, marker_hz=markers)))
    if band is not None:
        makers.append(("third_octave", "Third-octave band levels (IEC 61260-1, base 10) of "
                       "the pad acceleration over the groan band", False,
                       lambda: nf.third_octaves(recordings, analyses, band_hz=band)))
        makers.append(("spectrogram", "Spectrograms (dB) over the groan band, measured and "
                       "simulated side by side", False,
                       lambda: nf.spectrograms(recordings, band_hz=band)))
    makers.append(("phase", "Limit cycle over the zoom window", False,
                   lambda: nf.phase_portrait(recordings, analyses, zoom)))
    for part, role in (("pad", "pad_accel"), ("disc", "disc_accel"),
                       ("force", "friction_force")):
        makers.append((f"psd_{part}_full", "Welch PSD in dB over the whole frequency range",
                       True, lambda role=role: nf.psd_db(recordings, analyses, role=role,
                                                         marker_hz=markers)))
    return makers


def _figures(measured: Recording | None, simulated: Recording | None,
             analyses: Mapping[str, Any], zoom: ZoomWindow
             ) -> tuple[list[dict], list[tuple[str, str]]]:
    recordings = {"measured": measured, "simulated": simulated}
    figures, missing = [], []
    for key, description, full_band, make in figure_makers(recordings, analyses, zoom):
        try:
            drawn = make()
        except GroanlabError as exc:
            missing.append((key, str(exc)))
            continue
        for i, ax in enumerate(drawn.panel_axes):
            ax.set_gid(f"{key}-panel-{i}")
        figures.append({"key": key, "caption": caption(description, drawn),
                        "panels": "|".join(drawn.panels), "channels": "|".join(drawn.channels),
                        "full_band": full_band, "svg": svg_markup(drawn.figure, salt=key)})
    return figures, missing


def _verdict(validation: Mapping[str, Any] | None) -> tuple[str, str]:
    if not validation:
        return "no validation", "none"
    verdict = str(validation.get("verdict", "")).lower()
    return content.verdict_line(validation), verdict if verdict in content.VERDICTS else "none"


#: Section headings of the report, in page order (the PDF has the same).
SECTIONS: tuple[tuple[str, str], ...] = (
    ("verdict", "Verdict"), ("metrics", "Metrics"), ("figures", "Figures"),
    ("conditions", "Operating conditions"), ("model", "Model and friction"),
    ("settings", "Settings"), ("summary", "Recording"), ("channels", "Channels"),
    ("software", "Software"))


def report_context(*, title: str, measured: Recording | None, simulated: Recording | None,
                   analyses: Mapping[str, Any] | None,
                   validation: Mapping[str, Any] | None,
                   zoom: tuple[float, float] | None = None) -> dict[str, Any]:
    """Everything the report template shows, as plain values (escaped by the template)."""
    analyses = content.typed_analyses(analyses)
    main = measured if measured is not None else simulated
    meta = main.meta
    first = analyses.get("measured") or analyses.get("simulated")
    window = choose_zoom(main, analyses.get(content.kind_of(main)) or first, zoom=zoom)
    summary = [("source", meta.get("source") or "-"), ("format", meta.get("format") or "-"),
               ("start (UTC)", iso_start(main.start_ns) or "unknown"),
               ("duration (s)", format_value(main.duration)), ("channels", str(len(main)))]
    for kind, analysis in analyses.items():
        summary += [(f"{kind}: {k}", format_value(v)) for k, v in analysis.features.items()
                    if isinstance(v, int | float) and not isinstance(v, bool)]
    figures, missing = _figures(measured, simulated, analyses, window)
    verdict, verdict_class = _verdict(validation)
    model = facts.model_of(validation, simulated)
    structure, friction = facts.parameters(model)
    return {
        "title": title, "verdict": verdict, "verdict_class": verdict_class,
        "generated": datetime.now(UTC).isoformat(timespec="seconds"),
        "header": facts.header(measured, simulated, validation, first),
        "summary": summary, "warnings": list(meta.get("warnings") or []),
        "channel_groups": [{"kind": kind, "channels": _channels(rec)}
                           for kind, rec in (("measured", measured), ("simulated", simulated))
                           if rec is not None],
        "figures": [f for f in figures if not f["full_band"]],
        "full_band_figures": [f for f in figures if f["full_band"]],
        "missing_figures": missing, "zoom": window,
        "metrics": facts.criteria(validation or {}), "rule": facts.RULE,
        "conditions": facts.conditions(measured, validation),
        "model": [(k, format_value(v)) for k, v in model.items()
                  if k in ("name", "friction", "transient_s")],
        "params": structure, "friction_params": friction,
        "settings": facts.settings(first, validation),
        "sections": dict(SECTIONS),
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
