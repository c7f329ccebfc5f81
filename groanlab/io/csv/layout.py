"""The layout of a delimited text recording, found from its first lines.

:func:`detect_layout` reads the head of a CSV/TSV file (64 KiB, more when the preamble
or the header is longer: up to :data:`MAX_HEAD_BYTES`) and finds

- the **delimiter**: tab, semicolon, comma or runs of whitespace (the one that splits
  the data lines into the same number of fields, more than one where possible);
- the **decimal mark**: ``,`` when numbers such as ``1,25`` appear with a tab, semicolon
  or whitespace delimiter, else ``.``;
- **comment and preamble lines** before the header: lines starting with ``#``, ``%`` or
  ``//``, and free text written by a logger. ``key = value``, ``key: value`` and
  ``key;value`` (the file's delimiter) pairs in them are kept (``fs = 10000``,
  ``Messrate;25600 Hz``, ``start = 2024-05-01T10:00Z``), and a ``# groanlab {...}`` line
  carries the JSON written by groanlab's CSV writer;
- **metadata rows** as NI and other DAQ software export them: a label in the first
  field (``Timestamp``, ``Interval``, ``Channel name``, ``Unit``, ``Delta_X`` ...) and
  one value per channel; names and units are taken from them, the rest is kept as
  preamble pairs;
- the **header** (or none: then columns are named ``column 1``, ``column 2`` ...), and
  rows under it: a row of units (``s, g, bar`` or ``[s], [g]``) or of descriptions
  (servo-drive exports), kept in ``Column.description``;
- per column the channel name and unit from ``name [unit]``, ``name (unit)`` or
  ``name/unit`` (only when the unit is one :mod:`groanlab._util.units` knows); sample rows
  of the head and the tail give the printed resolution of a column
  (:meth:`Layout.resolution`), so that a time base printed with a few decimals is
  recognised as uniform.

Nothing is evaluated: the JSON line is parsed with :func:`json.loads`.
"""

from __future__ import annotations

import csv as _csv
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from groanlab._util.units import conversion, si_unit
from groanlab.errors import FormatError

#: Bytes read first to find the layout.
HEAD_BYTES = 64 * 1024
#: Most bytes read to find the layout (a longer preamble or header is refused).
MAX_HEAD_BYTES = 64 * 1024 * 1024
#: Lines past the preamble the head must hold (or the whole file) to find the layout.
MIN_CONTENT_LINES = 24
#: Bytes of the end of the file read for the printed resolution of its numbers.
TAIL_BYTES = 64 * 1024
COMMENT_PREFIXES = ("#", "%", "//")
_csv.field_size_limit(max(_csv.field_size_limit(), MAX_HEAD_BYTES))  # long names, wide lines
WHITESPACE = "whitespace"
_DELIMITERS = ("\t", ";", ",", "|")
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_COMMA_NUMBER = re.compile(r"^[+-]?\d+,\d+([eE][+-]?\d+)?$")
_DIGITS = re.compile(r"^[+-]?(\d*)(?:[.,](\d*))?(?:[eE]([+-]?\d+))?$")
_SPECIAL = {"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "-infinity",
            "+infinity", "na", "n/a", "null", "none", "#n/a", ""}
_TIMESTAMP = re.compile(r"^\d{4}-\d{2}-\d{2}([T ]\d{2}:\d{2}(:\d{2}(\.\d+)?)?)?"
                        r"(Z|[+-]\d{2}:?\d{2})?$")
_UNIT_BRACKETS = re.compile(r"^(?P<name>.*?)\s*[\[(](?P<unit>[^\[\]()]*)[\])]\s*$")
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f]")
_KEY_VALUE = re.compile(r"^\s*(?P<key>[A-Za-z][\w .()/-]*?)\s*[:=]\s*(?P<value>.+?)\s*$")
#: Labels of metadata rows (normalised keys) that name the channels or give their units.
NAME_LABELS = ("channel_name", "channel_names", "channel", "channels", "name", "names",
               "kanal", "kanalname", "kanalnamen", "signal", "signal_name")
