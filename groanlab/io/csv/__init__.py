"""CSV/TSV recordings: delimited text with a time column or a declared sample rate.

What is read (the layout is found by :mod:`groanlab.io.csv.layout`):

- delimiters tab, ``;``, ``,``, ``|`` or whitespace; decimal commas (``1,25``) with a
  tab, ``;`` or whitespace delimiter; comment lines (``#``, ``%``, ``//``) and free
  preamble text before the header; a header, or none (columns ``column 1`` ...);
- units in the header, ``Pad accel X [m/s^2]``, ``t (ms)``, ``force/N``: values are
  converted to SI and the channel is named without the unit (``Pad accel X``); the
  header as written is kept in ``sig.meta["header"]``;
- time from the column named ``t``, ``time``, ``timestamp`` (also ``time_ms``, ``t_s``,
  ``Zeit  1 - Standardmessrate`` ...), or the one named by ``time_column``: seconds,
  ms, us or ns from the header unit; absolute times, i.e. ISO 8601 strings (naive ones
  taken as UTC) or epoch seconds/ms/us/ns (told apart by size), become
  ``meta["start_ns"]`` plus float seconds from the first sample; relative times are
  shifted to start at 0 and the shift is kept in ``meta["time_offset_s"]``; a time
  column before each group of channels gives each group its own time base (one, when
  they are equal); times printed with few digits are uniform when they lie within one
  printed digit of the uniform grid (:func:`groanlab.io.columns.printed_uniform_rate`);
- without a time column, a declared sample rate or interval with its unit (keys in
  :data:`groanlab.io.csv.layout.RATE_KEYS` and ``INTERVAL_KEYS``: ``# fs = 10000``,
  ``Messrate;25600 Hz``, ``data_rate = 2000.0 Hz``, ``Interval,0.0005``,
  ``Sampling time interval(ms): 0.25``); ``read(path, fs=...)`` overrides any rate of
  the file (a warning when they differ); a file without a header and without a rate
  takes its first column as time in s.

Problems, never a traceback:

- a row with the wrong number of fields (e.g. a last line cut by a logger crash) is
  skipped with a :class:`RecoveryWarning` naming its line (``strict``: an error);
- text in a numeric column is an error naming file, line and column (a whole column
  of text, such as a comment column, is skipped);
- rows without a time are skipped (:class:`RecoveryWarning`); times out of order are
  sorted when the disorder is local, else an error (:func:`quality.order_time`);
- duplicated timestamps, gaps, NaN/inf runs, constant and clipped channels are reported
  with a :class:`DataQualityWarning` and kept as recorded.

Every warning is also listed in ``rec.meta["warnings"]``.

:func:`write` writes a ``# groanlab {...}`` JSON preamble (start time, rate, roles,
conditions), a ``t [s]`` column and ``name [unit]`` columns, so that reading restores
the recording. All channels must share one time base: a recording with mixed time bases
is refused (resample it first, or write MCAP, which keeps each channel's own times).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from groanlab._util.atomic import atomic_open
from groanlab._util.units import rate_hz, time_scale
from groanlab.errors import FormatError, GroanlabError, RecoveryWarning
from groanlab.io import columns, quality
from groanlab.io.csv import parse
from groanlab.io.csv.layout import (
    INTERVAL_KEYS,
    RATE_KEYS,
    START_KEYS,
    WHITESPACE,
    Column,
    Layout,
    decode,
    detect_layout,
    is_timestamp,
    key_and_unit,
    locate_rows,
    row_line,
)
from groanlab.recording import Recording, uniform_rate

NAME = "csv"
SUFFIXES = (".csv", ".tsv", ".txt")

_TIME_NAME = re.compile(r"^(t|time|times|timestamp|time ?stamp|zeit|datetime|date ?time|"
                        r"elapsed( time)?|sec|seconds)(?:[_ ](?P<unit>s|ms|us|ns))?$", re.I)
_DAY_FIRST = re.compile(r"(\d{1,2})\.(\d{1,2})\.(\d{4})(?:[ T](\d{2}:\d{2}(?::\d{2}(?:\.\d+)?)?))?")
_TIME_PREFIX = re.compile(r"^(time|zeit)\b", re.I)  # "Zeit  1 - Standardmessrate"


def sniff(head: bytes) -> bool:
    """True if ``head`` is text (not binary); the reader then says what is wrong with it."""
    try:
        text, _ = decode(head, "head")
    except FormatError:
        return False
    return bool(text.strip())


_NUMBER = re.compile(r"[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?|nan|NaN|inf|-inf")


def sniff_content(head: bytes) -> bool:
    """True if ``head`` looks like a table of numbers, for a file whose suffix is not CSV's.

    Text alone (a README, a script) is not enough: at least two of the first lines must
    split on a delimiter into two or more fields, most of them numbers.
    """
    try:
        text, _ = decode(head, "head")
    except FormatError:
        return False
    rows = 0
    for line in text.splitlines()[:50]:
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f for f in re.split(r"[,;\t ]+", line) if f]
        numeric = sum(1 for f in fields if _NUMBER.fullmatch(f))
        if len(fields) >= 2 and numeric * 2 > len(fields):
            rows += 1
            if rows >= 2:
                return True
    return False


def _parse_rate(layout: Layout, key: str, text: str) -> float:
    """The rate (Hz) a preamble entry declares (a rate, or an interval, with units)."""
    base, key_unit = key_and_unit(key)
    interval = base in INTERVAL_KEYS
    value = text.strip()
    if layout.delimiter not in (WHITESPACE, ",") and layout.delimiter in value:
        value = value.split(layout.delimiter)[0].strip()  # one value per channel
    elif layout.delimiter == "," and re.fullmatch(r"[^,]+(,[^,]+)+", value) and \
            not re.fullmatch(r"\d+,\d+\s*\D*", value):
        value = value.split(",")[0].strip()
    m = re.fullmatch(r"([+-]?(?:\d+[.,]?\d*|[.,]\d+)(?:[eE][+-]?\d+)?)\s*(\S*)", value)
    what = "sample interval" if interval else "rate in Hz"
    problem = f"{layout.path}: sample rate {key} = {text!r} is not a {what}"
    if not m:
        raise FormatError(problem)
    try:
        rate = rate_hz(float(m.group(1).replace(",", ".")), m.group(2) or key_unit,
                       interval=interval)
    except (GroanlabError, ZeroDivisionError):
        raise FormatError(problem) from None
    if not np.isfinite(rate) or rate <= 0:
        raise FormatError(f"{layout.path}: sample rate {key} = {text!r} must be > 0")
    return rate


def _declared_rate(layout: Layout) -> tuple[float | None, str]:
    """The rate (Hz) the preamble declares and where (``"Messrate = 25600 Hz"``).

    Raises
    ------
    FormatError
        For a rate key whose value is not a rate (or interval) with a known unit.
    """
    for key, text in layout.preamble.items():
        base, _ = key_and_unit(key)
        if base in RATE_KEYS or base in INTERVAL_KEYS:
            return _parse_rate(layout, key, text), f"{key} = {text}"
    return None, ""


def _declared_start(layout: Layout) -> tuple[int | None, list[str]]:
    """Absolute start (epoch ns) from the preamble, and notes on values not understood."""
    declared = layout.groanlab.get("start_ns")
    if isinstance(declared, int) and not isinstance(declared, bool):
        return declared, []
    for key in START_KEYS:
        text = layout.preamble.get(key, "").strip()
        if not text:
            continue
        if key == "start_ns" and re.fullmatch(r"\d+", text):
            return int(text), []
        day_first = _DAY_FIRST.fullmatch(text)
        if day_first:  # 17.03.2021 14:55:02.25 (German and DAQ-software dates)
            d, mo, y, clock = day_first.groups()
            text = f"{y}-{mo.zfill(2)}-{d.zfill(2)}" + (f"T{clock}" if clock else "")
        if not is_timestamp(text):
            return None, [f"{layout.path}: preamble {key} = {text[:40]!r} is not an ISO 8601 "
                          "date-time; start time unknown"]
        stamp = pd.Timestamp(text)
        return int((stamp if stamp.tzinfo else stamp.tz_localize("UTC")).value), []
    return None, []


def _is_time_name(col: Column) -> bool:
    return col.kind != "text" and bool(_TIME_NAME.match(col.name.strip())
                                       or _TIME_PREFIX.match(col.name.strip()))


def _time_columns(layout: Layout, rate: float | None, time_column: str | None
                  ) -> list[Column]:
    """The time column(s): the one named, else every time-named one (one per channel
    group, as some loggers write a time column before each pair of channels), else the
    first column of a file without header and rate; ``[]`` for none."""
    if time_column is not None:
        named = {c.name: c for c in layout.columns}
        name = columns.resolve_name(time_column, named,
                                    {c.header: c.name for c in layout.columns})
        if name is None or named[name].kind == "text":
            listed = ", ".join(repr(c.name) for c in layout.columns if c.kind != "text")
            raise FormatError(f"{layout.path}: no column {time_column!r} to take the time "
                              f"from (columns: {listed or 'none'})")
        return [named[name]]
    found = [c for c in layout.columns if _is_time_name(c)]
    if found:
        first = found[0]  # later ones repeat it: the same name and unit (one per group)
        return [first, *[c for c in found[1:] if c.kind == "number" and not c.epoch_integer
                         and c.name.strip() == first.name.strip() and c.unit == first.unit]]
    if rate is None and not layout.has_header and layout.columns[0].kind != "text":
        return [layout.columns[0]]
    return []


def _scale(layout: Layout, time: Column) -> float | None:
    """Seconds per unit of the time column (``None``: not stated)."""
    m = _TIME_NAME.match(time.name.strip())
    unit = time.unit or (m.group("unit") if m else None) or ""
    try:
        return time_scale(unit) if unit else None
    except GroanlabError:
        raise FormatError(f"{layout.path}: time column {time.header!r}: {unit!r} is "
                          "not a unit of time (use s, ms, us or ns)") from None


def _time_seconds(layout: Layout, time: Column, raw: np.ndarray, valid: np.ndarray,
                  scale: float | None) -> tuple[np.ndarray, np.ndarray, int | None, str]:
    """Times as read (s; relative ones not shifted), the rows kept, ``start_ns``, source."""
    keep = valid.copy()
    values = raw[keep]
    label = f"column {time.header or time.name!r}"
    if time.kind == "timestamp":
        try:
            stamps = pd.to_datetime(values, format="ISO8601", utc=True).as_unit("ns")
        except (ValueError, TypeError) as exc:
            raise FormatError(f"{layout.path}: time {label}: {exc}".split("\n")[0]) from None
        missing = np.asarray(stamps.isna())
        if missing.any():
            keep[np.flatnonzero(keep)[missing]] = False
        ns = stamps.asi8[~missing]
        if values.size == 0:
            raise FormatError(f"{layout.path}: time {label} has no values")
        return (ns - ns.min()) * 1e-9, keep, int(ns.min()), f"{label} (ISO 8601, UTC)"
    if values.dtype.kind == "f":
        finite = np.isfinite(values)
        keep[np.flatnonzero(keep)[~finite]] = False
        values = values[finite]
    if values.size == 0:
        raise FormatError(f"{layout.path}: time {label} has no values")
    t, start, _ = columns.seconds_from_start(values, scale, shift=False)
    unit = time.unit or ("unit not stated" if start is not None else "unit not stated: s")
    return t, keep, start, f"{label} ({'epoch' if start is not None else 'relative'}, {unit})"


@dataclass
class _Group:
    """Channels on one time column (most files have one group)."""

    time: Column | None
    channels: dict[str, Column]
    t: np.ndarray | None = None
    keep: np.ndarray | None = None
    start: int | None = None
    source: str = ""
    resolution: float | None = None


def _groups(times: list[Column], by_name: dict[str, Column]) -> list[_Group]:
    """Channels grouped by the time column left of them (the first one for those before)."""
    groups = [_Group(t, {}) for t in times] or [_Group(None, {})]
    for name, col in by_name.items():
        k = max([i for i, t in enumerate(times) if t.index < col.index], default=0)
        groups[k].channels[name] = col
    return [groups[0], *[g for g in groups[1:] if g.channels]]


def _timed_groups(layout: Layout, groups: list[_Group], body: parse.Body
                  ) -> tuple[list[_Group], dict[str, Any]]:
    """Each group's times from the recording start; groups on equal times merged."""
    for k, g in enumerate(groups):
        if g.time is None:
            continue
        if k == 0:
            raw, valid = body.time, body.time_valid
        else:
            raw = body.values.pop(g.time.index)
            valid = np.isfinite(raw)
        scale = _scale(layout, g.time)
        g.t, g.keep, g.start, g.source = _time_seconds(layout, g.time, raw, valid, scale)
        printed = layout.resolution(g.time) if g.time.kind == "number" else None
        if printed is not None and (g.start is None or scale is not None):
            g.resolution = printed * (scale or 1.0)
    extra: dict[str, Any] = {}
    timed = [g for g in groups if g.t is not None]
    if not timed:
        return groups, extra
    starts = [g.start for g in timed if g.start is not None]
    if starts and len(starts) == len(timed):
        first = min(starts)
        for g in timed:
            g.t = g.t + (g.start - first) * 1e-9 if g.start != first else g.t
            g.start = first
    elif layout.groanlab.get("format") != "groanlab-csv":  # groanlab writes times from 0
        offset = min(float(g.t.min()) for g in timed)
        if offset != 0.0:
            for g in timed:
                g.t = g.t - offset
            extra["time_offset_s"] = offset
    merged = [groups[0]]
    for g in groups[1:]:
        head = merged[0]
        if head.t is not None and np.array_equal(g.t, head.t) and \
                np.array_equal(g.keep, head.keep):
            head.channels.update(g.channels)  # a repeated, identical time column
        else:
            merged.append(g)
    return merged, extra


