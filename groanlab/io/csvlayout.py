"""The layout of a delimited text recording, found from its first lines.

:func:`detect_layout` reads the head of a CSV/TSV file and finds

- the **delimiter**: tab, semicolon, comma or runs of whitespace (the one that splits
  the data lines into the same number of fields, more than one where possible);
- the **decimal mark**: ``,`` when numbers such as ``1,25`` appear with a tab, semicolon
  or whitespace delimiter, else ``.``;
- **comment and preamble lines** before the header: lines starting with ``#``, ``%`` or
  ``//``, and free text written by a logger. ``key = value`` and ``key: value`` pairs in
  them are kept (``fs = 10000``, ``sample_rate: 10 kHz``, ``start = 2024-05-01T10:00Z``),
  and a ``# groanlab {...}`` line carries the JSON written by groanlab's CSV writer;
- the **header** (or none: then columns are named ``column 1``, ``column 2`` ...), and
  a row of units under it (``s, g, bar`` or ``[s], [g]``), as data loggers export;
- per column the channel name and unit from ``name [unit]``, ``name (unit)`` or
  ``name/unit`` (only when the unit is one :mod:`groanlab.units` knows).

Nothing is evaluated: the JSON line is parsed with :func:`json.loads`.
"""

from __future__ import annotations

import csv as _csv
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from groanlab.errors import FormatError
from groanlab.units import si_unit

#: Bytes read to find the layout.
HEAD_BYTES = 64 * 1024
COMMENT_PREFIXES = ("#", "%", "//")
WHITESPACE = "whitespace"
_DELIMITERS = ("\t", ";", ",", "|")
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_COMMA_NUMBER = re.compile(r"^[+-]?\d+,\d+([eE][+-]?\d+)?$")
_SPECIAL = {"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "-infinity",
            "+infinity", "na", "n/a", "null", "none", "#n/a", ""}
_TIMESTAMP = re.compile(r"^\d{4}-\d{2}-\d{2}([T ]\d{2}:\d{2}(:\d{2}(\.\d+)?)?)?"
                        r"(Z|[+-]\d{2}:?\d{2})?$")
_UNIT_BRACKETS = re.compile(r"^(?P<name>.*?)\s*[\[(](?P<unit>[^\[\]()]*)[\])]\s*$")
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f]")
_KEY_VALUE = re.compile(r"^\s*(?P<key>[A-Za-z][\w .-]*?)\s*[:=]\s*(?P<value>.+?)\s*$")


@dataclass(frozen=True)
class Column:
    """One column of the file: its channel name, unit as written, and the header."""

    index: int
    name: str
    unit: str
    header: str
    kind: str = "number"  # "number", "text" (skipped), "timestamp" (ISO 8601 strings)
    epoch_integer: bool = False  # integers >= 1e11 (epoch ms/us/ns): read as int64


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

    @property
    def n_fields(self) -> int:
        """Number of fields in a data row."""
        return len(self.columns)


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


def _field_counts(lines: list[str], delimiter: str) -> list[int]:
    return [len(split_fields(line, delimiter)) for line in lines]


def _pick_delimiter(lines: list[str]) -> tuple[str, int]:
    """The delimiter splitting the most lines into one common number (> 1) of fields.

    Ties go to the first of tab, ``;``, ``,``, ``|``, whitespace (so ``1,5;2,5`` is two
    fields with decimal commas).
    """
    tail = lines[-200:]
    best, best_support = (",", 1), 0
    for d in (*_DELIMITERS, WHITESPACE):
        counts = [c for c in _field_counts(tail, d) if c > 1]
        if not counts:
            continue
        n = max(sorted(set(counts)), key=counts.count)
        if counts.count(n) > best_support:
            best, best_support = (d, n), counts.count(n)
    return best


def _pick_decimal(lines: list[str], delimiter: str) -> str:
    if delimiter == ",":
        return "."
    fields = [f for line in lines[-50:] for f in split_fields(line, delimiter)]
    if any(_COMMA_NUMBER.match(f) for f in fields) and not any(
            re.fullmatch(r"[+-]?\d+\.\d+([eE][+-]?\d+)?", f) for f in fields):
        return ","
    return "."


def _is_data(fields: list[str], n: int, decimal: str) -> bool:
    if len(fields) != n:
        return False
    numeric = [is_number(f, decimal) or is_timestamp(f) for f in fields]
    real = [f for f in fields if f.strip().lower() not in _SPECIAL]
    return sum(numeric) * 2 >= n and any(
        (is_number(f, decimal) or is_timestamp(f)) for f in real)


