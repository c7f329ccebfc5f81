"""``groanlab inspect PATH``: what is in a recording (format, time, channels, roles)."""

from __future__ import annotations

import argparse
import datetime as dt
from collections.abc import Mapping
from typing import Any

from groanlab.cli.common import add_read_args, add_strict_arg, emit, fmt, safe_text

HELP = "show a recording's format, duration, start time and channels (rate, unit, role)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``PATH``, ``--format NAME``, ``--fs HZ``, ``--time-column NAME``, ``--strict``."""
    p.add_argument("path", metavar="PATH", help="recording (CSV/TSV, MCAP, MAT ...)")
    p.add_argument("--format", metavar="NAME", default=None,
                   help="read as this format instead of guessing from suffix and content")
    add_read_args(p)
    add_strict_arg(p)


def _start_text(start_ns: int | None) -> str:
    if start_ns is None:
        return "unknown (relative times)"
    stamp = dt.datetime.fromtimestamp(start_ns // 10**9, tz=dt.UTC)
    frac = f"{start_ns % 10**9:09d}".rstrip("0")
    iso = stamp.strftime("%Y-%m-%dT%H:%M:%S") + (f".{frac}" if frac else "") + "Z"
    return f"{iso} ({start_ns} ns)"


def _unit_text(c: Mapping[str, Any]) -> str:
    """``m/s^2``, ``N (from kip)``, ``furlong (not SI)``, ``-`` for none."""
    unit, original = c["unit"] or "", c.get("unit_original") or ""
    if unit and not c.get("unit_si", True):
        return f"{unit} (not SI)"
    if original and original != unit:
        from groanlab._util.units import conversion

        same = conversion(original)
        if same is None or same.factor != 1.0 or same.offset != 0.0:
            return f"{unit} (from {original})"
    return unit or "-"


def human_summary(info: Mapping[str, Any]) -> str:
    """The readable table of ``groanlab inspect`` (names from files are escaped)."""
    chans = info["channels"]
    lines = [
        f"{safe_text(info['path'])}",
        f"  format       {safe_text(info['format'])}",
        f"  duration     {fmt(info['duration_s'], 's')}",
        f"  start        {_start_text(info['start_ns'])}",
        f"  time source  {safe_text(info.get('time_source') or '-')}",
        f"  channels     {len(chans)}",
    ]
    if info.get("warnings"):
        lines.insert(-1, f"  warnings     {len(info['warnings'])} (printed above as 'warning:')")
    if chans:
        rows = [("name", "samples", "rate", "unit", "role")]
        for c in chans:
            rate = fmt(c["rate_hz"], "Hz") + ("" if c["uniform"] else " (mean)")
            role = (c["role"] or "-") + ("?" if c.get("role_guessed") else "")
            rows.append((safe_text(c["name"]), str(c["samples"]), rate,
                         safe_text(_unit_text(c)), safe_text(role)))
        widths = [max(len(r[i]) for r in rows) for i in range(5)]
        lines.append("")
        for r in rows:
            lines.append("  " + "  ".join(cell.ljust(w) for cell, w in zip(r, widths,
                                                                          strict=True)).rstrip())
        if any(c.get("role_guessed") for c in chans):
            lines.append("  (role? = guessed from the channel name)")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Read the recording and print its summary (warnings go to stderr as they arise)."""
    from groanlab.io import read, summarize

    rec = read(args.path, format=args.format, strict=args.strict, fs=args.fs,
               time_column=args.time_column)
    emit(args, summarize(rec).to_dict(), human_summary)
    return 0