def _given_rate_note(layout: Layout, fs: float, group: _Group,
                     declared: tuple[float | None, str]) -> str | None:
    """The warning when a given rate overrides a different one found in the file."""
    if group.t is not None:
        found = (uniform_rate(group.t) or columns.printed_uniform_rate(group.t,
                                                                        group.resolution))
        if found is None and group.t.size > 1:
            found = (group.t.size - 1) / float(group.t[-1] - group.t[0] or np.inf)
        where = f"the time column {group.time.header or group.time.name!r}"
    else:
        found, where = declared[0], f"the file's {declared[1]!r}"
    if found is None or abs(found - fs) <= 1e-6 * fs:
        return None
    return (f"{layout.path}: the given rate fs = {fs:g} Hz overrides {found:.9g} Hz "
            f"of {where}")


def _unique_names(cols: list[Column], where: Path) -> tuple[list[str], list[str]]:
    names, notes, seen = [], [], set()
    for c in cols:
        name = c.name
        if name in seen:
            name = f"{c.name} (column {c.index + 1})"
            notes.append(f"{where}: column {c.index + 1} repeats the name {c.name!r}; "
                         f"read as {name!r}")
        seen.add(name)
        names.append(name)
    return names, notes


def read(path: str | os.PathLike, *, channels: Sequence[str] | None = None,
         t_from: float | None = None, t_to: float | None = None, strict: bool = False,
         fs: float | None = None, time_column: str | None = None,
         engine: str = "pyarrow") -> Recording:
    """Read a CSV/TSV recording (see the module docstring for what is understood).

    Parameters
    ----------
    path : path-like
        The file.
    channels : sequence of str, optional
        Channel names to keep (as listed, or as the header writes them, unit and all);
        default every numeric one.
    t_from, t_to : float, optional
        Time window in seconds from the first sample.
    strict : bool
        Skipped rows and sorted times raise instead of warning (via
        :func:`groanlab.io.read`, which turns :class:`RecoveryWarning` into errors).
    fs : float, optional
        Sample rate (Hz): the samples are on a uniform base at this rate, whatever the
        file declares or its time column says (a warning when they differ).
    time_column : str, optional
        The column holding the time (default: found by name).
    engine : {"pyarrow", "pandas"}
        Parser (:mod:`groanlab.io.csv.parse`); pyarrow falls back to pandas' C engine for
        a file it cannot parse.

    Returns
    -------
    Recording
    """
    path = Path(path)
    layout = detect_layout(path)
    if fs is not None and not (np.isfinite(fs) and fs > 0):
        raise GroanlabError(f"{path}: sample rate fs = {fs!r} must be a number > 0 (Hz)")
    try:
        declared = _declared_rate(layout)
        problem = None
    except FormatError as exc:
        declared, problem = (None, ""), exc
    times = _time_columns(layout, fs if fs is not None else declared[0], time_column)
    if not times and fs is None and declared[0] is None:
        if problem is not None:
            raise problem
        raise FormatError(f"{path}: no time column (name one 't', 'time' or 'timestamp', "
                          "e.g. 't [s]') and no sample rate (add a line '# fs = 10000')")
    numeric = [c for c in layout.columns if c.kind == "number" and c not in times]
    names, renamed = _unique_names(numeric, path)
    named = dict(zip(names, numeric, strict=True))
    by_name = columns.select(named, channels, where=str(path),
                             aliases={c.header: n for n, c in named.items() if c.header})
    groups = _groups(times, by_name)
    body = parse.parse(layout, list(by_name.values()) + [g.time for g in groups[1:]],
                          times[0] if times else None, engine=engine)
    recovered = []
    if body.skipped:
        bad = locate_rows(layout, ragged=True)
        lines = ", ".join(str(n) for n, _ in bad[:5]) + (" ..." if len(bad) > 5 else "")
        recovered.append(f"{path}: skipped {len(body.skipped)} row(s) with the wrong number "
                         f"of fields (expected {layout.n_fields}; line(s) {lines or '?'})")
    start_ns, start_notes = _declared_start(layout)
    groups, meta = _timed_groups(layout, groups, body)
    meta["start_ns"] = groups[0].start if groups[0].start is not None else start_ns
    roles = layout.groanlab.get("roles")
    roles = roles if isinstance(roles, dict) else {}
    rate = fs if fs is not None else (None if times else declared[0])
    notes: list[str] = []
    signals = []
    for g in groups:
        table, dropped = _group_table(g, body, roles)
        if dropped:
            recovered.append(f"{path}: skipped {dropped} row(s) without a time (first at "
                             f"line {row_line(layout, int(np.argmin(g.keep)))})")
        if fs is not None and (note := _given_rate_note(layout, fs, g, declared)):
            notes.append(note)
        built = columns.build_signals(
            g.t if rate is None else None, table, where=str(path), fs=rate,
            t0=0.0 if g.t is None or rate is None else float(g.t[0]), t_from=t_from,
            t_to=t_to, exact_fs=layout.groanlab.get("fs"), resolution=g.resolution,
            locate=lambda i: f"line {row_line(layout, i)}")
        signals += built.signals
        recovered += built.recovered
        notes += built.problems
    meta["time_source"] = _time_source(groups, fs, times, declared)
    warned = quality.announce(recovered, RecoveryWarning)
    warned += quality.announce([*layout.notes, *start_notes, *renamed, *notes])
    meta.update(warnings=warned, csv={"delimiter": layout.delimiter, "decimal": layout.decimal,
                                      "header": layout.has_header, "engine": body.engine})
    if declared[0] is not None:
        meta["declared_rate_hz"] = declared[0]
    if isinstance(layout.groanlab.get("conditions"), dict):
        meta["conditions"] = layout.groanlab["conditions"]
    if layout.preamble:
        meta["preamble"] = dict(layout.preamble)
    return Recording(signals, meta)


