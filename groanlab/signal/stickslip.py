"""Stick phases of a friction contact from a pad and a disc channel.

In stick, pad and disc move together: their relative velocity vanishes, and with it the
relative acceleration, while both may still vibrate (a common motion cancels in the
difference). With Coulomb friction the relative acceleration in stick is exactly zero,
a sharper criterion than the velocity, so the detector works on the relative
acceleration ``a = pad - disc`` (velocities are differentiated first):

1. offsets and slow drift are removed by a running median over ``baseline_s`` (robust
   to the slip pulses; unlike a high-pass it leaves long stick phases at zero);
2. the noise floor ``sigma`` is measured from the signal itself, from second
   differences (which cancel the smooth motion);
3. hysteresis: a stick phase starts where ``|a|`` stays below ``enter_sigma * sigma``
   for ``enter_s`` and ends (breakaway) at the first sample above ``exit_sigma *
   sigma``; quiet runs in which a parabola fitted to ``a`` is not flat (a slip
   acceleration passing through or touching zero) are rejected, stick phases shorter
   than ``min_stick_s`` dropped and slips shorter than ``min_slip_s`` merged;
4. second pass: since ``a = 0`` in stick, the raw difference in the stick phases found
   *is* the offset and drift; it is subtracted (anchored every ``ANCHOR_PIECE_S``),
   which keeps long stick phases that a high-pass would wash out, the noise is
   re-measured inside the stick phases, and step 3 is repeated;
5. stick phases whose velocity level (the integral of ``a``) is not at the stick-side
   extreme of the velocity over the phase and its two slips are steady sliding, not
   stick, and are dropped (in stick-slip the sliding velocity keeps one sign);
6. the breakaway time is where ``|a|`` last was within one sigma of zero before the
   exit threshold; the relative velocity is the integral of ``a`` anchored to zero in
   every stick phase (a zero-velocity update).

Times are seconds from the recording start (``t0`` is the time of the first sample).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import replace

import numpy as np
from scipy import fft as sp_fft
from scipy.integrate import cumulative_trapezoid

from groanlab.errors import GroanlabError
from groanlab.signal import conditioning
from groanlab.signal.edges import (
    breakaways_ramp,
    crossing,
    foot_and_slope,
    place_edges,
    ramp_foot,
)
from groanlab.signal.intervals import (
    _run_index,
    clean_runs,
    mask_from_runs,
    robust_sigma,
    rolling_median,
    run_medians,
    run_sums,
    runs,
    white_noise_sigma,
)
from groanlab.signal.phases import StickPhases

#: Smallest noise sigma, as a share of the relative-acceleration RMS: in noise-free
#: (simulated) data the high-pass leaves residues of about this size in stick.
NOISE_FLOOR_SHARE = 0.01

#: Fewest samples stick detection works on.
MIN_SAMPLES = 64

#: Longest stretch of a stick phase that gets one offset anchor (s).
ANCHOR_PIECE_S = 0.02


def _flat_runs(a: np.ndarray, bounds: np.ndarray, limit: float) -> np.ndarray:
    """Whether each run of ``a`` is flat: a parabola fitted to it varies by at most
    ``limit`` across it (always for runs under 4 samples).

    A slip acceleration passing through zero (a ramp) or touching it (a parabola) leaves a
    brief quiet run that is not stick; noise around zero in stick fits a flat curve. The
    least-squares parabola is ``b1 u + b2 (u² - m)`` in the discrete orthogonal basis
    of the centred sample index ``u`` (all runs at once, sums per run).
    """
    bounds = np.asarray(bounds, dtype=np.int64).reshape(-1, 2)
    index, label, lengths = _run_index(bounds)
    n = lengths.astype(np.float64)
    u = (index - bounds[label, 0]) - (n[label] - 1) / 2
    p2 = u * u - (n[label] * n[label] - 1) / 12.0
    y = a[index]
    with np.errstate(invalid="ignore", divide="ignore"):
        b1 = run_sums(y * u, lengths) / run_sums(u * u, lengths)
        b2 = run_sums(y * p2, lengths) / run_sums(p2 * p2, lengths)
        vertex = -b1 / (2 * b2)
    end = (n - 1) / 2
    ends = np.column_stack([b1 * -end + b2 * end * end, b1 * end + b2 * end * end])
    inside = (b2 != 0) & (np.abs(b1 / (2 * np.where(b2 != 0, b2, 1.0))) < end)
    at_vertex = np.where(inside, b1 * vertex + b2 * vertex * vertex, ends[:, 0])
    values = np.column_stack([ends, at_vertex])
    spread = values.max(axis=1) - values.min(axis=1)
    return (lengths < 4) | (spread <= limit)


def _quiet_runs(a: np.ndarray, sigma: float, *, enter_sigma: float, exit_sigma: float,
                enter_n: int) -> np.ndarray:
    """Hysteresis: runs with ``|a| <= exit`` that start with ``enter_n`` samples below enter."""
    mag = np.abs(a)
    bounds = runs(mag <= exit_sigma * sigma)
    calm = mag < enter_sigma * sigma
    calm_len = np.convolve(calm.astype(np.int64), np.ones(enter_n, dtype=np.int64),
                           mode="full")[enter_n - 1:]  # calm samples in [i, i + enter_n)
    entries = np.flatnonzero(calm_len == enter_n)
    if not len(bounds) or not entries.size:
        return np.empty((0, 2), dtype=np.int64)
    k = np.searchsorted(entries, bounds[:, 0])  # first calm entry at or after each start
    first = entries[np.minimum(k, entries.size - 1)]
    ok = (k < entries.size) & (first < bounds[:, 1] - enter_n + 1)
    return np.column_stack([first[ok], bounds[ok, 1]]).astype(np.int64).reshape(-1, 2)


def _breakaway_onset(mag: np.ndarray, start: int, stop: int, sigma: float) -> int:
    """Sample where ``|a|`` left the noise before crossing the exit threshold at ``stop``.

    The onset is the sample after the last one (in the stick run ``[start, stop)``) whose
    ``|a|`` is below one noise sigma: exact for an acceleration that jumps at breakaway,
    and only ``sigma / slope`` late for one that grows smoothly from zero.
    """
    if stop >= mag.size:
        return stop
    calm = np.flatnonzero(mag[start:stop] < sigma)
    return start + int(calm[-1]) + 1 if calm.size else stop


def relative_motion(pad: np.ndarray, disc: np.ndarray | None, fs: float, *, kind: str,
                    baseline_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Relative acceleration of pad against disc, and the raw difference of the channels.

    Parameters
    ----------
    pad, disc : ndarray
        Pad and disc channels (``disc`` ``None``: a disc moving at constant speed).
    fs : float
        Sample rate (Hz).
    kind : {"accel", "vel"}
        Whether the channels are accelerations (m/s²) or velocities (m/s).
    baseline_s : float
        Length (s) of the running median that removes offsets and drift. Unlike a
        high-pass it leaves stick phases at exactly zero between slip pulses, however
        long the stick phases are.

    Returns
    -------
    rel_acc : ndarray
        m/s², offset and drift removed.
    raw : ndarray
        ``pad - disc`` as recorded (m/s²; velocities are differentiated).
    """
    pad = np.asarray(pad, dtype=np.float64)
    raw = pad if disc is None else pad - np.asarray(disc, dtype=np.float64)
    if kind == "vel":
        raw = np.gradient(raw, 1.0 / fs)
    elif kind != "accel":
        raise GroanlabError(f"stick detection: kind must be 'accel' or 'vel', got {kind!r}")
    return raw - rolling_median(raw, max(3, round(baseline_s * fs))), raw


