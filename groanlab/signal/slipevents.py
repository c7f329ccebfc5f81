"""Stick-slip events from one friction-force channel, and groan episodes.

A friction force under stick-slip is a sawtooth: in stick the force loads up slowly
(the drive stretches the spring), at slip it drops suddenly. :func:`force_events`
finds the drops:

1. impulsive noise (single-sample spikes of the sensor or the logger) is removed by a
   running median over ``despike_s``;
2. the drawdown ``d[i] = F[i] - min(F[i .. i + L])`` says how far the force will fall
   within the next ``drop_window_s``; loading and noise keep it small, a slip makes it
   jump to the drop size;
3. the threshold adapts to each recording's noise: ``threshold_sigma`` times the robust
   spread of the smoothed force's change over one median length (the noise of the
   smoothed signal, decorrelated at that lag; loading adds little over so short a time
   and the rare drops are trimmed away);
4. each run of ``d`` above threshold is one event: it starts at the highest force
   (the peak before the drop) and ends at the lowest force within ``L`` after the run.

:func:`groan_episodes` groups breakaways (or force drops) that follow each other closely
into episodes and summarises each one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage

from groanlab.errors import GroanlabError
from groanlab.signal.intervals import cycle_rate, mask_from_runs, robust_sigma, runs
from groanlab.signal.phases import StickPhases


@dataclass(frozen=True)
class ForceEvents:
    """Slip events (sudden force drops) in a friction-force channel.

    Attributes
    ----------
    peaks : ndarray
        Slip starts: time of the force maximum before each drop (s).
    troughs : ndarray
        Slip ends: time of the force minimum after each drop (s).
    drops : ndarray
        Force drop of each event (unit of the channel, e.g. N).
    noise : float
        Robust sigma of the smoothed force's change over one median length.
    threshold : float
        Smallest drop that counts (unit of the channel).
    fs, t0, n : float, float, int
        Sample rate (Hz), time of the first sample (s), number of samples.
    smooth : ndarray or None
        The despiked force the events were found in (unit of the channel).
    """

    peaks: np.ndarray
    troughs: np.ndarray
    drops: np.ndarray
    noise: float
    threshold: float
    fs: float
    t0: float
    n: int
    smooth: np.ndarray | None = None

    @property
    def duration(self) -> float:
        """Length of the analysed window (s)."""
        return self.n / self.fs

    @property
    def n_events(self) -> int:
        """Number of slip events."""
        return len(self.peaks)

    @property
    def mean_period_s(self) -> float:
        """Mean time between consecutive slip starts (s); NaN below two events."""
        return float(np.mean(np.diff(self.peaks))) if self.n_events >= 2 else float("nan")

    @property
    def stick_slip_frequency_hz(self) -> float:
        """Slip events per second, ``(n - 1) / (last - first)``."""
        return cycle_rate(self.peaks, self.duration)

    @property
    def mean_drop(self) -> float:
        """Mean force drop (unit of the channel)."""
        return float(np.mean(self.drops)) if self.n_events else float("nan")

    def stick_phases(self) -> StickPhases:
        """Loading phases (from each trough to the next peak) as :class:`StickPhases`.

        The window edges count as stick up to the first peak and from the last trough.
        """
        starts = np.concatenate(([self.t0], self.troughs))
        ends = np.concatenate((self.peaks, [self.t0 + self.duration]))
        keep = ends > starts
        intervals = np.column_stack([starts[keep], ends[keep]])
        index = np.clip(np.round((intervals - self.t0) * self.fs), 0, self.n).astype(np.int64)
        return StickPhases(intervals=intervals, mask=mask_from_runs(index, self.n),
                           fs=self.fs, t0=self.t0, noise=self.noise,
                           threshold=self.threshold, confidence=self._confidence())

    def _confidence(self) -> float:
        if not self.n_events:
            return 0.0
        return float(np.clip(1.0 - self.threshold / np.median(self.drops), 0.0, 1.0))


def force_events(force: np.ndarray, fs: float, *, t0: float = 0.0, despike_s: float = 0.01,
                 drop_window_s: float = 0.05, threshold_sigma: float = 6.0) -> ForceEvents:
    """Slip events of a stick-slip friction force: sudden drops after slow loading.

    Parameters
    ----------
    force : ndarray
        Friction force (N, or normalised), 1-D, uniformly sampled.
    fs : float
        Sample rate (Hz).
    t0 : float
        Time of the first sample (s from the recording start).
    despike_s : float
        Length (s) of the running median that removes impulsive noise.
    drop_window_s : float
        Longest duration (s) of one drop.
    threshold_sigma : float
        Smallest drop in units of the noise of the smoothed force.

    Returns
    -------
    ForceEvents
    """
    x = np.asarray(force, dtype=np.float64)
    if x.ndim != 1 or not np.all(np.isfinite(x)):
        raise GroanlabError("force events: the force channel must be 1-D and finite")
    if not np.isfinite(fs) or fs <= 0:
        raise GroanlabError(f"force events: sample rate must be > 0, got {fs}")
    width = max(1, round(despike_s * fs)) | 1
    lag = max(1, round(drop_window_s * fs))
    if x.size < 4 * (width + lag):
        raise GroanlabError(f"force events: {x.size} samples are too few for a "
                            f"{drop_window_s:g} s drop window")
    smooth = ndimage.median_filter(x, size=width, mode="nearest")
    noise = robust_sigma(smooth[width:] - smooth[:-width])
    scale = float(np.ptp(smooth))
    if scale == 0.0:
        raise GroanlabError("force events: the force channel is constant")
    noise = max(noise, 1e-12 * scale)
    threshold = threshold_sigma * noise
    ahead = _forward_min(smooth, lag)
    zones = runs(smooth - ahead > threshold)
    peaks, troughs, drops = [], [], []
    for start, stop in zones:
        top = smooth[start:stop]
        peak = stop - 1 - int(np.argmax(top[::-1]))  # last sample of a quantised plateau
        end = min(x.size, stop + lag)
        trough = peak + int(np.argmin(smooth[peak:end]))
        if troughs and peak <= troughs[-1]:
            continue
        peaks.append(peak)
        troughs.append(trough)
        drops.append(smooth[peak] - smooth[trough])
    return ForceEvents(peaks=t0 + np.asarray(peaks, dtype=np.float64) / fs,
                       troughs=t0 + np.asarray(troughs, dtype=np.float64) / fs,
                       drops=np.asarray(drops, dtype=np.float64), noise=float(noise),
                       threshold=float(threshold), fs=float(fs), t0=float(t0), n=x.size,
                       smooth=smooth)


def _forward_min(x: np.ndarray, lag: int) -> np.ndarray:
    """``out[i] = min(x[i : i + lag + 1])`` (the window shrinks at the end)."""
    shift = (lag + 1) // 2
    centred = ndimage.minimum_filter1d(x, size=lag + 1, mode="nearest")  # x[j-shift ..]
    suffix_min = np.minimum.accumulate(x[::-1])[::-1]
    return np.concatenate((centred[shift:], suffix_min[x.size - shift:]))


@dataclass(frozen=True)
class Episode:
    """One stretch of stick-slip in a longer recording."""

    start_s: float
    end_s: float
    n_cycles: int
    stick_slip_frequency_hz: float
    stick_fraction: float
    rms: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready ``{"start_s", "end_s", "n_cycles", ...}``."""
        return dict(self.__dict__)


