"""Figures of the campaign overview (matplotlib), from the store's rows.

- :func:`occurrence_cells`: groan rate per cell of two conditions (and direction);
- :func:`occurrence_map`: that as a heat map, each cell labelled ``n_groan/n``;
- :func:`against_conditions`: a feature (groan frequency, level) over each condition;
- :func:`trend`: groan, frequency and level over the stop index.

Which columns are "pressure", "temperature" and "speed" is :func:`condition_axes`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np

#: Axis -> regular expression of the user's column names, then the SI column.
AXES: dict[str, tuple[str, str]] = {
    "pressure": (r"^(p|pressure|brake_?pressure|druck)(_.*)?$", "brake_pressure_pa"),
    "temperature": (r"^(t|temp|temperature|disc_?temp(erature)?)(_.*)?$", "disc_temperature_k"),
    "speed": (r"^(v|speed|sliding_?speed|velocity)(_.*)?$", "sliding_speed_m_s"),
}
#: Columns that are results, not conditions.
_NOT_CONDITIONS = re.compile(r"_source$")


def is_condition(name: str, fixed: Sequence[str]) -> bool:
    """Whether the store column ``name`` is a condition (not a result column or a source)."""
    return name not in fixed and not _NOT_CONDITIONS.search(name) and name != "direction"


def _numeric(rows: list[dict[str, Any]], column: str) -> bool:
    values = [r.get(column) for r in rows if r.get(column) is not None]
    return bool(values) and all(isinstance(v, int | float) and not isinstance(v, bool)
                                for v in values)


def condition_axes(rows: list[dict[str, Any]], fixed: Sequence[str]) -> dict[str, str]:
    """Axis name (``pressure``, ``temperature``, ``speed``) -> the column that holds it.

    A condition the user named (pattern or side table: ``p``, ``pressure``, ``T``,
    ``temperature``, ``speed`` ... any case, optionally with a unit suffix such as
    ``pressure_bar``) wins over the SI column (``brake_pressure_pa`` ...); only numeric
    columns with a value count.
    """
    names = sorted({k for r in rows for k in r if is_condition(k, fixed)})
    out = {}
    for axis, (pattern, si) in AXES.items():
        named = [n for n in names if n != si and re.match(pattern, n, re.IGNORECASE)
                 and _numeric(rows, n)]
        if named:
            out[axis] = named[0]
        elif si in names and _numeric(rows, si):
            out[axis] = si
    return out


def occurrence_cells(rows: list[dict[str, Any]], x: str, y: str) -> list[dict[str, Any]]:
    """Groan rate per (direction, x, y) over the rows without error.

    Returns
    -------
    list of dict
        ``{"direction", x, y, "n", "n_groan", "groan_rate"}`` sorted by direction, x, y
        (``direction`` is ``"all"`` when no row has one).
    """
    cells: dict[tuple, list[bool]] = {}
    for r in rows:
        if r.get("error") or r.get(x) is None or r.get(y) is None:
            continue
        key = (str(r.get("direction") or "all"), r[x], r[y])
        cells.setdefault(key, []).append(bool(r.get("groan")))
    return [{"direction": d, x: xv, y: yv, "n": len(v), "n_groan": sum(v),
             "groan_rate": sum(v) / len(v)}
            for (d, xv, yv), v in sorted(cells.items(), key=lambda kv: kv[0])]


def occurrence_map(cells: list[dict[str, Any]], x: str, y: str, direction: str):
    """A heat map of the groan rate over ``x`` (columns) and ``y`` (rows) for one direction."""
    import matplotlib.pyplot as plt

    mine = [c for c in cells if c["direction"] == direction]
    xs = sorted({c[x] for c in mine})
    ys = sorted({c[y] for c in mine})
    rate = np.full((len(ys), len(xs)), np.nan)
    fig, ax = plt.subplots(figsize=(1.2 + 1.1 * len(xs), 1.2 + 0.8 * len(ys)), dpi=100,
                           layout="constrained")
    for c in mine:
        i, j = ys.index(c[y]), xs.index(c[x])
        rate[i, j] = c["groan_rate"]
        ax.text(j, i, f"{c['n_groan']}/{c['n']}", ha="center", va="center", fontsize=9,
                color="white" if c["groan_rate"] > 0.6 else "black")
    image = ax.imshow(rate, origin="lower", cmap="Reds", vmin=0, vmax=1, aspect="auto")
    ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
    ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(f"groan rate, {direction}")
    fig.colorbar(image, ax=ax, label="groan rate")
    return fig


def against_conditions(rows: list[dict[str, Any]], feature: str, label: str,
                       columns: Sequence[str]):
    """``feature`` of the groaning recordings over each condition column (one panel each)."""
    import matplotlib.pyplot as plt

    n = max(1, len(columns))
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n + 0.6, 3.0), dpi=100, squeeze=False,
                             layout="constrained", sharey=True)
    groaning = [r for r in rows if r.get("groan") and r.get(feature) is not None]
    directions = sorted({str(r.get("direction") or "all") for r in groaning}) or ["all"]
    for ax, column in zip(axes[0], columns, strict=False):
        for k, d in enumerate(directions):
            pts = [(r[column], r[feature]) for r in groaning
                   if str(r.get("direction") or "all") == d and r.get(column) is not None]
            if pts:
                xs, ys = np.array(pts, dtype=float).T
                ax.plot(xs, ys, "o", ms=4, alpha=0.7, label=d, color=f"C{k}")
        ax.set_xlabel(column)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(label)
    if len(directions) > 1:
        axes[0][-1].legend(fontsize=8)
    return fig


def trend(rows: list[dict[str, Any]]):
    """Groan frequency, level and groan/no groan over the stop index."""
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8.0, 4.6), dpi=100, sharex=True,
                                      layout="constrained")
    ok = [r for r in rows if not r.get("error")]
    for ax, key, label in ((top, "groan_frequency_hz", "groan frequency (Hz)"),
                           (bottom, "level_rms_m_s2", "level RMS (m/s²)")):
        for flag, colour, name in ((True, "C3", "groan"), (False, "0.6", "no groan")):
            pts = [(r["stop_index"], r[key]) for r in ok
                   if bool(r.get("groan")) == flag and r.get(key) is not None]
            if pts:
                xs, ys = np.array(pts, dtype=float).T
                ax.plot(xs, ys, "o", ms=3.5, color=colour, label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    errors = [r["stop_index"] for r in rows if r.get("error")]
    for x in errors:
        bottom.axvline(x, color="k", lw=0.8, ls=":")
    bottom.set_xlabel("stop index")
    top.legend(fontsize=8, loc="best")
    return fig
