"""The campaign overview: one self-contained HTML page, its figures and CSV tables.

:func:`write_overview` writes into the store folder

- ``overview.html``: occurrence maps (groan rate over pressure x temperature and over
  pressure x speed, per direction), groan frequency and level against each condition,
  the trend over the stop index, and a table of every recording that sorts by any column
  (CSS only: the page runs no script; its Content-Security-Policy forbids scripts and
  every network request), linking each recording's report and ``.rrd`` when written;
- ``overview/*.png`` and ``overview/*.svg``: the same figures;
- ``recordings.csv`` (the table) and ``occurrence.csv`` (the cells of the maps).
"""

from __future__ import annotations

import csv
import functools
import io
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from groanlab._util.atomic import atomic_open, atomic_path
from groanlab.campaign import figures
from groanlab.campaign.store import RECORDING_COLUMNS
from groanlab.viz.content import format_value

OVERVIEW_FILE = "overview.html"
FIGURES_DIR = "overview"
TABLE_FILE = "recordings.csv"
CELLS_FILE = "occurrence.csv"
#: Result columns of the overview table, after the path and the conditions.
TABLE_RESULTS = ("groan", "groan_confidence", "groan_frequency_hz",
                 "stick_slip_frequency_hz", "level_rms_m_s2", "stick_fraction", "verdict",
                 "error")
#: Most condition panels per feature figure.
MAX_PANELS = 6


def _conditions(rows: list[dict[str, Any]]) -> list[str]:
    fixed = tuple(RECORDING_COLUMNS)
    names = sorted({k for r in rows for k in r if figures.is_condition(k, fixed)})
    has = [n for n in names if any(r.get(n) is not None for r in rows)]
    return (["direction"] if any(r.get("direction") for r in rows) else []) + has


def _figure_makers(rows: list[dict[str, Any]]) -> list[tuple[str, str, Callable[[], Any]]]:
    axes = figures.condition_axes(rows, tuple(RECORDING_COLUMNS))
    makers: list[tuple[str, str, Callable[[], Any]]] = []
    for other in ("temperature", "speed"):
        if "pressure" in axes and other in axes:
            x, y = axes["pressure"], axes[other]
            cells = figures.occurrence_cells(rows, x, y)
            for d in sorted({c["direction"] for c in cells}):
                makers.append((f"occurrence_{other}_{d}", f"Groan rate over {x} x {y}, {d}",
                               functools.partial(figures.occurrence_map, cells, x, y, d)))
    numeric = [c for c in _conditions(rows) if c != "direction"
               and figures._numeric(rows, c)
               and len({r.get(c) for r in rows if r.get(c) is not None}) > 1][:MAX_PANELS]
    if numeric:
        for key, label in (("groan_frequency_hz", "groan frequency (Hz)"),
                           ("level_rms_m_s2", "level RMS (m/s²)")):
            makers.append((f"{key}_vs_conditions", f"{label} of the groaning stops against "
                           "each condition",
                           functools.partial(figures.against_conditions, rows, key, label,
                                             numeric)))
    makers.append(("trend", "Groan frequency and level over the stop index "
                   "(dotted: recordings that could not be analysed)",
                   functools.partial(figures.trend, rows)))
    return makers


def _write_figures(out: Path, rows: list[dict[str, Any]]) -> tuple[list[dict], dict]:
    import matplotlib

    from groanlab import __version__

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from groanlab.viz.report.render import svg_markup

    shown, files = [], {}
    for key, caption, make in _figure_makers(rows):
        fig = make()
        for suffix in ("png", "svg"):
            path = out / FIGURES_DIR / f"{key}.{suffix}"
            with atomic_path(path) as tmp:
                mark = ({"Creator": f"groanlab {__version__}", "Date": None}
                        if suffix == "svg" else {"Software": f"groanlab {__version__}"})
                fig.savefig(tmp, format=suffix, dpi=110, metadata=mark)
            files[f"figure_{key}_{suffix}"] = path
        shown.append({"key": key, "caption": caption, "svg": svg_markup(fig, salt=key),
                      "png": f"{FIGURES_DIR}/{key}.png"})
        plt.close(fig)
    return shown, files