def _pieces(bounds: np.ndarray, piece: int) -> np.ndarray:
    """Runs longer than ``piece`` cut into pieces of ``piece`` samples, the last one
    between half a piece and one and a half long; shorter runs whole."""
    length = bounds[:, 1] - bounds[:, 0]
    count = np.where(length > piece, -(-(length - piece // 2) // piece), 1)
    run = np.repeat(np.arange(len(bounds)), count)
    first = np.cumsum(count) - count
    starts = bounds[run, 0] + piece * (np.arange(run.size) - first[run])
    stops = np.append(starts[1:], 0)
    last = first + count - 1
    stops[last] = bounds[:, 1]
    return np.column_stack([starts, stops])


def anchor_levels(x: np.ndarray, bounds: np.ndarray, *, piece: int | None = None) -> np.ndarray:
    """``x`` minus its level in the stick runs: zero-velocity and zero-acceleration update.

    In stick the relative velocity and acceleration are zero, so whatever a channel
    shows there is offset and drift. The baseline is the median of ``x`` in each run
    (in each ``piece`` samples of a longer run, so that drift inside a long stick phase
    is followed too), interpolated linearly in time between them and held beyond the
    first and last.
    """
    if not len(bounds):
        return x - np.median(x)
    if piece:
        bounds = _pieces(np.asarray(bounds, dtype=np.int64), piece)
    centres = bounds.mean(axis=1)
    levels = run_medians(x, bounds)
    return x - np.interp(np.arange(x.size), centres, levels)


def _run_extremes(x: np.ndarray, bounds: np.ndarray, ufunc: np.ufunc) -> np.ndarray:
    """``ufunc.reduce`` (``np.minimum`` or ``np.maximum``) of ``x`` over each non-empty
    ``[start, stop)`` of ``bounds`` (they may overlap)."""
    index, _, lengths = _run_index(bounds)
    return ufunc.reduceat(x[index], np.cumsum(lengths) - lengths)


def _reject_level_outliers(bounds: np.ndarray, rel_vel: np.ndarray,
                           tolerance: float) -> np.ndarray:
    """Drop quiet runs that are not at the stick level of their own cycle (steady sliding).

    In stick-slip the sliding velocity keeps one sign, so the stick level is an extreme
    of the relative velocity: every slip leaves it and comes back to the same side. Each
    run is compared with the velocity over its window (from the end of the run before to
    the start of the run after: the run and its two slips, so the wander of the
    integrated noise over the record does not count); the side of the extreme is the
    one most of the stuck time is at, each run's time capped at the median run's (the
    long quiet sliding between bursts of groan does not outvote the stick phases). A
    run whose level lies more than ``tolerance`` times its window's velocity range from
    that extreme is dropped: a plateau of sliding inside a slip (a multi-body cycle) or
    the quiet sliding between bursts.
    """
    if len(bounds) < 3:
        return bounds
    n = rel_vel.size
    levels = run_medians(rel_vel, bounds)
    lo_edge = np.concatenate(([0], bounds[:-1, 1]))
    hi_edge = np.concatenate((bounds[1:, 0], [n]))
    windows = np.column_stack([lo_edge, hi_edge])
    low = _run_extremes(rel_vel, windows, np.minimum)
    high = _run_extremes(rel_vel, windows, np.maximum)
    span = np.maximum(high - low, np.finfo(float).tiny)
    durations = (bounds[:, 1] - bounds[:, 0]).astype(np.float64)
    votes = np.minimum(durations, np.median(durations))  # a few long runs do not outvote
    at_low = (levels - low) <= (high - levels)
    side_low = np.sum(votes[at_low]) >= np.sum(votes[~at_low])
    distance = (levels - low) if side_low else (high - levels)
    # the measured velocity wanders inside a stick phase too (a causal anti-alias
    # filter's and a mounting resonance's tails, low-frequency noise integrated): the
    # run's level is its median, up to half its own wander from the run's extreme; a
    # long run (quiet sliding between bursts) is allowed no more than the median run
    wander = _run_extremes(rel_vel, bounds, np.maximum) - _run_extremes(rel_vel, bounds,
                                                                      np.minimum)
    wander = np.minimum(wander, np.median(wander))
    return bounds[distance - 0.5 * wander <= tolerance * span]


def _centred_runs(bounds: np.ndarray, rel_acc: np.ndarray, limit: float) -> np.ndarray:
    """Runs in which the median of ``rel_acc`` is within ``limit`` of zero: stick phases
    proper, not the brief quiet moment of a slip whose acceleration passes zero."""
    return bounds[np.abs(run_medians(rel_acc, bounds)) <= limit]


#: A gap between stick runs shorter than the shortest slip is merged only if ``|a|`` in it
#: stays below this many exit thresholds (a noise spike, not a short, strong slip).
SPIKE_SIGMAS = 3.0


def _merge_spikes(bounds: np.ndarray, rel_acc: np.ndarray, min_slip: int,
                  limit: float) -> np.ndarray:
    """Runs with the short, weak gaps between them merged (see :data:`SPIKE_SIGMAS`)."""
    if len(bounds) < 2:
        return bounds
    gaps = np.column_stack([bounds[:-1, 1], bounds[1:, 0]])
    _, _, lengths = _run_index(gaps)
    peaks = np.zeros(len(gaps))
    full = lengths > 0
    if np.any(full):
        index, _, _ = _run_index(gaps[full])
        peaks[full] = np.maximum.reduceat(np.abs(rel_acc[index]),
                                          (np.cumsum(lengths[full]) - lengths[full]))
    joined = (gaps[:, 1] - gaps[:, 0] < min_slip) & ((lengths == 0) | (peaks < limit))
    first = np.flatnonzero(np.concatenate(([True], ~joined)))  # runs that open a group
    last = np.append(first[1:] - 1, len(bounds) - 1)
    return np.column_stack([bounds[first, 0], bounds[last, 1]]).astype(np.int64)


#: Noise sigmas over the edge's slope by which each foot of :func:`_edge_feet` is
#: uncertain and which the flat stretch between them must exceed.
FOOT_SIGMAS = 3.0


def _edge_feet(mag: np.ndarray, start: int, stop: int, sigma: float
               ) -> tuple[float, float, float] | None:
    """Feet (fractional samples) of the lobes of ``|a|`` on either side of the quiet run
    ``[start, stop)``: where the lobe before falls to zero and where the lobe after rises
    from it, each the line through its 10 % and 50 % crossings extrapolated to zero
    (:func:`~groanlab.signal.edges.foot_and_slope`), and how uncertain the two make the
    stretch between them (samples: :data:`FOOT_SIGMAS` sigmas over each slope); ``None``
    at the record's ends."""
    n = mag.size
    if start <= 0 or stop >= n:
        return None
    look = stop - start
    before = _nearest_peak(mag, start, max(0, start - look), sigma)
    after = _nearest_peak(mag, stop, min(n - 1, stop + look), sigma)
    fall = foot_and_slope(mag[::-1], n - stop, n - 1 - before, float(mag[before]))
    rise = foot_and_slope(mag, start, after, float(mag[after]))
    if fall is None or rise is None:
        return None
    return n - 1 - fall[0], rise[0], FOOT_SIGMAS * sigma * (1 / fall[1] + 1 / rise[1])


def _flat_between_feet(a: np.ndarray, bounds: np.ndarray, sigma: float, limit: float,
                       shortest: int) -> np.ndarray:
    """Whether each run holds a flat stretch between the feet of the lobes around it
    (:func:`_edge_feet`), at least ``shortest`` samples longer than the feet's noise.

    A short stick phase next to a slow edge (the decay of a weak stick onset, the ramp
    of a Stribeck breakaway) is a quiet run whose ends are those edges, so a parabola
    over the whole run is not flat; between the edges' feet it is. A slip's acceleration
    passing through zero has both feet at its zero crossing: nothing lies between them
    but the noise of the feet.
    """
    mag = np.abs(a)
    cores, noise = [], []
    for start, stop in np.asarray(bounds, dtype=np.int64).reshape(-1, 2).tolist():
        feet = _edge_feet(mag, start, stop, sigma)
        lo, hi, spread = ((int(np.ceil(feet[0])), int(np.floor(feet[1])) + 1, feet[2])
                          if feet else (0, 0, 0.0))
        cores.append((max(lo, start), min(hi, stop)))
        noise.append(spread)
    cores = np.asarray(cores, dtype=np.int64).reshape(-1, 2)
    long_enough = cores[:, 1] - cores[:, 0] >= max(shortest, 4) + np.asarray(noise)
    flat = np.zeros(len(cores), dtype=bool)
    if np.any(long_enough):
        flat[long_enough] = _flat_runs(a, cores[long_enough], limit)
    return flat


def _candidates(rel_acc: np.ndarray, sigma: float, *, enter_sigma: float, exit_sigma: float,
                enter_n: int, min_stick: int, min_slip: int) -> np.ndarray:
    """Quiet runs (hysteresis) that are not a slip passing through zero, cleaned."""
    bounds = _quiet_runs(rel_acc, sigma, enter_sigma=enter_sigma, exit_sigma=exit_sigma,
                         enter_n=enter_n)
    limit = exit_sigma * sigma
    flat = _flat_runs(rel_acc, bounds, limit)
    if not np.all(flat):
        flat[~flat] = _flat_between_feet(rel_acc, bounds[~flat], sigma, limit, min_stick)
    flat = bounds[flat]
    merged = _merge_spikes(flat, rel_acc, min_slip, SPIKE_SIGMAS * exit_sigma * sigma)
    # a stick phase cut by the window's edge is shorter than the others: it counts too
    length = merged[:, 1] - merged[:, 0]
    at_edge = (merged[:, 0] == 0) | (merged[:, 1] == rel_acc.size)
    keep = (length >= min_stick) | (at_edge & (length >= MIN_RUN_SAMPLES["min_stick"]))
    return merged[keep]


def _check_pair(pad: np.ndarray, disc: np.ndarray | None, fs: float) -> None:
    if not np.isfinite(fs) or fs <= 0:
        raise GroanlabError(f"stick detection: sample rate must be > 0, got {fs}")
    for name, x in (("pad", pad), ("disc", disc)):
        if x is None:
            continue
        if x.ndim != 1:
            raise GroanlabError(f"stick detection: {name} channel must be 1-D, got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise GroanlabError(f"stick detection: {name} channel has NaN or infinite samples")
    if pad.size < MIN_SAMPLES:
        raise GroanlabError(f"stick detection: {pad.size} samples are too few (need "
                            f"{MIN_SAMPLES})")
    if disc is not None and disc.shape != pad.shape:
        raise GroanlabError(f"stick detection: pad has {pad.size} samples, disc {disc.size}")


#: Shortest stick phase, slip and calm entry as shares of the estimated cycle period.
CYCLE_SHARES = {"min_stick": 0.04, "min_slip": 0.03, "enter_n": 0.02}

#: Fewest samples of a stick phase or slip, and of the calm entry into stick.
MIN_RUN_SAMPLES = {"min_stick": 3, "min_slip": 3, "enter_n": 2}

#: Longest default calm entry (s): in a long stick phase a longer one would wait for a
#: stretch without a single noise sample above the enter threshold.
LONGEST_DEFAULT_S = {"enter_n": 5e-4}

#: Fewest cycles a record holds for the cycle period to be estimated.
MIN_CYCLES_FOR_PERIOD = 3


def cycle_period(bounds: np.ndarray, n: int, fs: float) -> float | None:
    """Cycle period (s) of stick runs: the first peak of the autocorrelation of the stick
    mask after it turns negative (a stick phase split by a noise spike hardly changes the
    mask); ``None`` with fewer than :data:`MIN_CYCLES_FOR_PERIOD` runs or without a peak
    of at least 0.3."""
    if len(bounds) < MIN_CYCLES_FOR_PERIOD:
        return None
    m = mask_from_runs(bounds, n).astype(np.float64)
    m -= m.mean()
    lags = n // MIN_CYCLES_FOR_PERIOD
    size = sp_fft.next_fast_len(n + lags, real=True)  # no wrap-around below ``lags``
    spec = sp_fft.rfft(m, size)
    ac = sp_fft.irfft(spec.real**2 + spec.imag**2, size)[:lags]
    if ac.size < 8 or ac[0] <= 0:
        return None
    ac /= ac[0]
    negative = np.flatnonzero(ac < 0)
    if not negative.size:
        return None
    lo = int(negative[0])
    tail = ac[lo:]
    peaks = np.flatnonzero((tail[1:-1] >= tail[:-2]) & (tail[1:-1] > tail[2:])
                           & (tail[1:-1] >= 0.3)) + 1
    if not peaks.size:
        return None
    k = lo + int(peaks[0])
    lo_v, mid, hi_v = ac[k - 1], ac[k], ac[k + 1]
    curvature = lo_v - 2 * mid + hi_v
    delta = 0.5 * (lo_v - hi_v) / curvature if curvature < 0 else 0.0
    return (k + delta) / fs


def breakaway_interval(bounds: np.ndarray, fs: float) -> float | None:
    """Median interval (s) between the ends of successive stick runs (breakaways); ``None``
    with fewer than :data:`MIN_CYCLES_FOR_PERIOD` runs.

    In a multi-slip cycle (several slips of different length per period of the pattern,
    Seemann-Hetzler's two-mass system) it is shorter than :func:`cycle_period`, and the
    shortest stick phase that counts has to follow it, not the pattern.
    """
    if len(bounds) < MIN_CYCLES_FOR_PERIOD:
        return None
    gaps = np.diff(np.asarray(bounds)[:, 1]) / fs
    gaps = gaps[gaps > 0]
    return float(np.median(gaps)) if gaps.size else None


def run_sizes(fs: float, period: float | None, *, min_stick_s: float | None,
              min_slip_s: float | None, enter_s: float | None) -> dict[str, int]:
    """Minimum run lengths (samples): as given, else shares of the cycle period
    (:data:`CYCLE_SHARES`), never below :data:`MIN_RUN_SAMPLES`."""
    given = {"min_stick": min_stick_s, "min_slip": min_slip_s, "enter_n": enter_s}
    sizes = {}
    for key, seconds in given.items():
        if seconds is None:
            seconds = CYCLE_SHARES[key] * period if period else 0.0
            seconds = min(seconds, LONGEST_DEFAULT_S.get(key, seconds))
        sizes[key] = max(MIN_RUN_SAMPLES[key], round(seconds * fs))
    return sizes


def _half_way(mag: np.ndarray, lo: int, hi: int, level: float, *, falling: bool) -> int | None:
    """First sample in ``[lo, hi)`` below (``falling``) or last below before rising above
    ``level``; ``None`` if there is none."""
    seg = mag[lo:hi] < level
    if falling:
        idx = np.flatnonzero(seg)
        return lo + int(idx[0]) if idx.size else None
    idx = np.flatnonzero(~seg)
    if not idx.size or not seg[: idx[0]].any():
        return None
    return lo + int(idx[0])


def _nearest_peak(mag: np.ndarray, edge: int, limit: int, sigma: float) -> int:
    """The peak of ``|a|`` next to a stick edge: from ``edge`` towards ``limit`` while
    ``|a|`` keeps rising (within one ``sigma`` of noise), the largest sample on the way.

    A slip shorter than the search window holds more than one lobe; the first one is the
    jump at the edge, a later one would put the half-way crossing in the middle of the
    slip (where its acceleration passes zero).
    """
    step = 1 if limit >= edge else -1
    i = edge
    while i != limit and mag[i + step] >= mag[i] - sigma:
        i += step
    lo, hi = min(edge, i), max(edge, i)
    return lo + int(np.argmax(mag[lo:hi + 1]))


#: A quiet run entered without a stick onset's jump and longer than this many cycle
#: periods is sliding gone quiet, not stick (see :func:`_without_quiet_sliding`).
QUIET_SLIDING_PERIODS = 2.0


def _without_quiet_sliding(bounds: np.ndarray, mag: np.ndarray, sigma: float,
                           exit_level: float, rise: int, period: int | None) -> np.ndarray:
    """``bounds`` without the quiet sliding between bursts of groan.

    A stick phase begins with a stick onset, where the slip's deceleration stops at
    once: ``|a|`` jumps to zero from at least twice ``exit_level`` (the largest ``|a|``
    within ``rise`` samples before the run). Between bursts the pad slides on, and the
    vibration decays into a quiet run without such a jump, however long. A run entered
    that way and longer than :data:`QUIET_SLIDING_PERIODS` cycle periods (``period``
    samples; a stick phase is shorter than its cycle) is dropped; a run at the start of
    the record, whose entry is not seen, is kept.
    """
    if period is None or not len(bounds):
        return bounds
    keep = np.ones(len(bounds), dtype=bool)
    long_runs = np.flatnonzero((bounds[:, 1] - bounds[:, 0] > QUIET_SLIDING_PERIODS * period)
                               & (bounds[:, 0] > 0))
    for k in long_runs:
        a = int(bounds[k, 0])
        peak = _nearest_peak(mag, a, max(0, a - rise), sigma)
        keep[k] = mag[peak] >= 2 * exit_level
    return bounds[keep]


def refine_edges(mag: np.ndarray, bounds: np.ndarray, sigma: float, exit_level: float,
                 rise: int, *, ramp: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                    np.ndarray]:
    """Stick starts and breakaways at half the jump of ``|a|``: in samples (for the mask)
    and in fractional samples (the crossing interpolated, for the times).

    A zero-phase filter spreads a jump of the acceleration (Coulomb friction at stick
    onset and at breakaway) symmetrically about it, so the half-way crossing stays on
    the jump. The jump's height is the largest ``|a|`` within ``rise`` samples outside
    the stick phase; edges whose jump is below twice ``exit_level`` (a smooth onset)
    keep the threshold start and end the stick phase where ``|a|`` last was within
    one ``sigma``. ``ramp`` (:func:`~groanlab.signal.edges.breakaways_ramp`): the
    breakaways ramp up rather than jump (a friction law continuous at zero slip speed,
    Stribeck's ``mu(0+) = mu_H``, lets the acceleration grow from zero, and half its
    peak comes half the rise late), and each is the foot of its ramp (:func:`~groanlab.
    signal.edges.ramp_foot`). The law is the contact's, so one rule holds for all
    breakaways of the record: mixing the two would scatter the breakaway intervals by
    the difference.
    """
    n = mag.size
    heads = []
    for a, _ in bounds:
        a = int(a)
        start, t_start = a, float(a)
        if a > 0:
            peak = _nearest_peak(mag, a, max(0, a - rise), sigma)
            jump = float(mag[peak])
            if jump >= 2 * exit_level:
                found = _half_way(mag, peak, a + 1, 0.5 * jump, falling=True)
                if found is not None:
                    start, t_start = found, crossing(mag, found, 0.5 * jump)
        heads.append((start, t_start))
    peaks = [_nearest_peak(mag, int(b), min(n - 1, int(b) + rise), sigma) if b < n else -1
             for _, b in bounds]
    starts, ends, t_starts, t_ends = [], [], [], []
    for (a, b), (start, t_start), peak in zip(bounds, heads, peaks, strict=True):
        a, b = int(a), int(b)
        end = _breakaway_onset(mag, a, b, sigma)
        t_end = float(end)
        if b < n:
            jump = float(mag[peak])
            foot = ramp_foot(mag, start, peak, jump) if ramp else None
            if jump >= 2 * exit_level and foot is not None:
                end, t_end = max(start + 1, int(np.ceil(foot))), foot
            elif jump >= 2 * exit_level and not ramp:
                below = np.flatnonzero(mag[start:peak] < 0.5 * jump)
                if below.size:
                    end = start + int(below[-1]) + 1
                    t_end = crossing(mag, end, 0.5 * jump)
        if starts and start < ends[-1]:  # never back into the phase before
            start, t_start = ends[-1], max(t_start, t_ends[-1])
        if end > start:
            starts.append(start)
            ends.append(end)
            t_starts.append(t_start)
            t_ends.append(max(t_end, t_start))
    as_int = np.asarray
    return (as_int(starts, dtype=np.int64), as_int(ends, dtype=np.int64),
            np.asarray(t_starts, dtype=np.float64), np.asarray(t_ends, dtype=np.float64))


def _decided_edges(mag: np.ndarray, placing: np.ndarray, bounds: np.ndarray, sigma: float,
                   threshold: float, *, rise: int, reach: int, jump_level: float
                   ) -> tuple[bool, tuple[np.ndarray, ...]]:
    """Whether the breakaways ramp (:func:`~groanlab.signal.edges.breakaways_ramp`, on
    ``placing``, the less-smoothed ``|a|``, else on the detection's ``mag`` when the
    edges are lost in the former's noise) and the edges of :func:`refine_edges` by it."""
    edges = refine_edges(mag, bounds, sigma, threshold, rise, ramp=False)
    ramp = breakaways_ramp(placing, *edges[:2], reach=reach, rise=rise,
                           jump_level=jump_level)
    if ramp is None:
        ramp = breakaways_ramp(mag, *edges[:2], reach=reach, rise=rise,
                               jump_level=2 * threshold)
    if ramp:
        edges = refine_edges(mag, bounds, sigma, threshold, rise, ramp=True)
    return bool(ramp), edges


#: First looks at the stick runs: each fits the hum on the runs of the one before.
CONDITIONING_PASSES = 3


def _conditioning(raw: np.ndarray, fs: float, white: float, *, baseline: int,
                  enter_sigma: float, exit_sigma: float, wide: bool = False
                  ) -> tuple[conditioning.Conditioned, float | None, float]:
    """Hum, resonance and detection smoothing (:mod:`~groanlab.signal.conditioning`) and
    the cycle period (the shorter of :func:`cycle_period` and :func:`breakaway_interval`),
    from first looks at the stick runs (shortest runs in samples).

    The hum is estimated on the raw difference (a running median of a signal with hum
    beats with it); the first look takes out a first estimate of it (:func:`~groanlab.
    signal.conditioning.folded_hum`) and sets its bar at twice the noise; each further
    look fits the hum on the runs found before and takes it out (and the wander of the
    running median, anchored to zero in them), so the runs grow to the whole stick
    phases. ``wide``: the smoothing of :func:`~groanlab.signal.conditioning.
    smoothing_cutoff` for slips of a few samples.
    """
    x = raw - np.median(raw)
    sizes = run_sizes(fs, None, min_stick_s=None, min_slip_s=None, enter_s=None)
    cutoff = conditioning.smoothing_cutoff(fs, None, wide=wide)

    def detrended(y):
        return y - rolling_median(y, baseline)

    look = conditioning.lowpass(detrended(x - conditioning.folded_hum(x, fs)), fs, cutoff)
    floor = NOISE_FLOOR_SHARE * float(np.std(look))
    gain = conditioning.noise_gain(fs, cutoff)
    white = min(white, conditioning.quiet_noise_sigma(look, fs, cutoff) / gain)
    sigma = max(white * gain, floor)
    bar = 2.0 * sigma
    period = fastest = None
    for _ in range(CONDITIONING_PASSES):
        found = _candidates(look, bar, enter_sigma=enter_sigma, exit_sigma=exit_sigma,
                            **sizes)
        period = cycle_period(found, x.size, fs) or period
        interval = breakaway_interval(found, fs)
        fastest = min((p for p in (period, interval) if p), default=None)
        cond = conditioning.condition(x, fs, quiet=mask_from_runs(found, x.size),
                                      sigma=white, cycle_hz=1.0 / period if period else None,
                                      breakaway_hz=1.0 / fastest if fastest else None,
                                      wide=wide)
        look = detrended(cond.filter(x, fs))
        anchors = _centred_runs(found, look, bar)
        if len(anchors):  # the running median's wander, taken out where a = 0
            look = anchor_levels(look, anchors, piece=round(ANCHOR_PIECE_S * fs))
        bar = sigma
    return cond, fastest, white


#: Cutoff of the signal the decided edges are placed on, as a share of the sample rate.
PLACEMENT_SHARE = 0.3

#: How far the decision's smoothing moves an edge, in kernel sigmas (:func:`~groanlab.
#: signal.conditioning.kernel_width`).
EDGE_REACH_WIDTHS = 3.0


def placement_cutoff(fs: float, cond: conditioning.Conditioned) -> float:
    """Cutoff (Hz) of the less-smoothed signal the edges are placed on."""
    return max(cond.lowpass_hz, PLACEMENT_SHARE * fs)


def _placement_signal(recorded: np.ndarray, cond: conditioning.Conditioned, fs: float,
                      anchors: np.ndarray, piece: int, baseline: int) -> np.ndarray:
    """``recorded`` without the hum, smoothed at :func:`placement_cutoff`, its offset and
    drift taken out as for the decision (by the stick runs, else a running median)."""
    y = conditioning.lowpass(recorded - cond.hum, fs, placement_cutoff(fs, cond))
    if len(anchors):
        return anchor_levels(y, anchors, piece=piece)
    return y - rolling_median(y, baseline)


#: Detection settings :func:`stick_phases` takes when its caller gives none (set by
#: :func:`detected_with` around a call that reaches it through another function).
_GIVEN_SETTINGS: ContextVar[conditioning.Conditioned | None] = ContextVar(
    "stick_detection_settings", default=None)


@contextmanager
def detected_with(settings: conditioning.Conditioned | None) -> Iterator[None]:
    """Within the block, :func:`stick_phases` calls without ``settings`` use these (e.g.
    through :func:`groanlab.analysis.analyze`); ``None`` leaves them to choose."""
    token = _GIVEN_SETTINGS.set(settings)
    try:
        yield
    finally:
        _GIVEN_SETTINGS.reset(token)


def _given_conditioning(raw: np.ndarray, fs: float, white: float,
                        settings: conditioning.Conditioned, *, baseline: int,
                        enter_sigma: float, exit_sigma: float
                        ) -> tuple[conditioning.Conditioned, float | None, float]:
    """:func:`_conditioning`'s result with its smoothing and resonance taken from
    ``settings`` (another record's), the record taken as hum-free; the cycle period and
    the white noise are this record's, from two looks at its stick runs."""
    x = raw - np.median(raw)
    cond = replace(settings, hum=np.zeros_like(x))
    look = cond.filter(x, fs)
    look = look - rolling_median(look, baseline)
    gain = cond.noise_gain
    white = min(white, conditioning.quiet_noise_sigma(look, fs, cond.lowpass_hz) / gain)
    sigma = max(white * gain, NOISE_FLOOR_SHARE * float(np.std(look)))
    sizes = run_sizes(fs, None, min_stick_s=None, min_slip_s=None, enter_s=None)
    fastest = None
    for bar in (2.0 * sigma, sigma):
        found = _candidates(look, bar, enter_sigma=enter_sigma, exit_sigma=exit_sigma,
                            **sizes)
        periods = (cycle_period(found, x.size, fs), breakaway_interval(found, fs))
        fastest = min((p for p in periods if p), default=fastest)
        anchors = _centred_runs(found, look, bar)
        if len(anchors):
            look = anchor_levels(look, anchors, piece=round(ANCHOR_PIECE_S * fs))
    return cond, fastest, white


def _check_looks(enter_sigma: float, exit_sigma: float, baseline_s: float) -> None:
    """Raise :class:`GroanlabError` unless 0 < enter_sigma <= exit_sigma and
    baseline_s > 0 (s)."""
    if not 0 < enter_sigma <= exit_sigma:
        raise GroanlabError(f"stick detection: need 0 < enter_sigma <= exit_sigma, got "
                            f"{enter_sigma} and {exit_sigma}")
    if not (np.isfinite(baseline_s) and baseline_s > 0):
        raise GroanlabError(f"stick detection: baseline_s must be > 0, got {baseline_s}")


def _chosen_conditioning(raw: np.ndarray, fs: float, white: float,
                         settings: conditioning.Conditioned | None, *, baseline: int,
                         enter_sigma: float, exit_sigma: float
                         ) -> tuple[conditioning.Conditioned, float | None, float]:
    """(conditioning, cycle period or None, white noise sigma) of the detection: from
    ``settings`` (else those of :func:`detected_with`) when given, else chosen on this
    record, with the wider look when the normal one finds no cycle (slips too short for
    its smoothing)."""
    looks = {"baseline": baseline, "enter_sigma": enter_sigma, "exit_sigma": exit_sigma}
    settings = settings if settings is not None else _GIVEN_SETTINGS.get()
    if settings is not None:
        return _given_conditioning(raw, fs, white, settings, **looks)
    chosen = _conditioning(raw, fs, white, **looks)
    if chosen[1] is None:
        wide_look = _conditioning(raw, fs, white, **looks, wide=True)
        if wide_look[1] is not None:
            return wide_look
    return chosen


def stick_phases(pad: np.ndarray, disc: np.ndarray | None, fs: float, *,
                 kind: str = "accel", t0: float = 0.0, baseline_s: float = 0.5,
                 enter_sigma: float = 3.0, exit_sigma: float = 5.0,
                 enter_s: float | None = None, min_stick_s: float | None = None,
                 min_slip_s: float | None = None,
                 level_tolerance: float = 0.25,
                 settings: conditioning.Conditioned | None = None) -> StickPhases:
    """Stick phases of the pad on the disc from their accelerations or velocities.

    Parameters
    ----------
    pad : ndarray
        Pad (caliper) acceleration in m/s² (``kind="accel"``) or velocity in m/s.
    disc : ndarray or None
        Disc channel of the same kind, tangential at the friction radius, same samples;
        ``None`` for a disc moving at constant speed (a belt).
    fs : float
        Sample rate (Hz).
    kind : {"accel", "vel"}
        What the channels are.
    t0 : float
        Time of the first sample (s from the recording start).
    baseline_s : float
        Length (s) of the running median that removes offsets and drift in the first
        pass; several stick-slip cycles long.
    enter_sigma, exit_sigma : float
        Hysteresis thresholds in noise sigmas: stick starts below ``enter_sigma`` and
        ends above ``exit_sigma``.
    enter_s : float, optional
        Time (s) the relative acceleration must stay below the enter threshold; default
        2 % of the cycle period (:func:`cycle_period`), at least 2 samples, at most
        0.5 ms.
    min_stick_s, min_slip_s : float, optional
        Shortest stick phase and shortest slip (s) that count; default 4 % and 3 % of
        the cycle period, at least 3 samples.
    level_tolerance : float
        A stick phase whose velocity level lies further than this share of the velocity
        range over it and its two slips from the stick side of that range is steady
        sliding, not stick.
    settings : Conditioned, optional
        The conditioning another detection chose (its ``lowpass_hz``, ``resonance_hz``
        and ``noise_gain``; validation passes the measurement's for the model's side,
        :func:`groanlab.validate.conditioning.given_detection`): the smoothing and
        resonance are not chosen again, the record is taken as hum-free (its hum treated
        by the caller), and only the cycle period and the noise are this record's.
        Default: those of :func:`detected_with`, else chosen on this record.

    Returns
    -------
    StickPhases
        With ``period_s`` (the cycle estimate), ``hum_hz``, ``lowpass_hz`` and
        ``resonance_hz`` of the conditioning (:mod:`groanlab.signal.conditioning`).
    """
    pad = np.asarray(pad, dtype=np.float64)
    disc = None if disc is None else np.asarray(disc, dtype=np.float64)
    _check_pair(pad, disc, fs)
    _check_looks(enter_sigma, exit_sigma, baseline_s)
    rel_acc, raw = relative_motion(pad, disc, fs, kind=kind, baseline_s=baseline_s)
    if float(np.sqrt(np.mean(rel_acc**2))) == 0.0:
        raise GroanlabError("stick detection: pad and disc move identically (no relative "
                            "motion): constant or duplicated channels?")
    white = white_noise_sigma(rel_acc)
    baseline = max(3, round(baseline_s * fs))
    cond, period, white = _chosen_conditioning(
        raw, fs, white, settings, baseline=baseline, enter_sigma=enter_sigma,
        exit_sigma=exit_sigma)
    recorded = raw
    raw = cond.filter(raw, fs)
    rel_acc = raw - rolling_median(raw, baseline)
    scale = float(np.sqrt(np.mean(rel_acc**2)))
    floor = NOISE_FLOOR_SHARE * scale
    sigma = max(white * cond.noise_gain, floor)
    sizes = run_sizes(fs, period, min_stick_s=min_stick_s, min_slip_s=min_slip_s,
                      enter_s=enter_s)
    bounds = _candidates(rel_acc, sigma, enter_sigma=enter_sigma, exit_sigma=exit_sigma,
                         **sizes)
    # pass 2: offsets and drift taken out by the stick runs themselves (a = 0 in stick),
    # which keeps the velocity levels of long stick phases that a high-pass washes out
    piece = max(sizes["min_stick"], round(ANCHOR_PIECE_S * fs))
    anchors = _centred_runs(bounds, rel_acc, sigma)
    if len(anchors):
        rel_acc = anchor_levels(raw, anchors, piece=piece)
    levels = cumulative_trapezoid(rel_acc, dx=1.0 / fs, initial=0.0)
    inside = rel_acc[mask_from_runs(bounds, rel_acc.size)]
    if inside.size >= 16:
        sigma = max(robust_sigma(inside), floor)
    bounds = _candidates(rel_acc, sigma, enter_sigma=enter_sigma, exit_sigma=exit_sigma,
                         **sizes)
    bounds = _reject_level_outliers(bounds, levels, level_tolerance)
    threshold = exit_sigma * sigma
    mag = np.abs(rel_acc)
    rise = max(2, round(2.0 * fs / cond.lowpass_hz)) if cond.lowpass_hz else 2
    bounds = _without_quiet_sliding(bounds, mag, sigma, threshold, rise,
                                    round(period * fs) if period else None)
    placing = np.abs(_placement_signal(recorded, cond, fs, anchors, piece, baseline))
    jump = 2 * exit_sigma * max(white * conditioning.noise_gain(fs, placement_cutoff(fs, cond)),
                                floor)
    reach = int(np.ceil(EDGE_REACH_WIDTHS * conditioning.kernel_width(fs, cond.lowpass_hz)))
    ramp, (starts, ends, t_starts, t_ends) = _decided_edges(
        mag, placing, bounds, sigma, threshold, rise=rise, reach=reach, jump_level=jump)
    mask = mask_from_runs(np.column_stack([starts, ends]), rel_acc.size)
    slip = rel_acc[~mask]
    rms_slip = float(np.sqrt(np.mean(slip**2))) if slip.size else scale
    confidence = float(np.clip(1.0 - threshold / rms_slip, 0.0, 1.0)) if rms_slip else 0.0
    decided = np.column_stack([t0 + t_starts / fs, t0 + t_ends / fs]).reshape(-1, 2)
    decided_mask = mask
    t_starts, t_ends = place_edges(placing, starts, ends, t_starts, t_ends, rise=rise,
                                   jump_level=jump, reach=reach, ramp=ramp)
    mask = mask_from_runs(np.ceil(np.column_stack([t_starts, t_ends])).astype(np.int64),
                          rel_acc.size)
    return StickPhases(
        intervals=np.column_stack([t0 + t_starts / fs, t0 + t_ends / fs]).reshape(-1, 2),
        mask=mask, fs=float(fs), t0=float(t0),
        rel_vel=anchor_levels(levels, bounds, piece=piece), rel_acc=rel_acc,
        noise=float(sigma), threshold=float(threshold), confidence=confidence,
        period_s=period, hum_hz=cond.hum_hz, lowpass_hz=cond.lowpass_hz,
        resonance_hz=cond.resonance_hz, decided_intervals=decided,
        decided_mask=decided_mask)


def stick_from_mask(mask: np.ndarray, fs: float, *, t0: float = 0.0,
                    rel_vel: np.ndarray | None = None) -> StickPhases:
    """Stick phases from a known per-sample stick state (e.g. a simulator's switch model).

    Parameters
    ----------
    mask : array_like of bool
        True in stick.
    fs : float
        Sample rate (Hz).
    t0 : float
        Time of the first sample (s).
    rel_vel : ndarray, optional
        Relative velocity to keep with the result (m/s).
    """
    mask = np.asarray(mask, dtype=bool)
    bounds = runs(mask)
    return StickPhases(intervals=(t0 + bounds / fs).reshape(-1, 2), mask=mask,
                       fs=float(fs), t0=float(t0), rel_vel=rel_vel, confidence=1.0)


def stick_from_rel_vel(rel_vel: np.ndarray, fs: float, *, t0: float = 0.0,
                       threshold: float | None = None, min_stick_s: float | None = None,
                       min_slip_s: float | None = None) -> StickPhases:
    """Stick phases where a relative (sliding) velocity is below ``threshold``.

    The criterion of docs/design.md "Features" for smooth friction laws.

    Parameters
    ----------
    rel_vel : ndarray
        Sliding velocity (m/s), zero in stick (e.g. a simulated ``rel_vel`` channel).
    fs : float
        Sample rate (Hz).
    t0 : float
        Time of the first sample (s).
    threshold : float, optional
        Stick when ``|rel_vel| < threshold`` (m/s); default 1 % of the 99th percentile
        of ``|rel_vel|``.
    min_stick_s, min_slip_s : float, optional
        Shortest stick phase and slip (s) that count; default 4 % and 3 % of the cycle
        period of the runs below the threshold, at least 3 samples.
    """
    v = np.asarray(rel_vel, dtype=np.float64)
    if v.ndim != 1 or not np.all(np.isfinite(v)):
        raise GroanlabError("stick detection: rel_vel must be 1-D and finite")
    if threshold is None:
        threshold = 0.01 * float(np.percentile(np.abs(v), 99))
    below = runs(np.abs(v) < threshold)
    sizes = run_sizes(fs, cycle_period(below, v.size, fs), min_stick_s=min_stick_s,
                      min_slip_s=min_slip_s, enter_s=None)
    bounds = clean_runs(below, min_on=sizes["min_stick"], min_off=sizes["min_slip"])
    mask = mask_from_runs(bounds, v.size)
    slip = np.abs(v[~mask])
    rms_slip = float(np.sqrt(np.mean(slip**2))) if slip.size else 0.0
    confidence = float(np.clip(1 - threshold / rms_slip, 0, 1)) if rms_slip else 1.0
    return StickPhases(intervals=(t0 + bounds / fs).reshape(-1, 2), mask=mask,
                       fs=float(fs), t0=float(t0), rel_vel=v, noise=float("nan"),
                       threshold=float(threshold), confidence=confidence)
