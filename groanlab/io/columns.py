"""From columns of samples on one time axis to Signals: time in seconds, order, window, checks.

Table-like formats (CSV, MAT) read a time vector and value vectors of the same length;
these functions turn them into :class:`~groanlab.recording.Signal` objects the same way
for every format, with the checks of :mod:`groanlab.io.quality`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from groanlab._util.units import conversion, is_si
from groanlab.errors import ChannelError, GroanlabError
from groanlab.io import quality
from groanlab.io.csv.layout import split_unit
from groanlab.recording import Signal, check_window

#: Longest time from the first sample groanlab accepts (s): about 30,000 years.
MAX_TIME_S = 1e12


@dataclass
class Built:
    """Signals built from columns, with the messages to warn about."""

    signals: list[Signal]
    recovered: list[str] = field(default_factory=list)  # RecoveryWarning
    problems: list[str] = field(default_factory=list)  # DataQualityWarning


def seconds_from_start(values: np.ndarray, scale: float | None, *, shift: bool = True,
                       overwrite: bool = False) -> tuple[np.ndarray, int | None, float]:
    """Seconds from the first sample, absolute start (epoch ns) and the shift applied.

    Parameters
    ----------
    values : ndarray
        Raw times (finite), float or integer.
    scale : float or None
        Seconds per unit (``None``: not stated; absolute times then pick their unit by
        size, relative ones are taken as seconds).
    shift : bool
        Shift relative times to start at 0 (``False`` keeps them as they are).
    overwrite : bool
        ``values`` is the caller's own float64 array, which may become the seconds:
        relative times are then scaled and shifted in place, with no copy.

    Returns
    -------
    t : ndarray
        float64 seconds.
    start_ns : int or None
        Absolute time of the earliest sample, for epoch times.
    offset : float
        Seconds subtracted from relative times (0 for absolute ones).
    """
    ns = quality.epoch_ns(values, scale)
    if ns is not None:
        start = int(ns.min())
        return (ns - start) * 1e-9, start, 0.0
    in_place = overwrite and values.dtype == np.float64 and values.flags.writeable
    t = values if in_place else values.astype(np.float64)  # one array, changed in place
    if scale and scale != 1.0:  # None or 0: seconds, as written
        t *= scale
    offset = float(t.min()) if shift and t.size else 0.0
    if offset:
        t -= offset
    return t, None, offset


def select(available: Mapping[str, Any], channels: Sequence[str] | None, *, where: str,
           aliases: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The entries of ``available`` named in ``channels`` (all when ``None``), in that order.

    A name is found as listed, as the file writes it (``aliases``: header -> name, e.g.
    ``"Pad accel X [m/s^2]"`` -> ``"Pad accel X"``), or with a trailing ``[unit]`` /
    ``(unit)`` of a known unit left off.

    Raises
    ------
    ChannelError
        For the first requested name that is not available, listing the ones that are.
    """
    if channels is None:
        return dict(available)
    found = {}
    for requested in channels:
        name = resolve_name(requested, available, aliases)
        if name is None:
            raise ChannelError(f"{where}: no channel {requested!r} "
                               f"(channels: {', '.join(available) or 'none'})")
        found[name] = available[name]
    return found


def resolve_name(requested: str, available: Mapping[str, Any],
                 aliases: Mapping[str, str] | None = None) -> str | None:
    """The name in ``available`` that ``requested`` means (see :func:`select`), or None."""
    if requested in available:
        return requested
    alias = (aliases or {}).get(requested)
    if alias in available:
        return alias
    bare, unit = split_unit(requested)
    return bare if bare in available and conversion(unit) is not None else None


def window_bounds(t: np.ndarray, t_from: float | None, t_to: float | None) -> tuple[int, int]:
    """Index range ``lo:hi`` of sorted ``t`` with ``t_from <= t <= t_to``."""
    check_window(t_from, t_to)
    lo = 0 if t_from is None else int(np.searchsorted(t, t_from, "left"))
    hi = t.size if t_to is None else int(np.searchsorted(t, t_to, "right"))
    return lo, max(lo, hi)