def parse_preamble(lines: list[str]) -> tuple[dict[str, str], dict[str, Any], str | None]:
    """``key = value`` pairs, the ``# groanlab {...}`` JSON and the error in it, if any."""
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
        m = _KEY_VALUE.match(text)
        if m:
            key = re.sub(r"[\s.-]+", "_", m.group("key").strip().lower())
            pairs[key] = m.group("value")
    return pairs, meta, problem


def _bare_unit(text: str) -> str:
    t = text.strip()
    return t[1:-1].strip() if len(t) >= 2 and t[0] + t[-1] in ("[]", "()") else t


def _is_unit_row(fields: list[str]) -> bool:
    """True for a row of units under the names (``s, g, bar``; ``[s], [g]``; blanks)."""
    units = [_bare_unit(f) for f in fields]
    return any(units) and all(not u or si_unit(u) is not None for u in units)


def _columns(header: list[str] | None, n: int, rows: list[list[str]], decimal: str,
             unit_row: list[str] | None = None) -> tuple[Column, ...]:
    cols = []
    for i in range(n):
        raw = header[i] if header is not None else ""
        name, unit = split_unit(raw) if raw else (f"column {i + 1}", "")
        name = name or f"column {i + 1}"
        if unit_row is not None and _bare_unit(unit_row[i]):
            unit = _bare_unit(unit_row[i])
            raw = f"{raw} [{unit}]"
        values = [r[i].strip() for r in rows if len(r) == n]
        real = [v for v in values if v.lower() not in _SPECIAL]
        if real and all(is_timestamp(v) for v in real):
            kind = "timestamp"
        elif real and not any(is_number(v, decimal) for v in real):
            kind = "text"
        elif not real and header is not None and not raw:
            kind = "text"  # an unnamed, empty column (trailing delimiter)
        else:
            kind = "number"
        epoch_integer = bool(real) and all(re.fullmatch(r"[+-]?\d+", v) for v in real) \
            and abs(int(real[0])) >= 10**11
        cols.append(Column(i, name, unit, raw, kind, epoch_integer))
    return tuple(cols)


def detect_layout(path: Path) -> Layout:
    """Find delimiter, decimal mark, preamble, header and columns of a text recording.

    Raises
    ------
    FormatError
        For binary content, or a file without any data line.
    """
    with open(path, "rb") as fh:
        data = fh.read(HEAD_BYTES + 1)
    truncated = len(data) > HEAD_BYTES
    text, encoding = decode(data[:HEAD_BYTES], path)
    lines = text.splitlines()
    if truncated and lines:
        lines = lines[:-1]  # cut mid-line
    content = [(i, ln) for i, ln in enumerate(lines) if ln.strip() and not is_comment(ln)]
    if not content:
        raise FormatError(f"{path}: no data lines (only comments or blank lines)")
    delimiter, n = _pick_delimiter([ln for _, ln in content])
    decimal = _pick_decimal([ln for _, ln in content], delimiter)
    split = []
    first = None
    for i, ln in content:  # split up to 200 lines past the first data line
        split.append((i, split_fields(ln, delimiter)))
        if first is None and _is_data(split[-1][1], n, decimal):
            first = len(split) - 1
        if first is not None and len(split) > first + 200:
            break
    if first is None:
        raise FormatError(f"{path}: no numeric data lines found (delimiter "
                          f"{'whitespace' if delimiter == WHITESPACE else repr(delimiter)})")
    data_line = split[first][0]
    header = None
    pre_end = data_line
    unit_row = None
    if first > 0 and len(split[first - 1][1]) == n and not _is_data(split[first - 1][1], n,
                                                                     decimal):
        header = split[first - 1][1]
        pre_end = split[first - 1][0]
        above = split[first - 2][1] if first > 1 else None
        if above is not None and len(above) == n and _is_unit_row(header) and \
                not _is_data(above, n, decimal):
            header, unit_row = above, header  # names on one row, units on the next
            pre_end = split[first - 2][0]
    pairs, meta, problem = parse_preamble(lines[:pre_end] + [ln for ln in lines[pre_end:data_line]
                                                       if is_comment(ln)])
    rows = [f for _, f in split[first:first + 200]]
    return Layout(path, delimiter, decimal, _columns(header, n, rows, decimal, unit_row),
                  header is not None, data_line, pairs, meta, encoding,
                  (f"{path}: {problem}",) if problem else ())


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