UNIT_LABELS = ("unit", "units", "einheit", "einheiten", "y_unit_label", "unit_label")
#: Labels of metadata rows kept as preamble pairs (besides rate and start keys).
INFO_LABELS = ("timestamp", "date", "datum", "t0", "x0", "samples", "comment", "comments",
               "description", "kommentar", "beschreibung", "channels_count", "delay")


@dataclass(frozen=True)
class Column:
    """One column of the file: its channel name, unit as written, and the header."""

    index: int
    name: str
    unit: str
    header: str
    kind: str = "number"  # "number", "text" (skipped), "timestamp" (ISO 8601 strings)
    epoch_integer: bool = False  # integers >= 1e11 (epoch ms/us/ns): read as int64
    description: str = ""  # a description row under the names (servo-drive exports)


@dataclass(frozen=True)
class Layout:
    """Where the data are in a delimited text file and how to split them."""

    path: Path
    delimiter: str  # one character, or WHITESPACE
    decimal: str
    columns: tuple[Column, ...]
    has_header: bool
    data_line: int  # 0-based index of the first data line
    preamble: dict[str, str] = field(default_factory=dict)
    groanlab: dict[str, Any] = field(default_factory=dict)
    encoding: str = "utf-8"
    notes: tuple[str, ...] = ()  # problems found in the preamble, to be warned about
    samples: tuple[tuple[str, ...], ...] = ()  # data rows of the head and of the tail

    @property
    def n_fields(self) -> int:
        """Number of fields in a data row."""
        return len(self.columns)

    def resolution(self, column: Column) -> float | None:
        """The smallest digit printed in ``column`` (its unit), from head and tail rows.

        ``None`` when no number of the column was seen.
        """
        steps = [printed_resolution([r[column.index] for r in block if len(r) > column.index])
                 for block in self.samples]
        known = [s for s in steps if s is not None]
        return max(known) if known else None


