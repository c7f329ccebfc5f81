"""CSV/TSV recordings: delimited text with a time column or a declared sample rate.

What is read (the layout is found by :mod:`groanlab.io.csvlayout`):

- delimiters tab, ``;``, ``,``, ``|`` or whitespace; decimal commas (``1,25``) with a
  tab, ``;`` or whitespace delimiter; comment lines (``#``, ``%``, ``//``) and free
  preamble text before the header; a header, or none (columns ``column 1`` ...);
- units in the header, ``Pad accel X [m/s^2]``, ``t (ms)``, ``force/N``: values are
  converted to SI and the channel is named without the unit (``Pad accel X``); the
  header as written is kept in ``sig.meta["header"]``;
- time from the column named ``t``, ``time``, ``timestamp`` (also ``time_ms``, ``t_s``
  ...): seconds, ms, us or ns from the header unit; absolute times, i.e. ISO 8601
  strings (naive ones taken as UTC) or epoch seconds/ms/us/ns (told apart by size),
  become ``meta["start_ns"]`` plus float seconds from the first sample; relative times
  are shifted to start at 0 and the shift is kept in ``meta["time_offset_s"]``;
- without a time column, a declared sample rate: a preamble line ``# fs = 10000``,
  ``sample_rate: 10 kHz`` (keys ``fs``, ``sample_rate``, ``sampling_rate``,
  ``samplerate``, ``sampling_frequency``), or ``read(path, fs=...)`` of this module; a
  file without a header and without a rate takes its first column as time in s.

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
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from groanlab.atomic import atomic_open
from groanlab.errors import FormatError, GroanlabError, RecoveryWarning
from groanlab.io import columns, csvparse, quality
from groanlab.io.csvlayout import (
    Column,
    Layout,
    decode,
    detect_layout,
    is_timestamp,
    locate_rows,
    row_line,
)
from groanlab.recording import Recording
from groanlab.units import si_unit, time_scale

NAME = "csv"
SUFFIXES = (".csv", ".tsv", ".txt")

_TIME_NAME = re.compile(r"^(t|time|times|timestamp|time ?stamp|zeit|datetime|date ?time|"
                        r"elapsed( time)?|sec|seconds)(?:[_ ](?P<unit>s|ms|us|ns))?$", re.I)
_RATE_KEYS = ("fs", "sample_rate", "sampling_rate", "samplerate", "sampling_frequency")
_START_KEYS = ("start_ns", "start", "start_time")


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


def _declared_rate(layout: Layout, fs: float | None) -> float | None:
    if fs is not None:
        return float(fs)
    for key in _RATE_KEYS:
        text = layout.preamble.get(key)
        if text is None:
            continue
        m = re.fullmatch(r"([+-]?[\d.]+(?:[eE][+-]?\d+)?)\s*([A-Za-z]*)", text.strip())
        known = si_unit(m.group(2)) if m and m.group(2) else ("Hz", 1.0)
        if not m or known is None or known[0] != "Hz":
            raise FormatError(f"{layout.path}: sample rate {key} = {text!r} is not a rate in Hz")
        rate = float(m.group(1)) * known[1]
        if not np.isfinite(rate) or rate <= 0:
            raise FormatError(f"{layout.path}: sample rate {key} = {text!r} must be > 0")
        return rate
    return None


def _declared_start(layout: Layout) -> tuple[int | None, list[str]]:
    """Absolute start (epoch ns) from the preamble, and notes on values not understood."""
    declared = layout.groanlab.get("start_ns")
    if isinstance(declared, int) and not isinstance(declared, bool):
        return declared, []
    for key in _START_KEYS:
        text = layout.preamble.get(key, "").strip()
        if not text:
            continue
        if key == "start_ns" and re.fullmatch(r"\d+", text):
            return int(text), []
        if not is_timestamp(text):
            return None, [f"{layout.path}: preamble {key} = {text[:40]!r} is not an ISO 8601 "
                          "date-time; start time unknown"]
        stamp = pd.Timestamp(text)
        return int((stamp if stamp.tzinfo else stamp.tz_localize("UTC")).value), []
    return None, []


def _time_column(layout: Layout, fs: float | None) -> tuple[Column | None, float | None]:
    """The time column (or ``None``) and its seconds per unit (``None``: not stated)."""
    for col in layout.columns:
        m = _TIME_NAME.match(col.name.strip())
        if m and col.kind != "text":
            unit = col.unit or m.group("unit") or ""
            try:
                return col, (time_scale(unit) if unit else None)
            except GroanlabError:
                raise FormatError(f"{layout.path}: time column {col.header!r}: {unit!r} is "
                                  "not a unit of time (use s, ms, us or ns)") from None
    if fs is None and not layout.has_header and layout.columns[0].kind != "text":
        return layout.columns[0], None
    return None, None


def _time_seconds(layout: Layout, time: Column, body: csvparse.Body, scale: float | None
                  ) -> tuple[np.ndarray, np.ndarray, int | None, dict[str, Any]]:
    """Seconds from the first sample, the rows kept, ``start_ns`` and time metadata."""
    keep = body.time_valid.copy()
    values = body.time[keep]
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
        t, start, offset = (ns - ns.min()) * 1e-9, int(ns.min()), 0.0
        source = f"{label} (ISO 8601, UTC)"
    else:
        if values.dtype.kind == "f":
            finite = np.isfinite(values)
            keep[np.flatnonzero(keep)[~finite]] = False
            values = values[finite]
        if values.size == 0:
            raise FormatError(f"{layout.path}: time {label} has no values")
        # groanlab's writer stores times from the recording start: keep them as written
        t, start, offset = columns.seconds_from_start(
            values, scale, shift=layout.groanlab.get("format") != "groanlab-csv")
        unit = time.unit or ("unit not stated" if start is not None else "unit not stated: s")
        source = f"{label} ({'epoch' if start is not None else 'relative'}, {unit})"
    extra: dict[str, Any] = {"time_source": source}
    if offset != 0.0:
        extra["time_offset_s"] = offset
    return t, keep, start, extra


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
         fs: float | None = None, engine: str = "pyarrow") -> Recording:
    """Read a CSV/TSV recording (see the module docstring for what is understood).

    Parameters
    ----------
    path : path-like
        The file.
    channels : sequence of str, optional
        Channel names (headers without their unit) to keep; default every numeric one.
    t_from, t_to : float, optional
        Time window in seconds from the first sample.
    strict : bool
        Skipped rows and sorted times raise instead of warning (via
        :func:`groanlab.io.read`, which turns :class:`RecoveryWarning` into errors).
    fs : float, optional
        Sample rate (Hz) of a file without a time column (overrides the preamble).
    engine : {"pyarrow", "pandas"}
        Parser (:mod:`groanlab.io.csvparse`); pyarrow falls back to pandas' C engine for
        a file it cannot parse.

    Returns
    -------
    Recording
    """
    path = Path(path)
    layout = detect_layout(path)
    rate = _declared_rate(layout, fs)
    time, scale = _time_column(layout, rate)
    if time is None and rate is None:
        raise FormatError(f"{path}: no time column (name one 't', 'time' or 'timestamp', "
                          "e.g. 't [s]') and no sample rate (add a line '# fs = 10000')")
    numeric = [c for c in layout.columns if c.kind == "number" and c is not time]
    names, renamed = _unique_names(numeric, path)
    by_name = columns.select(dict(zip(names, numeric, strict=True)), channels, where=str(path))
    body = csvparse.parse(layout, list(by_name.values()), time, engine=engine)
    data, skipped = body.values, body.skipped
    recovered = []
    if skipped:
        bad = locate_rows(layout, ragged=True)
        lines = ", ".join(str(n) for n, _ in bad[:5]) + (" ..." if len(bad) > 5 else "")
        recovered.append(f"{path}: skipped {len(skipped)} row(s) with the wrong number of "
                         f"fields (expected {layout.n_fields}; line(s) {lines or '?'})")
    start_ns, start_notes = _declared_start(layout)
    meta: dict[str, Any] = {"start_ns": start_ns}
    roles = layout.groanlab.get("roles")
    roles = roles if isinstance(roles, dict) else {}
    t = None
    if time is not None:
        t, keep, start_ns, extra = _time_seconds(layout, time, body, scale)
        meta.update(extra)
        meta["start_ns"] = start_ns if start_ns is not None else meta["start_ns"]
        if not keep.all():
            recovered.append(f"{path}: skipped {int((~keep).sum())} row(s) without a time "
                             f"(first at line {row_line(layout, int(np.argmin(keep)))})")
            data = {k: v[keep] for k, v in data.items()}
    else:
        meta["time_source"] = "declared sample rate"
    table = {}
    for name, col in by_name.items():
        sig_meta = {"header": col.header, "raw_unit": col.unit}
        if isinstance(roles.get(name), str):
            sig_meta["role"] = roles[name]
        table[name] = (data[col.index], col.unit, sig_meta)
    built = columns.build_signals(t, table, where=str(path), fs=None if t is not None else rate,
                                  t_from=t_from, t_to=t_to, exact_fs=layout.groanlab.get("fs"),
                                  locate=lambda i: f"line {row_line(layout, i)}")
    warned = quality.announce(recovered + built.recovered, RecoveryWarning)
    warned += quality.announce([*layout.notes, *start_notes, *renamed, *built.problems])
    meta.update(warnings=warned, csv={"delimiter": layout.delimiter, "decimal": layout.decimal,
                                      "header": layout.has_header, "engine": body.engine})
    if isinstance(layout.groanlab.get("conditions"), dict):
        meta["conditions"] = layout.groanlab["conditions"]
    if layout.preamble:
        meta["preamble"] = dict(layout.preamble)
    return Recording(built.signals, meta)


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