def _group_table(g: _Group, body: parse.Body, roles: dict[str, Any]
                 ) -> tuple[dict[str, tuple[np.ndarray, str, dict]], int]:
    """Name -> (values, unit, meta) of a group's channels on its kept rows, and the
    number of rows dropped for want of a time that hold a value."""
    table = {}
    dropped = 0
    lost = None if g.keep is None or g.keep.all() else ~g.keep
    for name, col in g.channels.items():
        values = body.values[col.index]
        sig_meta = {"header": col.header, "raw_unit": col.unit}
        if col.description:
            sig_meta["description"] = col.description
        if isinstance(roles.get(name), str):
            sig_meta["role"] = roles[name]
        if lost is not None:
            dropped = max(dropped, int(np.count_nonzero(lost & ~np.isnan(values))))
            values = values[g.keep]
        table[name] = (values, col.unit, sig_meta)
    if lost is not None and not g.channels:
        dropped = int(lost.sum())
    return table, dropped


def _time_source(groups: list[_Group], fs: float | None, times: list[Column],
                 declared: tuple[float | None, str]) -> str:
    if fs is not None:
        return f"given sample rate ({fs:g} Hz)"
    if not times:
        return f"declared sample rate ({declared[1]})"
    sources = [g.source for g in groups if g.source]
    return sources[0] if len(sources) == 1 else "; ".join(sources)