def build_signals(t: np.ndarray | None, columns: Mapping[str, tuple[np.ndarray, str, dict]],
                  *, where: str, fs: float | None = None, t0: float = 0.0,
                  t_from: float | None = None,
                  t_to: float | None = None, exact_fs: Any = None,
                  locate: Callable[[int], str] | None = None,
                  resolution: float | None = None, owned: bool = False) -> Built:
    """Signals from value columns on the time axis ``t`` (or the uniform rate ``fs``).

    Parameters
    ----------
    t : ndarray or None
        Sample times in seconds, in file order; ``None`` with ``fs``.
    columns : mapping
        Channel name -> (values, unit as recorded, signal meta).
    where : str
        The file, named in messages.
    fs : float, optional
        Uniform sample rate (Hz) when there is no time vector.
    t0 : float
        Time of the first sample (s) on the uniform base of ``fs``.
    t_from, t_to : float, optional
        Time window (s).
    exact_fs : float, optional
        A rate stated by the file's writer: used instead of the rate estimated from
        ``t`` when the two agree to 1e-9.
    locate : callable, optional
        Sample index -> its place in the file, for the error on unsortable times.
    resolution : float, optional
        Smallest digit (s) the times were printed with: times within it of a uniform
        grid are that grid (:func:`printed_uniform_rate`).
    owned : bool
        ``t`` and the value arrays are the reader's own (nobody else holds them): the
        Signals keep them read-only without a copy (:func:`hand_over`), and a window
        keeps a copy of what it holds, so that the rest can be freed.
    """
    built = Built([])
    cols = {name: (np.asarray(v, dtype=np.float64), unit, meta)
            for name, (v, unit, meta) in columns.items()}
    if t is None:
        if fs is None:
            raise GroanlabError(f"{where}: no time vector and no sample rate")
        n = min((v.size for v, _, _ in cols.values()), default=0)
        t = t0 + np.arange(n) / fs
    else:
        span = float(np.max(np.abs(t))) if t.size else 0.0
        if not np.isfinite(span) or span > MAX_TIME_S:
            raise GroanlabError(f"{where}: time values out of range ({span:.3g} s from the "
                                f"start; at most {MAX_TIME_S:.0e} s)")
        order, note = quality.order_time(t, where=where, locate=locate)
        if order is not None:
            t = t[order]
            cols = {k: (v[order], u, m) for k, (v, u, m) in cols.items()}
            built.recovered.append(note)
            owned = True  # sorted copies of this function's own
    lo, hi = window_bounds(t, t_from, t_to)
    whole = lo == 0 and hi == t.size
    t = t[lo:hi]
    built.problems += quality.time_problems(t, where=where)
    rate = fs if fs is not None else quality.uniform_rate(t)
    if rate is None:
        rate = printed_uniform_rate(t, resolution)
    if rate is not None and isinstance(exact_fs, int | float) and \
            abs(exact_fs - rate) <= 1e-9 * exact_fs:
        rate = float(exact_fs)
    t0 = float(t[0]) if t.size else 0.0
    # the time base the Signals share: one read-only array (each would copy a writable one)
    base = ({"fs": rate, "t0": t0} if rate is not None
            else {"time": _kept(t, whole=whole) if owned else _frozen_copy(t)})
    _append_signals(built, {k: (_kept(v[lo:hi], whole=whole) if owned else v[lo:hi], u, m)
                            for k, (v, u, m) in cols.items()}, base, t=t, where=where)
    return built


def hand_over(values: np.ndarray) -> np.ndarray:
    """``values``, made read-only with every array it views, returned as it is.

    A reader hands over an array nobody else holds: a
    :class:`~groanlab.recording.Signal` keeps a read-only array without copying it (it
    copies one that could still be written to).
    """
    base: Any = values
    while isinstance(base, np.ndarray):
        base.flags.writeable = False
        base = base.base
    return values


def _kept(window: np.ndarray, *, whole: bool) -> np.ndarray:
    """What a Signal keeps of a reader's own array: the array itself when the window is
    all of it, else a copy of the window (the rest of the array can then be freed)."""
    return hand_over(window if whole else window.copy())


def _frozen_copy(values: np.ndarray) -> np.ndarray:
    """A read-only copy of ``values`` (of an array the reader does not own)."""
    return hand_over(values.copy())


def _append_signals(built: Built, cols: Mapping[str, tuple[np.ndarray, str, dict]],
                    base: Mapping[str, Any], *, t: np.ndarray | None, where: str) -> None:
    """Convert each column to SI, check its values and append it to ``built``."""
    for name, (values, unit, meta) in cols.items():
        known = conversion(unit)
        values = values if known is None else known.apply(values)
        si = unit if known is None else known.unit
        if unit and known is None:
            built.problems.append(f"{where}: channel {name!r}: unit {unit!r} is not one "
                                  "groanlab can convert to SI; kept as written")
        built.problems += quality.value_problems(name, values, t, where=where)
        meta = {**meta, "unit_original": unit, "unit_si": is_si(si)}
        built.signals.append(Signal(name, values, si, meta=meta, **base))


