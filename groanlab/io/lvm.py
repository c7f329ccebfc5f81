"""LabVIEW Measurement files (LVM text, Delta_X or X columns, segments), own parser.

LabVIEW's "Write To Measurement File" and NI SignalExpress write them.

How an LVM file becomes channels:

- the file header gives the field separator (``Separator``: Tab or Comma) and the
  decimal separator (``Decimal_Separator``; ``.`` when absent) and says where the
  times are (``X_Columns``: ``No``, ``One`` or ``Multi``);
- each segment header gives per channel the sample interval ``Delta_X`` (s), the first
  time ``X0``, the unit ``Y_Unit_Label`` (converted to SI where known; the label as
  written stays in ``meta["raw_unit"]``) and the start ``Date``/``Time``;
- channel names are the column headings of the data block;
- times are the X column of the channel when the file has one, else ``X0 + i *
  Delta_X`` (the rate is then exactly ``1 / Delta_X``);
- segments that repeat a channel continue it, at their own start time (``Date``/
  ``Time`` relative to the first segment's; one after the other when absent).

LVM dates are local time without a zone: ``meta["start_ns"]`` stays ``None`` and the
first segment's local date and time are in ``meta["lvm_start_local"]``. A ``Comment``
column is not a channel.
"""

from __future__ import annotations

import datetime as dt
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from groanlab.errors import FormatError
from groanlab.io import columns, daq
from groanlab.recording import Recording

NAME = "lvm"
SUFFIXES = (".lvm",)

_MAGIC = b"LabVIEW Measurement"
#: Largest LVM file read (bytes): the text is parsed in memory, about ten times its size.
MAX_BYTES = 1 << 30
#: Most channels one segment may declare.
MAX_CHANNELS = 10_000
_END = "***End_of_Header***"


def sniff(head: bytes) -> bool:
    """True for the ``LabVIEW Measurement`` first line."""
    return head.lstrip(b"\xef\xbb\xbf").startswith(_MAGIC)


@dataclass
class _Piece:
    """One channel's samples in one segment."""

    values: list[float]
    times: list[float] = field(default_factory=list)
    delta_x: float | None = None
    x0: float = 0.0
    start: dt.datetime | None = None
    unit: str = ""
    declared: int | None = None  # the header's Samples


def _decode(path: Path) -> tuple[list[str], bool]:
    """The file's lines, without a last line cut short, and whether one was."""
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise FormatError(f"{path}: LVM text of {size / 2**30:.1f} GiB, above the limit of "
                          f"{MAX_BYTES / 2**30:.0f} GiB; export TDMS for recordings this long")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("cp1252", errors="replace")  # LabVIEW on Windows
    lines = text.splitlines()
    cut = bool(lines) and not text.endswith(("\n", "\r")) and lines[-1].strip() != ""
    return (lines[:-1] if cut else lines), cut


def _number(text: str, decimal: str) -> float:
    text = text.strip()
    if not text:
        return float("nan")
    return float(text.replace(decimal, ".") if decimal != "." else text)


def _stamp(date: str, time: str, decimal: str) -> dt.datetime | None:
    try:
        day = dt.datetime.strptime(date.strip(), "%Y/%m/%d")
        hms, _, frac = time.strip().replace(decimal, ".").partition(".")
        h, m, s = (int(x) for x in hms.split(":"))
        micro = int((frac + "000000")[:6]) if frac else 0
        return day.replace(hour=h, minute=m, second=s, microsecond=micro)
    except ValueError:
        return None


