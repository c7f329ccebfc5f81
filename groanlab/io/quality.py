"""Checks every reader applies to what it read: time bases and sample values.

Readers call these pure functions and turn each returned message into a warning and an
entry of ``rec.meta["warnings"]`` (see :func:`announce`), so that ``groanlab inspect
--json`` shows them. Nothing here changes data silently:

- **Time order** (:func:`order_time`): times that go backwards are sorted when the
  disorder is local (every backward step is shorter than :data:`SORTABLE_STEPS` median
  sample intervals, as when a logger writes rows from two buffers slightly out of
  order); a larger backward jump (a clock reset, two runs concatenated) is an error.
- **Duplicated timestamps and gaps** (:func:`time_problems`) are reported, never
  interpolated or dropped.
- **A uniform base** (:func:`uniform_rate`): the rule of
  :func:`groanlab.recording.uniform_rate`.
- **Values** (:func:`value_problems`): NaN and inf runs, a constant channel, a clipped
  channel (runs pinned at its extreme value; not checked for flags and counters with
  few distinct values, nor for an extreme of exactly zero, which is rest, e.g. the
  relative velocity during stick).

The time checks walk the sample intervals in blocks of :data:`BLOCK`, so that a long time
vector costs no temporary arrays of its own size.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np

from groanlab.errors import DataQualityWarning, GroanlabError
from groanlab.recording import uniform_spacing

#: A backward time step shorter than this many median sample intervals may be sorted.
SORTABLE_STEPS = 10
#: Intervals used for the median sample interval of a long recording.
MEDIAN_SAMPLE = 100_000
#: A sample interval longer than this many median intervals is reported as a gap.
GAP_FACTOR = 3.0
#: A channel pinned at its extreme for at least this share of samples, in runs of
#: at least :data:`CLIP_RUN` samples, is reported as clipped.
CLIP_SHARE = 0.005
CLIP_RUN = 3
#: Sample intervals per block of the time checks.
BLOCK = 1 << 18
#: Absolute times are told from relative ones by size: 1e8 s after the epoch is 1973.
EPOCH_THRESHOLD_S = 1e8
#: The latest absolute time int64 nanoseconds hold (2262-04-11), in s.
MAX_EPOCH_S = 9.2e9


def announce(messages: list[str], category: type[Warning] = DataQualityWarning,
             *, stacklevel: int = 3) -> list[str]:
    """Warn once per message (``category``) and return the messages for ``meta``."""
    for msg in messages:
        warnings.warn(msg, category, stacklevel=stacklevel)
    return list(messages)


def epoch_ns(values: np.ndarray, scale: float | None) -> np.ndarray | None:
    """Absolute times as int64 ns since the epoch, or ``None`` if ``values`` are relative.

    Parameters
    ----------
    values : ndarray
        Raw time column (float or integer).
    scale : float or None
        Seconds per unit from the header (``None``: no unit given; then integer
        magnitudes pick ns, us, ms or s epochs).
    """
    if values.size == 0:
        return None
    first, last = float(np.min(values)), float(np.max(values))
    if not (np.isfinite(first) and np.isfinite(last)):  # NaN or inf among them
        finite = values[np.isfinite(values)]
        if finite.size == 0:
            return None
        first, last = float(np.min(finite)), float(np.max(finite))
    if first <= 0:
        return None
    if scale is None:
        for unit_scale, threshold in ((1e-9, 1e17), (1e-6, 1e14), (1e-3, 1e11), (1.0, 0)):
            if first >= threshold:
                scale = unit_scale
                break
    if first * scale < EPOCH_THRESHOLD_S or last * scale > MAX_EPOCH_S:
        return None  # relative times, or beyond what int64 ns can hold (year 2262)
    if values.dtype.kind in "iu":
        per = round(scale * 1e9)
        return values.astype(np.int64) * np.int64(per)
    return np.round(values * (scale * 1e9)).astype(np.int64)


def typical_step(forward: np.ndarray) -> float:
    """Median of the positive sample intervals ``forward`` (s).

    Over at most :data:`MEDIAN_SAMPLE` evenly strided intervals: the median of a
    strided sample of a long recording is as good a reference step and costs a
    fraction of a full partition.
    """
    stride = max(1, forward.size // MEDIAN_SAMPLE)
    return float(np.median(forward[::stride]))


def intervals(t: np.ndarray):
    """``(i0, dt)`` over the sample intervals of ``t``: ``dt = np.diff(t)[i0:i0 + BLOCK]``,
    block by block (no array of intervals the size of ``t``)."""
    for i0 in range(0, t.size - 1, BLOCK):
        yield i0, np.diff(t[i0:i0 + BLOCK + 1])


def _typical_forward_step(t: np.ndarray, n_forward: int) -> float:
    """:func:`typical_step` of the ``n_forward`` positive intervals of ``t``, drawn block
    by block: the same strided sample."""
    stride = max(1, n_forward // MEDIAN_SAMPLE)
    picked, seen = [], 0
    for _, dt in intervals(t):
        forward = dt[dt > 0]
        picked.append(forward[(-seen) % stride::stride].copy())  # not a view of the block
        seen += forward.size
    return float(np.median(np.concatenate(picked)))


def uniform_rate(t: np.ndarray) -> float | None:
    """:func:`groanlab.recording.uniform_rate` (the rate of a uniform ``t``, Hz, or
    ``None``), its intervals checked block by block."""
    spacing = uniform_spacing(t)
    if spacing is None:
        return None
    mean, tol = spacing
    worst = max(float(np.max(np.abs(dt - mean))) for _, dt in intervals(t))
    return 1.0 / mean if worst <= tol else None


def order_time(t: np.ndarray, *, where: str, locate: Callable[[int], str] | None = None
               ) -> tuple[np.ndarray | None, str | None]:
    """The permutation that sorts ``t`` (``None`` if already in order) and a message.

    Parameters
    ----------
    t : ndarray
        Sample times (s) in file order.
    where : str
        The file, named in the messages.
    locate : callable, optional
        Sample index -> where it is in the file (e.g. ``"line 12"``) for the error.

    Raises
    ------
    GroanlabError
        When time jumps back by more than :data:`SORTABLE_STEPS` sample intervals.
    """
    if not any(np.any(dt < 0) for _, dt in intervals(t)):
        return None, None
    dt = np.diff(t)  # times out of order: the rare case, checked whole
    back = np.flatnonzero(dt < 0)
    forward = dt[dt > 0]
    step = typical_step(forward) if forward.size else 0.0
    worst = int(back[np.argmin(dt[back])])
    jump = float(-dt[worst])
    if step == 0.0 or jump > SORTABLE_STEPS * step:
        at = locate(worst + 1) if locate is not None else f"sample {worst + 1}"
        raise GroanlabError(
            f"{where}: time goes back by {jump:.6g} s at {at} "
            f"(t={t[worst]:.6g} s -> {t[worst + 1]:.6g} s); not sortable safely "
            f"(more than {SORTABLE_STEPS} sample intervals): split the recording")
    order = np.argsort(t, kind="stable")
    return order, (f"{where}: {back.size} sample(s) out of time order (largest step back "
                   f"{jump:.3g} s, {jump / step:.2g} sample intervals); sorted by time")


def time_problems(t: np.ndarray, *, where: str) -> list[str]:
    """Messages about duplicated timestamps and gaps in sorted times ``t`` (s)."""
    if t.size < 3:
        return []
    out = []
    n_dup, first_dup, n_forward = 0, -1, 0
    for i0, dt in intervals(t):
        dup = np.flatnonzero(dt == 0)
        if dup.size and first_dup < 0:
            first_dup = i0 + int(dup[0])
        n_dup += dup.size
        n_forward += int(np.count_nonzero(dt > 0))
    if n_dup:
        out.append(f"{where}: {n_dup} duplicated timestamp(s), first at t={t[first_dup]:.6g} s "
                   "(kept as recorded)")
    if n_forward:
        step = _typical_forward_step(t, n_forward)
        n_gaps, longest, widest = 0, -1, 0.0
        for i0, dt in intervals(t):
            gaps = np.flatnonzero(dt > GAP_FACTOR * step)
            n_gaps += gaps.size
            if gaps.size and float(dt[gaps].max()) > widest:
                longest, widest = i0 + int(gaps[np.argmax(dt[gaps])]), float(dt[gaps].max())
        if n_gaps:
            out.append(f"{where}: {n_gaps} gap(s) in time, longest {widest:.6g} s "
                       f"after t={t[longest]:.6g} s ({widest / step:.3g} sample "
                       "intervals; not interpolated)")
    return out


def _runs(mask: np.ndarray) -> tuple[int, int, int]:
    """Number of True samples, longest run of True and the index where it starts."""
    if not mask.any():
        return 0, 0, 0
    padded = np.concatenate(([False], mask, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    starts, ends = edges[::2], edges[1::2]
    k = int(np.argmax(ends - starts))
    return int(mask.sum()), int(ends[k] - starts[k]), int(starts[k])


def value_problems(name: str, values: np.ndarray, t: np.ndarray | None = None,
                   *, where: str) -> list[str]:
    """Messages about NaN/inf runs, a constant or a clipped channel.

    Parameters
    ----------
    name : str
        Channel name, quoted in the messages.
    values : ndarray
        Samples.
    t : ndarray, optional
        Sample times (s), to say where the longest bad run starts.
    where : str
        The file, named in every message.
    """
    out = []
    label = f"{where}: channel {name!r}"
    lo, hi = (float(values.min()), float(values.max())) if values.size else (0.0, 0.0)
    # min and max propagate NaN and keep inf: both finite means every value is
    clean = bool(np.isfinite(lo) and np.isfinite(hi))
    if not clean:
        finite_mask = np.isfinite(values)
        for what, mask in (("NaN", np.isnan(values)), ("inf", np.isinf(values))):
            count, longest, start = _runs(mask)
            if count:
                at = f" at t={t[start]:.6g} s" if t is not None and t.size > start else ""
                out.append(f"{label}: {count} {what} sample(s), longest run {longest}{at} "
                           "(kept as recorded)")
    finite = values if clean else values[finite_mask]
    if finite.size >= 2:
        if not clean:
            lo, hi = float(finite.min()), float(finite.max())
        if lo == hi:
            out.append(f"{label}: constant ({lo:g}) over {finite.size} samples")
        elif np.unique(finite[:4096]).size > 16:  # not a flag or a counter
            for extreme in (lo, hi):
                if extreme == 0.0:  # exactly zero is rest (a stick phase), not saturation
                    continue
                if np.count_nonzero(values == extreme) < max(CLIP_RUN, CLIP_SHARE * values.size):
                    continue
                count, longest, _ = _runs(values == extreme)
                if longest >= CLIP_RUN:
                    out.append(f"{label}: looks clipped: {count} samples pinned at "
                               f"{extreme:g} (runs up to {longest})")
    return out
