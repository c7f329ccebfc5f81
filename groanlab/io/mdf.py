"""ASAM MDF 4 (and 3) recordings through asammdf, conversions applied.

Vector CANape/vSignalyzer, ETAS INCA, CSS Electronics and IPEmotion loggers write them.

How an MDF file becomes channels:

- every numeric channel of every channel group is a channel named as in the file (a
  name met in an earlier group gets `` [group N]``), with its conversion (linear,
  rational, tabular ...) applied, as asammdf's ``raw=False`` gives it;
- its times are its group's master channel (s); the rate is the uniform rate of those
  times, if they are uniform (MDF stores times, not a rate);
- the absolute start is the header's ``abs_time`` (UTC ns; ``meta["start_ns"]``);
- units are the channels' (or their conversion's) unit texts, converted to SI where
  known (the text as written stays in ``meta["raw_unit"]``).

Channels whose values are texts (verbal conversions), byte arrays or structures, and
groups whose master is not time (angle, distance), are listed in
``meta["skipped_channels"]``.

asammdf copies a file whose identification block says "unfinalized" into a temporary
folder to finalise it, and leaves the copy behind when the file then fails to open (any
damaged file whose flag bytes happen to be non-zero); it is given a temporary folder of
groanlab's own (:func:`groanlab._util.atomic.scratch_folder`), removed after every read.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from groanlab._util.atomic import scratch_folder
from groanlab._util.limits import DecodedBudget
from groanlab.errors import FormatError
from groanlab.io import columns, daq
from groanlab.recording import Recording, uniform_rate

NAME = "mdf"
SUFFIXES = (".mf4", ".mdf")

#: MDF master sync types that are not time (MDF 4: 2 angle, 3 distance, 4 index).
_NOT_TIME = {2: "angle", 3: "distance", 4: "index"}


def sniff(head: bytes) -> bool:
    """True for an MDF identification block (``MDF`` or ``UnFinMF``, unfinalized)."""
    return head[:8] in (b"MDF     ", b"UnFinMF ")


def _catalogue(path: Path, mdf: Any) -> tuple[dict[str, tuple[int, int]], list[str]]:
    """Channel name -> (group, index) for non-master channels, and the skipped names."""
    found: dict[str, tuple[int, int]] = {}
    skipped: list[str] = []
    taken: set[str] = set()
    budget = DecodedBudget(path)
    for gi, group in enumerate(mdf.groups):
        master = mdf.masters_db.get(gi)
        sync = getattr(group.channels[master], "sync_type", 1) if master is not None else 1
        cycles = int(group.channel_group.cycles_nr)
        for ci, ch in enumerate(group.channels):
            if ci == master:
                continue
            daq.check_samples(path, ch.name, cycles, budget)
            name = daq.unique_name(ch.name, taken, f"group {gi}")
            if sync in _NOT_TIME:
                skipped.append(f"{name} (master is {_NOT_TIME[sync]})")
            elif cycles > 0:
                found[name] = (gi, ci)
    return found, skipped


def _load(path: Path, channels: Sequence[str] | None
          ) -> tuple[dict[int, tuple[np.ndarray, dict]], list[str], int | None]:
    """Group -> (times, {name: (values, unit, meta)}), skipped names and start (ns)."""
    from asammdf import MDF

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # asammdf warns about foreign blocks it skips
        with scratch_folder("mdf") as scratch, \
                MDF(path, temporary_folder=scratch) as mdf:
            found, skipped = _catalogue(path, mdf)
            names = daq.wanted(path, list(found), channels)
            selected = mdf.select([(None, *found[n]) for n in names], raw=False,
                                  copy_master=False) if names else []
            header = mdf.header
            start_ns = getattr(header, "abs_time", None)
            start_ns = int(start_ns) if start_ns else daq.datetime64_ns(header.start_time)
    groups: dict[int, tuple[np.ndarray, dict]] = {}
    for name, sig in zip(names, selected, strict=True):
        gi, ci = found[name]
        values = np.asarray(sig.samples)
        if values.ndim != 1 or values.dtype.kind not in "fiub":
            skipped.append(name)
            continue
        _, table = groups.setdefault(gi, (np.asarray(sig.timestamps, dtype=np.float64), {}))
        unit = str(sig.unit or "")
        table[name] = (values, unit, {"group": gi, "index": ci, "raw_unit": unit})
    return groups, skipped, start_ns


def _build(t: np.ndarray, table: dict, where: str, t_from: float | None,
           t_to: float | None) -> columns.Built:
    """A group's signals: on a stated rate when its master times are uniform (then they
    are sorted, without duplicates or gaps), else on the times themselves."""
    rate = uniform_rate(t)
    if rate is not None:
        return columns.build_uniform(table, where=where, fs=rate, t0=float(t[0]),
                                     t_from=t_from, t_to=t_to)
    return columns.build_signals(t, table, where=where, t_from=t_from, t_to=t_to)


def read(path: str | os.PathLike, *, channels: Sequence[str] | None = None,
         t_from: float | None = None, t_to: float | None = None,
         strict: bool = False) -> Recording:
    """Read an MDF file (see the module docstring for names, times and units).

    Parameters
    ----------
    path : path-like
        An ``.mf4`` (MDF 4.x) or ``.mdf`` (MDF 3.x) file.
    channels : sequence of str, optional
        Channel names to keep (default: every numeric channel).
    t_from, t_to : float, optional
        Time window (s from the recording start).
    strict : bool
        Time disorder (a recovery) raises instead of warning, via :func:`groanlab.io.read`.

    Returns
    -------
    Recording
    """
    path = Path(path)
    with daq.quiet_finalizers(), daq.library_log("asammdf"), \
            daq.library_errors(path, "MDF"):
        groups, skipped, start_ns = _load(path, channels)
    if not groups:
        raise FormatError(f"{path}: no numeric channel with samples"
                          + (f" (skipped: {', '.join(skipped[:5])})" if skipped else ""))
    firsts = [float(t[0]) for t, _ in groups.values() if t.size]
    origin = min(firsts) if firsts else 0.0
    built = [_build(t - origin if origin else t, table, str(path), t_from, t_to)
             for t, table in groups.values()]
    meta: dict[str, Any] = {"start_ns": None if start_ns is None
                            else start_ns + round(origin * 1e9),
                            "time_source": "group master channels"}
    if origin:
        meta["time_offset_s"] = origin
    if skipped:
        meta["skipped_channels"] = skipped
    return daq.finish(path, built, meta)