class _Parser:
    """Walks the lines of an LVM file: file header, then segments."""

    def __init__(self, path: Path, lines: list[str]) -> None:
        self.path, self.lines, self.i = path, lines, 0
        self.sep = "," if any(ln.startswith("Separator,Comma") for ln in lines[:30]) else "\t"
        self.header = self._block()
        self.decimal = self.header.get("Decimal_Separator", ["."])[0] or "."
        self.x_columns = (self.header.get("X_Columns", ["One"])[0] or "One").capitalize()

    def _fields(self, line: str) -> list[str]:
        return line.split(self.sep)

    def _block(self) -> dict[str, list[str]]:
        """Key -> values of a header block up to ``***End_of_Header***``."""
        out: dict[str, list[str]] = {}
        while self.i < len(self.lines):
            parts = self._fields(self.lines[self.i])
            self.i += 1
            if parts[0].strip() == _END:
                return out
            if parts[0].strip():
                out.setdefault(parts[0].strip(), parts[1:])
        raise FormatError(f"{self.path}: LVM header without {_END} (truncated?)")

    def _slots(self, n: int) -> list[int]:
        """Field index of each channel's value in rows and per-channel header lines."""
        return [2 * k + 1 for k in range(n)] if self.x_columns == "Multi" else \
            [k + 1 for k in range(n)]

    def segments(self) -> list[dict[str, _Piece]]:
        out = []
        while self.i < len(self.lines):
            if not self.lines[self.i].strip(self.sep + " \r"):
                self.i += 1
                continue
            if not self.lines[self.i].startswith("Channels"):
                raise FormatError(f"{self.path}: line {self.i + 1}: expected a segment "
                                  "header ('Channels ...')")
            out.append(self._segment())
        return out

    def _segment(self) -> dict[str, _Piece]:
        head = self._block()
        try:
            n = int(head["Channels"][0])
        except (KeyError, ValueError, IndexError):
            raise FormatError(f"{self.path}: segment header without a channel count "
                              "(Channels)") from None
        if not 0 < n <= MAX_CHANNELS:
            raise FormatError(f"{self.path}: line {self.i}: {n} channels (1 to "
                              f"{MAX_CHANNELS})")
        slots = self._slots(n)
        names = self._fields(self.lines[self.i]) if self.i < len(self.lines) else []
        self.i += 1
        pieces: dict[str, _Piece] = {}
        for k, slot in enumerate(slots):
            def cell(key: str, default: str = "", slot: int = slot) -> str:
                vals = head.get(key, [])
                return vals[slot - 1] if slot - 1 < len(vals) else default
            name = names[slot].strip() if slot < len(names) and names[slot].strip() \
                else f"channel {k + 1}"
            dx, count = cell("Delta_X"), cell("Samples").strip()
            pieces[name] = _Piece([], delta_x=_number(dx, self.decimal) if dx else None,
                                  declared=int(count) if count.isdigit() else None,
                                  x0=_number(cell("X0", "0"), self.decimal),
                                  start=_stamp(cell("Date"), cell("Time"), self.decimal),
                                  unit=cell("Y_Unit_Label").strip())
        self._rows(list(pieces.values()), slots)
        return pieces

    def _rows(self, pieces: list[_Piece], slots: list[int]) -> None:
        while self.i < len(self.lines):
            line = self.lines[self.i]
            if not line.strip(self.sep + " \r") or line.startswith("Channels"):
                return
            parts = self._fields(line)
            try:
                for piece, slot in zip(pieces, slots, strict=True):
                    piece.values.append(_number(parts[slot], self.decimal)
                                        if slot < len(parts) else float("nan"))
                    if self.x_columns != "No":
                        piece.times.append(_number(parts[slot - 1 if self.x_columns ==
                                                         "Multi" else 0], self.decimal))
            except ValueError:
                raise FormatError(f"{self.path}: line {self.i + 1}: not a number in "
                                  f"{line.strip()[:60]!r}") from None
            self.i += 1


