"""Turning decoded MCAP columns into Signals: times, units, uniform bases.

Sample times: a message's header stamp when every message of the channel has a
non-zero one (``time_source`` names its field: ``"header.stamp"``, ``"stamp"``,
``"timestamp"``), else its log time (``"log_time"``);
a SampleBatch's samples are at ``t0_ns + i / sample_rate`` (``"t0_ns"``). Times are
float seconds from the earliest sample of the recording (``meta["start_ns"]``).
Consecutive batches that continue each other (same rate, next ``t0_ns`` within 1 % of
a sample period of where the previous ended) form one uniform Signal.
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Callable

import numpy as np

from groanlab._util.units import to_si
from groanlab.errors import DataQualityWarning
from groanlab.io.mcap import cdr
from groanlab.io.mcap.batched import Batch
from groanlab.io.mcap.decode import ChannelColumns
from groanlab.recording import Recording, Signal, uniform_rate


def _message_times(out: ChannelColumns, what: str) -> tuple[np.ndarray, str]:
    log = np.concatenate(out.log_ns) if out.log_ns else np.empty(0, np.int64)
    stamp = np.concatenate(out.stamp_ns) if out.stamp_ns else np.empty(0, np.int64)
    has_stamp = stamp.size and np.all(stamp >= 0)
    if has_stamp and np.any(stamp > 0):
        return stamp, out.stamp_field or "header.stamp"
    if has_stamp:
        warnings.warn(f"{what}: topic {out.topic}: every header stamp is zero; using log time",
                      DataQualityWarning, stacklevel=4)
    return log, "log_time"


def _column_pieces(out: ChannelColumns, what: str) -> list[tuple[str, np.ndarray, np.ndarray,
                                                                  str, str]]:
    """(name, t_ns, values, unit, time_source) of every per-message field.

    Fields present in every message share one time array (and one ordering).
    """
    paths = out.paths()
    if not paths:
        return []
    times, source = _message_times(out, what)
    order = np.argsort(times, kind="stable") if np.any(np.diff(times) < 0) else None
    shared = times if order is None else times[order]
    repeats = int(np.count_nonzero(np.diff(shared) == 0))
    if repeats:
        warnings.warn(f"{what}: topic {out.topic}: {repeats} messages repeat the time of the "
                      f"one before ({source}); kept as recorded", DataQualityWarning,
                      stacklevel=4)
    units = cdr.FIELD_UNITS.get(cdr.canonical_type(out.schema), {})
    pieces = []
    for path in paths:
        idx, values = out.column(path)
        if idx is None:
            t_ns, values = shared, (values if order is None else values[order])
        else:
            t_ns = times[idx]
            if np.any(np.diff(t_ns) < 0):
                sort = np.argsort(t_ns, kind="stable")
                t_ns, values = t_ns[sort], values[sort]
        pieces.append((f"{out.topic}:{path}", t_ns, values, units.get(path, ""), source))
    return pieces


def _batch_groups(batches: list[Batch]) -> dict[str, tuple[str, list[tuple[Batch, int]]]]:
    groups: dict[str, tuple[str, list[tuple[Batch, int]]]] = {}
    for batch in sorted(batches, key=lambda b: b.t0_ns):
        for row, name in enumerate(batch.names):
            groups.setdefault(name, (batch.units[row], []))[1].append((batch, row))
    return groups


def _in_window(items: list[tuple[Batch, int]], start_ns: int,
               window: tuple[float | None, float | None]) -> list[tuple[Batch, int]]:
    """The batches with a sample inside ``window`` (s from ``start_ns``; None: open)."""
    lo = -np.inf if window[0] is None else window[0]
    hi = np.inf if window[1] is None else window[1]
    kept = []
    for batch, row in items:
        first = (batch.t0_ns - start_ns) * 1e-9
        last = first + (batch.values.shape[1] - 1) / batch.sample_rate
        if last >= lo and first <= hi:
            kept.append((batch, row))
    return kept


def _batch_signal(name: str, unit: str, items: list[tuple[Batch, int]],
                  start_ns: int, what: str, role: str | None = None) -> Signal:
    values = np.concatenate([b.values[row] for b, row in items])
    values, si = to_si(values, unit)
    meta = {"time_source": "t0_ns", "raw_unit": unit, **({"role": role} if role else {})}
    first = items[0][0]
    contiguous = all(
        b.sample_rate == a.sample_rate and abs(
            b.t0_ns - a.t0_ns - a.values.shape[1] * 1e9 / a.sample_rate
        ) <= 0.01 * 1e9 / a.sample_rate
        for (a, _), (b, _) in itertools.pairwise(items)
    )
    if contiguous:
        return Signal(name, values, si, fs=first.sample_rate,
                      t0=(first.t0_ns - start_ns) * 1e-9, meta=meta)
    warnings.warn(f"{what}: {name}: SampleBatch messages do not continue each other (gaps, "
                  "overlaps or rate changes); explicit sample times kept, nothing interpolated",
                  DataQualityWarning, stacklevel=4)
    t = np.concatenate([(b.t0_ns - start_ns) * 1e-9 + np.arange(b.values.shape[1]) /
                        b.sample_rate for b, _ in items])
    return Signal.from_times(name, t, values, unit=si, meta=meta)


def assemble(outputs: list[ChannelColumns], *, what: str, report: Callable[[str], None],
             window: tuple[float | None, float | None] = (None, None)) -> Recording:
    """A Recording of every channel decoded in ``outputs``.

    Parameters
    ----------
    outputs : list of ChannelColumns
        What each MCAP channel decoded to.
    what : str
        The file, for messages.
    report : callable
        Called with a message when something was dropped (a recovery).
    window : (float or None, float or None)
        The time window that will be applied (s from the start): batches wholly outside
        it (decoded only because their chunk was) are dropped before their time bases
        are joined.
    """
    pieces = [p for out in outputs if out.log_ns for p in _column_pieces(out, what)]
    batched = [(out.topic, _batch_groups(out.batches), out.roles) for out in outputs
               if out.batches]
    firsts = [int(t[0]) for _, t, *_ in pieces if t.size]
    firsts += [min(b.t0_ns for b in out.batches) for out in outputs if out.batches]
    start_ns = min(firsts, default=0)
    signals = []
    bases: dict[int, tuple[np.ndarray, float | None]] = {}  # one per shared time array
    for name, t_ns, values, unit, source in pieces:
        if not t_ns.size:
            continue
        if id(t_ns) not in bases:
            t = (t_ns - start_ns) * 1e-9
            bases[id(t_ns)] = (t, uniform_rate(t))
        t, fs = bases[id(t_ns)]
        values, si = to_si(values, unit)
        meta = {"time_source": source, "raw_unit": unit}
        signals.append(Signal(name, values, si, fs=fs, t0=float(t[0]), meta=meta) if fs
                       else Signal(name, values, si, time=t, meta=meta))
    for topic, groups, roles in batched:
        for name, (unit, items) in groups.items():
            kept = _in_window(items, start_ns, window)
            if kept:
                # the writer's roles (channel metadata groanlab.roles), if it stored them
                signals.append(_batch_signal(f"{topic}:{name}", unit, kept, start_ns, what,
                                             roles.get(name)))
    names: set[str] = set()
    unique = []
    for sig in signals:
        if sig.name in names:
            report(f"{what}: two MCAP channels both give {sig.name!r}; kept the first")
            continue
        names.add(sig.name)
        unique.append(sig)
    sources = sorted({s.meta["time_source"] for s in unique})
    return Recording(unique, {"start_ns": start_ns if unique else None,
                              "time_source": sources[0] if len(sources) == 1 else
                              ("mixed: " + ", ".join(sources) if sources else None)})