def uniform_window(n: int, fs: float, t0: float, t_from: float | None,
                   t_to: float | None) -> tuple[int, int]:
    """Index range ``lo:hi`` of the samples ``t0 + i / fs`` (i < n) within the window."""
    check_window(t_from, t_to)
    slack = 1e-9  # sample intervals: a bound on a sample is inside the window
    lo = 0 if t_from is None else int(np.ceil((t_from - t0) * fs - slack))
    hi = n if t_to is None else int(np.floor((t_to - t0) * fs + slack)) + 1
    lo, hi = min(max(lo, 0), n), min(max(hi, 0), n)
    return lo, max(lo, hi)


def build_uniform(columns: Mapping[str, tuple[np.ndarray, str, dict]], *, where: str,
                  fs: float, t0: float = 0.0, t_from: float | None = None,
                  t_to: float | None = None) -> Built:
    """Signals sampled at the rate ``fs`` stated by the file, first sample at ``t0``.

    The uniform counterpart of :func:`build_signals` for formats that store a sample
    interval instead of times (TDMS ``wf_increment``, UFF 58, WAV, HDF5 ``rate_hz``):
    no time vector is built, the window is cut by index.

    Parameters
    ----------
    columns : mapping
        Channel name -> (values, unit as recorded, signal meta), all of one length.
    where : str
        The file, named in messages.
    fs : float
        Sample rate (Hz), > 0.
    t0 : float
        Time of the first sample (s from the recording start).
    t_from, t_to : float, optional
        Time window (s).
    """
    if not (np.isfinite(fs) and fs > 0):
        raise GroanlabError(f"{where}: sample rate {fs:g} Hz must be finite and > 0")
    if not np.isfinite(t0) or abs(t0) > MAX_TIME_S:
        raise GroanlabError(f"{where}: first sample at {t0:g} s is out of range")
    cols = {name: (np.asarray(v, dtype=np.float64), unit, meta)
            for name, (v, unit, meta) in columns.items()}
    n = min((v.size for v, _, _ in cols.values()), default=0)
    if n / fs > MAX_TIME_S:
        raise GroanlabError(f"{where}: {n} samples at {fs:g} Hz last {n / fs:.3g} s "
                            f"(at most {MAX_TIME_S:.0e} s)")
    lo, hi = uniform_window(n, fs, t0, t_from, t_to)
    built = Built([])
    _append_signals(built, {k: (v[lo:hi], u, m) for k, (v, u, m) in cols.items()},
                    {"fs": float(fs), "t0": t0 + lo / fs}, t=None, where=where)
    return built


def printed_uniform_rate(t: np.ndarray, resolution: float | None) -> float | None:
    """Rate (Hz) of a uniform time base printed with limited precision, or ``None``.

    Times printed to a digit ``resolution`` (e.g. ms with 5 decimals: 1e-8 s) lie
    within half that digit of the true grid; the grid through the first and last
    sample is then within one digit of every sample. The rate comes from the whole
    span, rounded to the roundest number of Hz within the span's uncertainty (two
    digits over the span): 25600, not 25599.5, for 50 samples printed to 0.1 us.

    Parameters
    ----------
    t : ndarray
        Sample times (s), sorted.
    resolution : float or None
        The printed digit (s); ``None``: unknown, no decision.
    """
    if resolution is None or not resolution > 0 or t.size < 3:
        return None
    span = float(t[-1] - t[0])
    step = span / (t.size - 1)
    if not step > 4 * resolution:
        return None  # printed too coarsely to tell a grid from jitter
    eps = 8 * np.finfo(np.float64).eps * max(abs(float(t[0])), abs(float(t[-1])))
    worst = 0.0
    for lo in range(0, t.size, 1 << 20):  # in blocks: no index array the size of t
        k = np.arange(lo, min(t.size, lo + (1 << 20)))
        worst = max(worst, float(np.max(np.abs(t[k] - (t[0] + k * step)))))
    if worst > resolution + eps:
        return None
    rate = 1.0 / step
    tolerance = rate * 2 * resolution / span
    if rate >= 1:
        for k in range(int(np.floor(np.log10(rate))), -1, -1):  # the roundest rate first
            candidate = round(rate / 10**k) * 10**k
            if abs(rate - candidate) <= tolerance:
                return float(candidate)
    return rate