def _join(path: Path, name: str, parts: list[_Piece]) -> tuple[Any, ...]:
    """(times or None, values, rate or None, t0) of one channel over its segments."""
    first = parts[0]
    values = np.concatenate([np.asarray(p.values, dtype=np.float64) for p in parts])
    uniform = all(not p.times for p in parts)
    if uniform and len(parts) == 1:
        if first.delta_x is None or not first.delta_x > 0:
            raise FormatError(f"{path}: channel {name!r}: no Delta_X and no X column")
        return None, values, 1.0 / first.delta_x, first.x0
    times, end = [], None
    for p in parts:
        if p.times:
            local = np.asarray(p.times, dtype=np.float64)
        else:
            local = p.x0 + np.arange(len(p.values)) * (p.delta_x or np.nan)
        if p.start is not None and first.start is not None:
            offset = (p.start - first.start).total_seconds()
        else:
            offset = 0.0 if end is None else end + (p.delta_x or 0.0) - float(local[0])
        times.append(local + offset)
        end = float(times[-1][-1]) if local.size else end
    return np.concatenate(times), values, None, 0.0


def read(path: str | os.PathLike, *, channels: Sequence[str] | None = None,
         t_from: float | None = None, t_to: float | None = None,
         strict: bool = False) -> Recording:
    """Read an LVM file (see the module docstring for separators, times and segments).

    Parameters
    ----------
    path : path-like
        A ``.lvm`` file.
    channels : sequence of str, optional
        Channel names (column headings) to keep.
    t_from, t_to : float, optional
        Time window (s).
    strict : bool
        A file cut short or time disorder (recoveries) raise instead of warning, via
        :func:`groanlab.io.read`.

    Returns
    -------
    Recording
    """
    path = Path(path)
    lines, cut = _decode(path)
    recovered = [f"{path}: last line cut short (no line end): dropped"] if cut else []
    if not lines or not lines[0].startswith(_MAGIC.decode()):
        raise FormatError(f"{path}: not an LVM file (no 'LabVIEW Measurement' line)")
    by_name: dict[str, list[_Piece]] = {}
    with daq.library_errors(path, "LVM"):  # a header field that is not a number ...
        parser = _Parser(path, lines)
        for seg in parser.segments():
            for name, piece in seg.items():
                if piece.values:
                    by_name.setdefault(name, []).append(piece)
    if not by_name:
        raise FormatError(f"{path}: LVM file without data rows")
    for name, parts in by_name.items():
        held = sum(len(p.values) for p in parts)
        if all(p.declared is not None for p in parts) and \
                held < sum(p.declared for p in parts):
            recovered.append(f"{path}: channel {name!r}: the header declares "
                             f"{sum(p.declared for p in parts)} samples, the file holds {held} "
                             "(cut short); read what is there")
    bases: list[tuple[Any, ...]] = []  # (times, rate, t0, dx, table): channels sharing times
    for name in daq.wanted(path, [n for n in by_name if n.lower() != "comment"], channels):
        parts = by_name[name]
        t, values, fs, t0 = _join(path, name, parts)
        unit = parts[0].unit
        column = (values, unit, {"raw_unit": unit, "segments": len(parts)})
        for bt, bfs, bt0, _, table in bases:
            if bfs == fs and bt0 == t0 and next(iter(table.values()))[0].size == values.size \
                    and (t is None or np.array_equal(bt, t)):
                table[name] = column
                break
        else:
            bases.append((t, fs, t0, parts[0].delta_x, {name: column}))
    built = [columns.build_uniform(table, where=str(path), fs=fs, t0=t0, t_from=t_from,
                                   t_to=t_to) if fs is not None else
             columns.build_signals(t, table, where=str(path), t_from=t_from, t_to=t_to,
                                   exact_fs=1.0 / dx if dx else None)
             for t, fs, t0, dx, table in bases]
    start = next(iter(by_name.values()))[0].start
    meta: dict[str, Any] = {"start_ns": None, "time_source": "X column" if
                            parser.x_columns != "No" else "X0 + Delta_X"}
    if start is not None:
        meta["lvm_start_local"] = start.isoformat()
    return daq.finish(path, built, meta, recovered=recovered)
