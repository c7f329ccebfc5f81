"""NI TDMS recordings (LabVIEW, DAQmx, VeriStand, FlexLogger) through npTDMS.

How a TDMS file becomes channels:

- every numeric channel is a channel named ``group/channel`` (the group as prefix, as
  NI's own tools show it);
- its time base is the waveform's: ``wf_increment`` (s per sample) gives the rate,
  ``wf_start_time`` the absolute start (``meta["start_ns"]``: the earliest channel's)
  and ``wf_start_offset`` the time of the first sample after it; a start time of
  1904-01-01 (LabVIEW's zero) means relative times;
- a channel without ``wf_increment`` takes its times from a channel of the same group
  named ``time`` / ``t`` (in s, or a timestamp channel), else it is refused;
- its unit is the ``unit_string`` property, converted to SI where known (the text as
  written stays in ``meta["raw_unit"]``); DAQmx raw data are scaled by npTDMS.

String, boolean and timestamp channels (other than a time channel) are listed in
``meta["skipped_channels"]``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from groanlab._util.limits import DecodedBudget
from groanlab.errors import FormatError
from groanlab.io import columns, daq
from groanlab.recording import Recording

NAME = "tdms"
SUFFIXES = (".tdms",)

#: Seconds from LabVIEW's epoch (1904-01-01 UTC) to the Unix epoch.
LABVIEW_EPOCH_S = 2082844800
_TIME_NAMES = ("time", "t", "timestamp", "zeit")


def sniff(head: bytes) -> bool:
    """True for a TDMS segment lead-in (``TDSm``)."""
    return head[:4] == b"TDSm"


def _start_ns(stamp: Any) -> int | None:
    """Epoch ns of a raw TDMS timestamp (``None`` for LabVIEW's zero: not set)."""
    if stamp is None or not hasattr(stamp, "seconds"):
        return daq.datetime64_ns(stamp)
    if stamp.seconds == 0 and stamp.second_fractions == 0:
        return None
    frac_ns = (int(stamp.second_fractions) * 10**9) >> 64
    return (int(stamp.seconds) - LABVIEW_EPOCH_S) * 10**9 + frac_ns


def _is_numeric(channel: Any) -> bool:
    dtype = getattr(channel, "dtype", None)
    return dtype is not None and np.dtype(dtype).kind in "fiu"


def _time_channel(group: Any) -> Any | None:
    for ch in group.channels():
        if ch.name.strip().lower() in _TIME_NAMES:
            return ch
    return None


def _catalogue(path: Path, tdms: Any) -> tuple[dict[str, tuple[Any, Any]], list[str]]:
    """``group/channel`` -> (channel, group) for numeric channels, and the skipped names."""
    found: dict[str, tuple[Any, Any]] = {}
    skipped: list[str] = []
    budget = DecodedBudget(path)
    for group in tdms.groups():
        time_ch = _time_channel(group)
        for ch in group.channels():
            name = f"{group.name}/{ch.name}"
            daq.check_samples(path, name, len(ch), budget)
            if ch is time_ch and "wf_increment" not in ch.properties:
                continue  # the time base of its group's channels
            if _is_numeric(ch) and len(ch) > 0:
                found[name] = (ch, group)
            else:
                skipped.append(name)
    return found, skipped


def _channel(path: Path, name: str, ch: Any, group: Any) -> tuple[tuple, int | None]:
    """``(kind, values, unit, meta, rate or times, offset)`` and the absolute start (ns)."""
    props = ch.properties
    unit = str(props.get("unit_string", "") or "")
    meta = {"group": group.name, "channel": ch.name, "raw_unit": unit}
    values = ch[:]
    start = _start_ns(props.get("wf_start_time"))
    increment = props.get("wf_increment")
    if increment is not None:
        inc = float(increment)
        if not (np.isfinite(inc) and inc > 0):
            raise FormatError(f"{path}: channel {name!r}: wf_increment = {inc:g} s must be > 0")
        offset = float(props.get("wf_start_offset", 0.0) or 0.0)
        meta["wf_increment"] = inc
        return ("uniform", values, unit, meta, 1.0 / inc, offset), start
    time_ch = _time_channel(group)
    if time_ch is None or time_ch is ch or len(time_ch) != len(ch):
        raise FormatError(f"{path}: channel {name!r} has no wf_increment and group "
                          f"{group.name!r} no time channel of its length")
    raw_t = time_ch[:]
    if np.asarray(raw_t).dtype.kind == "M":
        ns = np.asarray(raw_t).astype("datetime64[ns]").astype(np.int64)
        start = int(ns.min())
        t = (ns - start) * 1e-9
    else:
        t = np.asarray(raw_t, dtype=np.float64)
    meta["time_channel"] = f"{group.name}/{time_ch.name}"
    return ("times", values, unit, meta, t, 0.0), start


def read(path: str | os.PathLike, *, channels: Sequence[str] | None = None,
         t_from: float | None = None, t_to: float | None = None,
         strict: bool = False) -> Recording:
    """Read a TDMS file (see the module docstring for names, times and units).

    Parameters
    ----------
    path : path-like
        A ``.tdms`` file (its ``.tdms_index`` is not needed).
    channels : sequence of str, optional
        ``group/channel`` names to keep (default: every numeric channel).
    t_from, t_to : float, optional
        Time window (s from the recording start).
    strict : bool
        A damaged last segment read up to the damage (a recovery) raises instead of
        warning, via :func:`groanlab.io.read`.

    Returns
    -------
    Recording
    """
    from nptdms import TdmsFile

    path = Path(path)
    with daq.library_log("nptdms") as logged, daq.library_errors(path, "TDMS"), \
            TdmsFile.open(path, raw_timestamps=True) as tdms:
        found, skipped = _catalogue(path, tdms)
        names = daq.wanted(path, list(found), channels)
        pieces = {n: _channel(path, n, *found[n]) for n in names}
    # npTDMS reads a damaged last segment up to the damage and says so
    recovered = [f"{path}: {msg} (npTDMS)" for msg in dict.fromkeys(logged)]
    starts = [s for _, s in pieces.values() if s is not None]
    start_ns = min(starts) if starts else None
    built = []
    for name, (spec, start) in pieces.items():
        kind, values, unit, meta, base, offset = spec
        shift = (start - start_ns) * 1e-9 if start is not None and start_ns is not None else 0.0
        table = {name: (values, unit, meta)}
        if kind == "uniform":
            built.append(columns.build_uniform(table, where=str(path), fs=base,
                                               t0=shift + offset, t_from=t_from, t_to=t_to))
        else:
            built.append(columns.build_signals(base + shift, table, where=str(path),
                                               t_from=t_from, t_to=t_to))
    meta: dict[str, Any] = {"start_ns": start_ns,
                            "time_source": "wf_start_time + wf_increment"
                            if any(p[0][0] == "uniform" for p in pieces.values())
                            else "time channel"}
    if skipped:
        meta["skipped_channels"] = skipped
    return daq.finish(path, built, meta, recovered=recovered)