def decode(data: bytes, path: Path | str) -> tuple[str, str]:
    """Text and encoding of ``data``: UTF-8 (with or without BOM), else Latin-1.

    Raises
    ------
    FormatError
        For binary content (NUL bytes, or many control characters).
    """
    if b"\x00" in data:
        raise FormatError(f"{path}: binary content (NUL bytes), not a text recording")
    try:
        text, encoding = data.decode("utf-8-sig"), "utf-8-sig"
    except UnicodeDecodeError as exc:
        if exc.start < len(data) - 4:  # not merely a multi-byte character cut at the end
            text, encoding = data.decode("latin-1"), "latin-1"
        else:
            text, encoding = data[:exc.start].decode("utf-8-sig"), "utf-8-sig"
    control = len(_CONTROL.findall(text))
    if control > max(2, len(text) // 100):
        raise FormatError(f"{path}: binary content ({control} control characters in the "
                          "first bytes), not a text recording")
    return text, encoding


def is_comment(line: str) -> bool:
    """True for a comment line (``#``, ``%`` or ``//`` first)."""
    return line.lstrip().startswith(COMMENT_PREFIXES)


def split_fields(line: str, delimiter: str) -> list[str]:
    """Fields of one line (quotes respected), stripped of surrounding spaces."""
    if delimiter == WHITESPACE:
        return line.split()
    return [f.strip() for f in next(_csv.reader([line], delimiter=delimiter))]


def is_number(text: str, decimal: str = ".") -> bool:
    """True if ``text`` is a number (or NaN/inf/empty) with decimal mark ``decimal``."""
    t = text.strip()
    if t.lower() in _SPECIAL:
        return True
    if decimal == ",":
        return bool(_COMMA_NUMBER.match(t) or re.fullmatch(r"[+-]?\d+([eE][+-]?\d+)?", t))
    return bool(_NUMBER.match(t))


def is_timestamp(text: str) -> bool:
    """True for an ISO 8601 date-time such as ``2024-05-01T10:00:00.25Z``."""
    return bool(_TIMESTAMP.match(text.strip()))


def split_unit(header: str) -> tuple[str, str]:
    """``"Pad accel X [m/s^2]"`` -> ``("Pad accel X", "m/s^2")``; also ``t (ms)``, ``force/N``.

    The ``name/unit`` form is taken only when the part after a ``/`` is a known unit,
    so ``/pad/imu:linear_acceleration.x`` keeps its name.
    """
    h = header.strip()
    m = _UNIT_BRACKETS.match(h)
    if m and m.group("name"):
        return m.group("name").strip(), m.group("unit").strip()
    for i, ch in enumerate(h):
        if ch == "/" and 0 < i < len(h) - 1 and si_unit(h[i + 1:]) is not None:
            return h[:i].strip(), h[i + 1:].strip()
    return h, ""


def _field_counts(lines: list[str], delimiter: str, *, numeric: bool = False) -> list[int]:
    """Fields per line; with ``numeric``, only of lines most of whose fields are numbers."""
    counts = []
    for line in lines:
        fields = split_fields(line, delimiter)
        probe = fields[:64]  # enough to tell data from text, also in very wide files
        if not numeric or sum(1 for f in probe if is_number(f) or is_number(f, ",")
                              or is_timestamp(f)) * 2 >= len(probe):
            counts.append(len(fields))
    return counts


def _pick_delimiter(lines: list[str]) -> tuple[str, int]:
    """The delimiter splitting the most lines into one common number (> 1) of fields.

    Lines that split mostly into numbers count first (so that a long free-text preamble
    does not outvote the data); ties go to the first of tab, ``;``, ``,``, ``|``,
    whitespace (so ``1,5;2,5`` is two fields with decimal commas).
    """
    tail = lines[-200:]
    for numeric in (True, False):
        best, best_support = (",", 1), 0
        for d in (*_DELIMITERS, WHITESPACE):
            counts = [c for c in _field_counts(tail, d, numeric=numeric) if c > 1]
            if not counts:
                continue
            n = max(sorted(set(counts)), key=counts.count)
            if counts.count(n) > best_support:
                best, best_support = (d, n), counts.count(n)
        if best_support:
            return best
    return best


def _pick_decimal(lines: list[str], delimiter: str) -> str:
    if delimiter == ",":
        return "."
    fields = [f for line in lines[-50:] for f in split_fields(line, delimiter)]
    if any(_COMMA_NUMBER.match(f) for f in fields) and not any(
            re.fullmatch(r"[+-]?\d+\.\d+([eE][+-]?\d+)?", f) for f in fields):
        return ","
    return "."


#: Preamble keys of a sample rate (Hz unless a unit is written) and of a sample interval
#: (s unless a unit is written), normalised (lower case, ``_`` for spaces).
RATE_KEYS = ("fs", "sample_rate", "sampling_rate", "samplerate", "sampling_frequency",
             "sample_frequency", "data_rate", "datarate", "messrate", "abtastrate",
             "abtastfrequenz", "scan_rate", "sample_rate_hz")
INTERVAL_KEYS = ("interval", "dt", "delta_x", "delta_t", "sampling_time_interval",
                 "sample_interval", "sampling_interval", "sample_time", "abtastintervall",
                 "increment", "wf_increment", "x_increment")
START_KEYS = ("start_ns", "start", "start_time", "starttime", "trigger_time", "timestamp")


def normalise_key(key: str) -> str:
    """A preamble key as looked up: lower case, runs of spaces, ``.`` and ``-`` as ``_``."""
    return re.sub(r"[\s.-]+", "_", key.strip().lower()).strip("_")


def key_and_unit(key: str) -> tuple[str, str]:
    """``"Sampling time interval(ms)"`` -> ``("sampling_time_interval", "ms")``."""
    name, unit = split_unit(key)
    return normalise_key(name), unit


def _label(text: str) -> str | None:
    """The normalised key if ``text`` labels a metadata row (``Interval``, ``Unit`` ...)."""
    t = text.strip()
    if not t or len(t) > 60 or is_number(t) or is_timestamp(t):
        return None
    key, _ = key_and_unit(t)
    known = (*NAME_LABELS, *UNIT_LABELS, *INFO_LABELS, *RATE_KEYS, *INTERVAL_KEYS,
             *START_KEYS)
    return key if key in known else None


_DATE_LIKE = re.compile(r"^\d{1,4}[-./]\d{1,2}[-./]\d{1,4}")
_QUANTITY = re.compile(r"^[+-]?(\d+[.,]?\d*|[.,]\d+)([eE][+-]?\d+)?\s*[A-Za-zµ/%]*$")


def _label_row(fields: list[str]) -> str | None:
    """The label of a metadata row (``Interval,0.0005,0.0005``), else ``None``.

    Start-time and rate labels need values that look like dates or numbers, so that
    a header row such as ``timestamp,x`` stays a header.
    """
    key = _label(fields[0]) if fields else None
    values = [v for v in fields[1:] if v]
    if key is None or not values:
        return None
    if key in (*START_KEYS, "date", "datum", "t0", "x0"):
        ok = all(is_timestamp(v) or _DATE_LIKE.match(v) or is_number(v) for v in values)
    elif key in (*RATE_KEYS, *INTERVAL_KEYS, "samples"):
        ok = all(_QUANTITY.match(v) for v in values)
    else:
        ok = True
    return key if ok else None


def _is_known_pair(line: str) -> bool:
    """True for ``key: value`` / ``key = value`` with a known preamble key (a rate ...)."""
    m = _KEY_VALUE.match(line.strip().lstrip("#%/"))
    return bool(m) and _label(m.group("key")) is not None


def _is_data(fields: list[str], n: int, decimal: str) -> bool:
    if len(fields) != n or _label(fields[0]) is not None:
        return False
    numeric = [is_number(f, decimal) or is_timestamp(f) for f in fields]
    real = [f for f in fields if f.strip().lower() not in _SPECIAL]
    return sum(numeric) * 2 >= n and any(
        (is_number(f, decimal) or is_timestamp(f)) for f in real)


def _pair(text: str, delimiter: str) -> tuple[str, str] | None:
    """``key = value``, ``key: value`` or ``key;value`` (the file's delimiter), or None."""
    m = _KEY_VALUE.match(text)
    if m:
        return m.group("key"), m.group("value")
    if delimiter != WHITESPACE and delimiter in text:
        fields = split_fields(text, delimiter)
        while fields and not fields[-1]:
            fields.pop()  # spreadsheet padding: "Messrate;25600 Hz;;;"
        if len(fields) >= 2 and fields[0] and not is_number(fields[0]) and \
                re.match(r"^[A-Za-z\u00c0-\u024f]", fields[0]):
            values = fields[1:]
            same = all(v == values[0] for v in values)
            return fields[0], values[0] if same else delimiter.join(values)
    return None


def parse_preamble(lines: list[str], delimiter: str = WHITESPACE
                   ) -> tuple[dict[str, str], dict[str, Any], str | None]:
    """``key = value`` pairs, the ``# groanlab {...}`` JSON and the error in it, if any.

    Keys are normalised (:func:`normalise_key`; a unit in the key is kept:
    ``sampling_time_interval(ms)``); the first of a repeated key is kept.
    """
    pairs: dict[str, str] = {}
    meta: dict[str, Any] = {}
    problem = None
    for line in lines:
        text = line.strip().lstrip("#%/").strip()
        if text.startswith("groanlab"):
            payload = text[len("groanlab"):].strip()
            try:
                loaded = json.loads(payload) if payload else {}
            except json.JSONDecodeError as exc:
                problem = f"unreadable '# groanlab' metadata line ({exc.msg})"
                continue
            if isinstance(loaded, dict):
                meta.update(loaded)
            continue
        found = _pair(text, delimiter)
        if found:
            pairs.setdefault(normalise_key(found[0]), found[1].strip())
    return pairs, meta, problem


def _bare_unit(text: str) -> str:
    t = text.strip()
    return t[1:-1].strip() if len(t) >= 2 and t[0] + t[-1] in ("[]", "()") else t


def _is_unit_row(fields: list[str]) -> bool:
    """True for a row of units under the names (``s, g, bar``; ``[s], [g]``; blanks)."""
    units = [_bare_unit(f) for f in fields]
    return any(units) and all(not u or conversion(u) is not None for u in units)


def printed_resolution(values: list[str]) -> float | None:
    """The smallest digit printed among the largest of ``values`` (``"0.03906"``: 1e-5).

    Writers that trim trailing zeros print some values with fewer digits, and writers
    of significant digits print large values with fewer decimals: the resolution is the
    finest digit among the values within a factor 10 of the largest.
    """
    parsed = []
    for v in values:
        m = _DIGITS.match(v.strip())
        if not m or not (m.group(1) or m.group(2)):
            continue
        digit = int(m.group(3) or 0) - len(m.group(2) or "")
        try:
            size = abs(float(v.replace(",", ".")))
        except ValueError:
            continue
        if abs(digit) <= 300 and math.isfinite(size):  # 1e400 is no printed digit
            parsed.append((size, 10.0 ** digit))
    if not parsed:
        return None
    top = max(size for size, _ in parsed)
    return min(step for size, step in parsed if size >= 0.1 * top)


def _column_kind(values: list[str], decimal: str, named: bool) -> tuple[str, bool]:
    real = [v for v in values if v.lower() not in _SPECIAL]
    if real and all(is_timestamp(v) for v in real):
        kind = "timestamp"
    elif real and not any(is_number(v, decimal) for v in real):
        kind = "text"
    elif not real and not named:
        kind = "text"  # an unnamed, empty column (trailing delimiter)
    else:
        kind = "number"
    epoch_integer = bool(real) and all(re.fullmatch(r"[+-]?\d+", v) for v in real) \
        and abs(int(real[0])) >= 10**11
    return kind, epoch_integer


@dataclass
class _Header:
    """Names, units and descriptions found above the data, per column."""

    names: list[str]
    units: list[str]
    descriptions: list[str]
    has_header: bool
    x_column: bool = False  # column 0 is the x (time) values beside label rows


def _header_rows(rows: list[list[str]], n: int) -> _Header:
    """Names from the first row, units or descriptions from the rows under it."""
    names = list(rows[0]) if rows else [""] * n
    units = [""] * n
    descriptions = [""] * n
    for row in rows[1:]:
        if _is_unit_row(row):
            units = [_bare_unit(u) or units[i] for i, u in enumerate(row)]
        else:
            descriptions = [d or descriptions[i] for i, d in enumerate(row)]
    return _Header(names, units, descriptions, bool(rows))


def _apply_labels(header: _Header, labels: dict[str, list[str]], n: int) -> dict[str, str]:
    """Names and units from metadata rows (``Channel name``, ``Unit``); the rest as pairs.

    A label row of ``n`` fields holds values for columns 1.. (the first column of the
    data is then the x/time column); one of ``n + 1`` fields for every column.
    """
    info: dict[str, str] = {}
    for key, row in labels.items():
        values = row[1:]
        shift = 1 if len(row) == n else 0
        target = None
        if key in NAME_LABELS and not header.has_header:
            target = header.names
        elif key in UNIT_LABELS:
            target = header.units
        if target is not None:
            for i, v in enumerate(values):
                if v and not target[i + shift]:
                    target[i + shift] = v
            continue
        real = [v for v in values if v]
        if real:
            info[key] = real[0] if all(v == real[0] for v in real) else ",".join(real)
    named = [r for k, r in labels.items() if k in NAME_LABELS]
    if named and not header.has_header:
        header.has_header = True
        header.x_column = any(len(r) == n for r in named)
    return info


def _columns(header: _Header, n: int, rows: list[list[str]], decimal: str
             ) -> tuple[Column, ...]:
    cols = []
    for i in range(n):
        raw = header.names[i]
        name, unit = split_unit(raw) if raw else (f"column {i + 1}", "")
        name = name or f"column {i + 1}"
        if header.units[i]:
            unit = header.units[i]
            raw = f"{raw} [{unit}]"
        values = [r[i].strip() for r in rows if len(r) == n]
        kind, epoch_integer = _column_kind(values, decimal, bool(raw) or not header.has_header)
        if i == 0 and header.x_column and kind == "number":
            name = raw = "Time"  # the x values under the label column of metadata rows
        if not unit and header.descriptions[i]:
            described = split_unit(header.descriptions[i])[1]
            unit = described if conversion(described) is not None else ""
        cols.append(Column(i, name, unit, raw, kind, epoch_integer, header.descriptions[i]))
    return tuple(cols)


def _read_head(path: Path, size: int) -> tuple[list[str], str, bool]:
    """Complete lines of the first ``size`` bytes, the encoding, and whether that is all."""
    with open(path, "rb") as fh:
        data = fh.read(size + 1)
    whole = len(data) <= size
    text, encoding = decode(data[:size], path)
    lines = text.splitlines()
    if not whole and lines:
        lines = lines[:-1]  # cut mid-line
    return lines, encoding, whole


def _tail_rows(path: Path, head_chars: int, encoding: str, delimiter: str, n: int,
               decimal: str) -> list[list[str]]:
    """Data rows of the last :data:`TAIL_BYTES` of a file longer than its head."""
    size = path.stat().st_size
    if size <= head_chars + TAIL_BYTES // 4:
        return []
    with open(path, "rb") as fh:
        fh.seek(max(0, size - TAIL_BYTES))
        text = fh.read().decode("latin-1" if encoding == "latin-1" else "utf-8",
                                errors="replace")
    rows = []
    for line in text.splitlines()[1:][-200:]:
        if line.strip() and not is_comment(line):
            fields = split_fields(line, delimiter)
            if _is_data(fields, n, decimal):
                rows.append(fields)
    return rows


def detect_layout(path: Path) -> Layout:
    """Find delimiter, decimal mark, preamble, header and columns of a text recording.

    The head read grows (doubling from :data:`HEAD_BYTES`) until it holds the first
    data lines, so a preamble or header of any length up to :data:`MAX_HEAD_BYTES` is
    read.

    Raises
    ------
    FormatError
        For binary content, or a file without any data line.
    """
    size = HEAD_BYTES
    while True:
        lines, encoding, whole = _read_head(path, size)
        try:
            found = _find_layout(path, lines, encoding, complete=whole)
        except FormatError:
            if whole or size >= MAX_HEAD_BYTES:
                if not whole:
                    raise FormatError(f"{path}: no data lines in the first "
                                      f"{MAX_HEAD_BYTES >> 20} MiB") from None
                raise
            found = None
        if found is not None:
            return found
        size *= 2


def _find_layout(path: Path, lines: list[str], encoding: str, *, complete: bool
                 ) -> Layout | None:
    """The layout from the head ``lines``; ``None`` when more lines are needed."""
    content = [(i, ln) for i, ln in enumerate(lines) if ln.strip() and not is_comment(ln)]
    if not content:
        raise FormatError(f"{path}: no data lines (only comments or blank lines)")
    delimiter, n = _pick_delimiter([ln for _, ln in content])
    decimal = _pick_decimal([ln for _, ln in content], delimiter)
    keep = max(5, min(200, 200_000 // max(n, 1)))  # rows typed: fewer for wide files
    split = []
    first = None
    for i, ln in content:  # split up to ``keep`` lines past the first data line
        split.append((i, split_fields(ln, delimiter)))
        if first is None and _is_data(split[-1][1], n, decimal):
            first = len(split) - 1
        if first is not None and len(split) > first + keep:
            break
    if first is None:
        raise FormatError(f"{path}: no numeric data lines found (delimiter "
                          f"{'whitespace' if delimiter == WHITESPACE else repr(delimiter)})")
    if not complete and len(split) - first < min(keep, MIN_CONTENT_LINES):
        return None  # too few rows to tell the columns' kinds: read more
    data_line = split[first][0]
    labels: dict[str, list[str]] = {}
    header_rows: list[list[str]] = []
    pre_end = data_line
    for k in range(first - 1, -1, -1):
        line_no, fields = split[k]
        label = _label_row(fields)
        if label is not None and len(fields) in (n, n + 1):
            labels.setdefault(label, fields)
        elif len(fields) == n and not _is_data(fields, n, decimal) and not labels and \
                not _is_known_pair(lines[line_no]) and \
                len(header_rows) < 3 and (not header_rows or line_no == pre_end - 1) and \
                sum(1 for f in fields if f) * 2 >= n:
            header_rows.insert(0, fields)
        else:
            break
        pre_end = line_no
    header = _header_rows(header_rows, n)
    info = _apply_labels(header, labels, n)
    pairs, meta, problem = parse_preamble(
        lines[:pre_end] + [ln for ln in lines[pre_end:data_line] if is_comment(ln)], delimiter)
    pairs.update({k: v for k, v in info.items() if k not in pairs})
    rows = [f for _, f in split[first:first + keep]]
    head_chars = sum(len(ln) + 1 for ln in lines)
    tail = _tail_rows(path, head_chars, encoding, delimiter, n, decimal)
    return Layout(path, delimiter, decimal, _columns(header, n, rows, decimal),
                  header.has_header, data_line, pairs, meta, encoding,
                  (f"{path}: {problem}",) if problem else (),
                  (tuple(tuple(r) for r in rows), tuple(tuple(r) for r in tail)))


def locate_rows(layout: Layout, *, bad_value: tuple[int, str] | None = None,
                ragged: bool = False) -> list[tuple[int, str]]:
    """Scan the file for problem lines (error path only; returns 1-based line numbers).

    Parameters
    ----------
    layout : Layout
        The file's layout.
    bad_value : (int, str), optional
        Column index and cell text to find: the first line where that column holds it.
    ragged : bool
        Find every data line whose number of fields is not ``layout.n_fields``.
    """
    found: list[tuple[int, str]] = []
    with open(layout.path, encoding=layout.encoding, errors="replace") as fh:
        for lineno, line in enumerate(fh, start=1):
            if lineno <= layout.data_line or not line.strip() or is_comment(line):
                continue
            fields = split_fields(line.rstrip("\r\n"), layout.delimiter)
            if ragged and len(fields) != layout.n_fields:
                found.append((lineno, f"{len(fields)} fields"))
            elif bad_value is not None and len(fields) > bad_value[0] and \
                    fields[bad_value[0]] == bad_value[1].strip():
                return [(lineno, fields[bad_value[0]])]
    return found


def row_line(layout: Layout, row: int) -> int:
    """1-based line number of data row ``row`` (0-based, counting well-formed rows only)."""
    seen = -1
    with open(layout.path, encoding=layout.encoding, errors="replace") as fh:
        for lineno, line in enumerate(fh, start=1):
            if lineno <= layout.data_line or not line.strip() or is_comment(line):
                continue
            if len(split_fields(line.rstrip("\r\n"), layout.delimiter)) == layout.n_fields:
                seen += 1
                if seen == row:
                    return lineno
    return layout.data_line + row + 1
