"""Validation reports: one self-contained HTML file with ``results.json`` and ``junit.xml``.

:func:`write_report` writes, into one output folder::

    report.html    recording summary, channels with calibration and processing history,
                   figures (inline SVG), metric table, model and parameters, software
    results.json   the validation result (docs/design.md, JSON shapes) plus the analyses
    junit.xml      one test case per metric (only with a validation result)
    report.pdf     the page printed by headless Chromium (when Chromium is on PATH)

:func:`write_index` writes ``index.html`` for a batch, linking each recording's report;
:func:`report_dir` gives each recording its own sub-folder with a sanitised name. Every
file is written atomically; nothing is written outside the chosen folder.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from groanlab._util.atomic import atomic_open, make_folder
from groanlab._util.jsonable import to_jsonable
from groanlab.errors import GroanlabError
from groanlab.recording import Recording
from groanlab.viz.content import VERDICTS, safe_filename, typed_analyses, verdict_line
from groanlab.viz.report.junit import junit_xml
from groanlab.viz.report.pdf import PDF_FILE, chromium_path, print_pdf
from groanlab.viz.report.render import render_index, render_report

REPORT_FILE = "report.html"
RESULTS_FILE = "results.json"
JUNIT_FILE = "junit.xml"
INDEX_FILE = "index.html"


def _output_dir(out_dir: str | os.PathLike) -> Path:
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise GroanlabError(f"out_dir {out}: exists and is not a folder",
                            parameters=("out_dir",))
    if out.suffix.lower() in (".html", ".json", ".xml", ".rrd"):
        raise GroanlabError(f"out_dir {out}: a report is a folder (report.html, "
                            "results.json and junit.xml go inside it)", parameters=("out_dir",))
    return make_folder(out, parameter="out_dir")


def report_dir(out_dir: str | os.PathLike, name: str) -> Path:
    """The sub-folder of ``out_dir`` for the recording ``name``: ``name`` sanitised as a
    whole (separators become ``_``, so ``a/run1.csv`` and ``b/run1.csv`` stay apart), always
    directly inside ``out_dir``. Pass the file name or the path relative to the batch."""
    base = Path(out_dir).resolve()
    target = (base / safe_filename(name)).resolve()
    if target.parent != base:
        raise GroanlabError(f"report folder for {name!r} would leave {out_dir}")
    return target


@dataclass(frozen=True)
class ReportFiles:
    """The files :func:`write_report` wrote.

    Attributes
    ----------
    report, results : Path
        ``report.html`` and ``results.json``.
    junit : Path or None
        ``junit.xml`` (only with a validation).
    pdf : Path or None
        ``report.pdf`` (only when printed).
    """

    report: Path
    results: Path
    junit: Path | None = None
    pdf: Path | None = None

    @property
    def paths(self) -> dict[str, Path]:
        """Name -> path of every file written (``report``, ``results``, ``junit``,
        ``pdf``)."""
        named = {"report": self.report, "results": self.results, "junit": self.junit,
                 "pdf": self.pdf}
        return {name: path for name, path in named.items() if path is not None}

    def to_dict(self) -> dict[str, str]:
        """JSON form: name -> path of every file written."""
        return {name: str(path) for name, path in self.paths.items()}


def _validation_dict(validation: Any) -> dict[str, Any] | None:
    if validation is None:
        return None
    if isinstance(validation, Mapping):
        return dict(validation)
    return dict(validation.to_dict())


def write_report(out_dir: str | os.PathLike, *, measured: Recording | None = None,
                 simulated: Recording | None = None, analyses: Mapping[str, Any] | None = None,
                 validation: Any = None, title: str | None = None,
                 zoom: tuple[float, float] | None = None,
                 pdf: bool | None = None) -> ReportFiles:
    """Write ``report.html``, ``results.json``, (with a validation) ``junit.xml`` and
    (with Chromium) ``report.pdf``.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created if needed).
    measured, simulated : Recording, optional
        The measured recording and the model run alongside it (at least one).
    analyses : mapping, optional
        ``"measured"``/``"simulated"`` -> :class:`~groanlab.analysis.Analysis`.
    validation : dict or object with ``to_dict()``, optional
        The validation result in the shape docs/design.md gives.
    title : str, optional
        Report title; default the recording's file name.
    zoom : (float, float), optional
        Zoom window of the time traces (s, ``--zoom A:B``); default 5 cycles from the
        breakaway nearest the middle of the longest episode
        (:func:`groanlab.viz.zoom.choose_zoom`).
    pdf : bool, optional
        Also print ``report.pdf`` with headless Chromium: ``None`` (default) when
        Chromium is on PATH, ``True`` to require it (an error without), ``False`` never.

    Returns
    -------
    ReportFiles
        The paths written (``junit`` only with a validation, ``pdf`` only when printed).
    """
    main = measured if measured is not None else simulated
    if main is None:
        raise GroanlabError("report: give a measured and/or a simulated recording")
    out = _output_dir(out_dir)
    result = _validation_dict(validation)
    source = main.meta.get("source")
    title = title or (Path(str(source)).name if source else "recording")
    analyses = typed_analyses(analyses)
    html = render_report(title=title, measured=measured, simulated=simulated,
                         analyses=analyses, validation=result, zoom=zoom)
    report, results = out / REPORT_FILE, out / RESULTS_FILE
    with atomic_open(report, "w", encoding="utf-8") as fh:
        fh.write(html)
    printed = None
    if pdf or (pdf is None and chromium_path() is not None):
        printed = print_pdf(html, out / PDF_FILE)
    from groanlab import __version__

    document = dict(result or {"verdict": None, "metrics": {}})
    document.setdefault("software", {"groanlab": __version__})  # the mark of its output
    document.setdefault("analyses", {kind: a.to_dict() for kind, a in analyses.items()})
    with atomic_open(results, "w", encoding="utf-8") as fh:
        json.dump(to_jsonable(document), fh, indent=2, allow_nan=False)
        fh.write("\n")
    junit = None
    if result is not None:
        junit = out / JUNIT_FILE
        with atomic_open(junit, "wb") as fh:
            fh.write(junit_xml(result, suite=title))
    return ReportFiles(report, results, junit, printed)


def write_index(out_dir: str | os.PathLike,
                entries: Sequence[Mapping[str, Any]]) -> Path:
    """Write ``index.html`` linking each recording's report.

    Parameters
    ----------
    out_dir : path-like
        The batch output folder.
    entries : sequence of mapping
        One per recording: ``name`` (str), ``report`` (path of its ``report.html``, inside
        ``out_dir``; ``None`` when it failed), ``validation`` (the result dict, optional)
        and ``error`` (why it failed, optional).

    Returns
    -------
    Path
        The index file.
    """
    out = _output_dir(out_dir)
    base = out.resolve()
    rows = []
    for entry in entries:
        result = _validation_dict(entry.get("validation")) or {}
        href = None
        if entry.get("report") is not None:
            target = Path(entry["report"]).resolve()
            if not target.is_relative_to(base):
                raise GroanlabError(f"index: report {entry['report']} is outside {out_dir}")
            href = target.relative_to(base).as_posix()
        verdict = str(result.get("verdict", "")).lower()
        rows.append({"name": str(entry.get("name", "")), "href": href,
                     "verdict": verdict.upper() if verdict else "error",
                     "verdict_class": verdict if verdict in VERDICTS else "none",
                     "metrics": verdict_line(result).split(" ", 1)[1].strip("()")
                     if result else "-",
                     "error": str(entry.get("error") or "no report")})
    path = out / INDEX_FILE
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(render_index(rows))
    return path


__all__ = ["ReportFiles", "report_dir", "write_index", "write_report"]