def _write_csv(path: Path, rows: list[dict[str, Any]], columns: list[str]) -> Path:
    """A CSV table after one ``# groanlab`` comment line (read with ``comment="#"``)."""
    from groanlab import __version__

    buf = io.StringIO()
    buf.write(f"# groanlab {__version__} campaign table (SI units; conditions as written)\n")
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for r in rows:
        writer.writerow(["" if r.get(c) is None else
                         ";".join(r[c]) if isinstance(r.get(c), list) else r[c]
                         for c in columns])
    with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(buf.getvalue())
    return path


def _ranks(rows: list[dict[str, Any]], column: str) -> list[int]:
    """Position of each row when sorted by ``column`` ascending, missing values last."""
    def key(i: int):
        v = rows[i].get(column)
        if v is None:
            return (2, 0, "")
        if isinstance(v, bool) or isinstance(v, int | float):
            return (0, float(v), "")
        return (1, 0, str(v))
    order = sorted(range(len(rows)), key=key)
    rank = [0] * len(rows)
    for pos, i in enumerate(order):
        rank[i] = pos
    return rank


def table_context(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Columns and cells of the sortable table (each row's sort position per column)."""
    columns = ["path", "stop_index", *_conditions(rows), *TABLE_RESULTS]
    columns = [c for c in columns if c in ("path", "groan") or any(r.get(c) is not None
                                                                   for r in rows)]
    ranks = {c: _ranks(rows, c) for c in columns}
    n = len(rows)
    body = []
    for i, r in enumerate(rows):
        order = "; ".join(f"--a{k}: {ranks[c][i]}; --d{k}: {n - 1 - ranks[c][i]}"
                          for k, c in enumerate(columns))
        cells = [{"column": c, "text": format_value(r.get(c)),
                  "num": isinstance(r.get(c), int | float) and not isinstance(r.get(c), bool)}
                 for c in columns]
        body.append({"order": order, "cells": cells, "error": bool(r.get("error")),
                     "groan": bool(r.get("groan")), "report": r.get("report"),
                     "rrd": r.get("rrd")})
    return {"columns": columns, "rows": body}


def _render(context: dict[str, Any]) -> str:
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("groanlab.campaign", "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined,
                             trim_blocks=True, lstrip_blocks=True)
    return env.get_template("overview.html.j2").render(**context)


def write_overview(out: str | Path, rows: list[dict[str, Any]]) -> dict[str, Path]:
    """Write ``overview.html``, its figures and the CSV tables into the store folder.

    Returns
    -------
    dict
        Name -> path of every file written.
    """
    from groanlab import __version__

    out = Path(out)
    shown, files = _write_figures(out, rows)
    all_columns = list(dict.fromkeys(
        [c for c in RECORDING_COLUMNS if c != "file_conditions"]
        + sorted({k for r in rows for k in r if k not in RECORDING_COLUMNS})))
    files["table_csv"] = _write_csv(out / TABLE_FILE, rows, all_columns)
    axes = figures.condition_axes(rows, tuple(RECORDING_COLUMNS))
    if "pressure" in axes and "temperature" in axes:
        x, y = axes["pressure"], axes["temperature"]
        files["occurrence_csv"] = _write_csv(out / CELLS_FILE,
                                             figures.occurrence_cells(rows, x, y),
                                             ["direction", x, y, "n", "n_groan", "groan_rate"])
    ok = [r for r in rows if not r.get("error")]
    context = {"version": __version__, "figures": shown, "table": table_context(rows),
               "n": len(rows), "n_groan": sum(1 for r in ok if r.get("groan")),
               "n_error": len(rows) - len(ok), "csv": TABLE_FILE,
               "generated": datetime.now(UTC).isoformat(timespec="seconds")}
    path = out / OVERVIEW_FILE
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(_render(context))
    files["overview"] = path
    return files