def groan_episodes(stick: StickPhases, *, breakaways: np.ndarray | None = None,
                   values: np.ndarray | None = None, max_gap_s: float | None = None,
                   min_cycles: int = 3) -> list[Episode]:
    """Windows of a recording in which stick-slip occurs, one summary each.

    Parameters
    ----------
    stick : StickPhases
        Stick phases over the whole recording (mask, sample rate and window).
    breakaways : ndarray, optional
        Slip-start times (s); default ``stick.breakaways``.
    values : ndarray, optional
        A channel on the same samples (e.g. pad acceleration) whose RMS each episode
        reports; default the relative acceleration, if known.
    max_gap_s : float, optional
        Breakaways further apart than this start a new episode; default 3 times the
        median interval between breakaways.
    min_cycles : int
        Fewest breakaways an episode has.

    Returns
    -------
    list of Episode
        In time order.
    """
    times = stick.breakaways if breakaways is None else np.asarray(breakaways, np.float64)
    if times.size < max(2, min_cycles):
        return []
    gaps = np.diff(times)
    if max_gap_s is None:
        max_gap_s = 3.0 * float(np.median(gaps))
    values = stick.rel_acc if values is None else np.asarray(values, dtype=np.float64)
    groups = np.split(times, np.flatnonzero(gaps > max_gap_s) + 1)
    starts, ends = stick.intervals[:, 0], stick.intervals[:, 1]
    episodes = []
    for group in groups:
        if group.size < min_cycles:
            continue
        before = ends <= group[0] + 0.5 / stick.fs
        t_start = float(starts[before][-1]) if before.any() else stick.t0
        after = starts > group[-1]
        t_end = float(starts[after][0]) if after.any() else stick.t_end
        lo = round((t_start - stick.t0) * stick.fs)
        hi = max(lo + 1, round((t_end - stick.t0) * stick.fs))
        rms = (float(np.sqrt(np.mean(values[lo:hi] ** 2))) if values is not None
               else float("nan"))
        episodes.append(Episode(start_s=t_start, end_s=t_end, n_cycles=int(group.size),
                                stick_slip_frequency_hz=cycle_rate(group, t_end - t_start),
                                stick_fraction=float(stick.mask[lo:hi].mean()), rms=rms))
    return episodes