def write(rec: Recording, path: str | os.PathLike, *, delimiter: str = ",") -> Path:
    """Write ``rec`` as CSV atomically: ``# groanlab {...}``, ``t [s]``, ``name [unit]``.

    Parameters
    ----------
    rec : Recording
        Channels on one common time base.
    path : path-like
        Output file (written through a temporary file and renamed).
    delimiter : str
        Field delimiter (``","``, ``";"`` or ``"\\t"``).

    Raises
    ------
    GroanlabError
        When the channels have different time bases, or a name cannot be written.
    """
    path = Path(path)
    sigs = list(rec)
    if not sigs:
        raise GroanlabError(f"{path}: the recording has no channels to write")
    first = sigs[0]
    for sig in sigs[1:]:
        if sig.n != first.n or not np.array_equal(sig.t, first.t):
            raise GroanlabError(
                f"{path}: channels {first.name!r} and {sig.name!r} have different time "
                "bases; CSV holds one: resample first (rec.resample(fs)) or write MCAP")
    for sig in sigs:
        if any(ch in sig.name for ch in "\r\n"):
            raise GroanlabError(f"{path}: channel name {sig.name!r} cannot be a CSV header")
    info: dict[str, Any] = {"format": "groanlab-csv", "version": 1,
                            "start_ns": rec.start_ns,
                            "fs": first.fs,
                            "roles": {s.name: s.role for s in sigs if s.role}}
    if rec.meta.get("conditions"):
        info["conditions"] = dict(rec.meta["conditions"])
    frame = pd.DataFrame({"t [s]": first.t, **{f"{s.name} [{s.unit}]": s.values
                                               for s in sigs}})
    with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(f"# groanlab {json.dumps(info, allow_nan=False)}\n")
        frame.to_csv(fh, sep=delimiter, index=False, lineterminator="\n")
    return path
