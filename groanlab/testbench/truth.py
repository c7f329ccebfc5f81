"""Ground truth of a test-bench run, from the integrator's own stick flags and events.

Definitions (all from the exact event times, not from the sampled signal):

- **stick intervals**: from each stick onset to the next breakaway (clipped to the
  record); **stick fraction**: their total length over the record length;
- **episodes**: runs of breakaways whose successive intervals are at most
  :data:`EPISODE_GAP` times the median breakaway interval of the record; an episode needs
  :data:`MIN_BREAKAWAYS` breakaways (two full stick-slip cycles);
- **groan**: at least one episode;
- **stick-slip frequency**: median of ``1 / interval`` over the successive breakaway
  intervals inside episodes (Hz);
- **burst rate**: ``1 / median`` interval between episode starts when there are three
  episodes or more (Hz), else None (continuous groan);
- **groan frequency**: the peak in ``band_hz`` of the pad acceleration's periodogram
  (Hann window over the whole record, mean removed; bin width ``fs / n``);
- **groan lines**: the local maxima of that periodogram within :data:`GROAN_TIE_DB` of
  the peak, the peak first: two harmonics that close are equally the groan (a
  measurement chain's noise may turn them round), as for ``groan_frequency_error``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.signal import periodogram

EPISODE_GAP = 3.0
MIN_BREAKAWAYS = 3
GROAN_BAND_HZ = (10.0, 1000.0)

#: Lines of the truth's periodogram this close to its peak (dB) are groan lines too.
GROAN_TIE_DB = 1.0


@dataclass(frozen=True)
class Truth:
    """What the test bench knows about a run (SI units).

    Attributes
    ----------
    groan : bool
        Stick-slip present (at least one episode).
    stick_fraction : float
        Stuck time over record length (1).
    stick_intervals : tuple of (float, float)
        Stick phases (s from the record start).
    n_stick_phases : int
        Number of stick phases (clipped ones included).
    stick_slip_frequency_hz : float or None
        Median breakaway rate inside episodes (Hz); None without groan.
    episodes : tuple of (float, float)
        First and last breakaway of each episode (s).
    burst_rate_hz : float or None
        Rate of episodes (Hz); None for continuous groan or none.
    groan_frequency_hz : float or None
        Pad-acceleration periodogram peak in ``groan_band_hz`` (Hz); None for a silent pad.
    groan_band_hz : tuple of float
        Band searched (Hz).
    spectrum_resolution_hz : float
        Bin width of that periodogram (Hz).
    pad_accel_rms_m_s2 : float
        RMS of the pad acceleration, mean removed (m/s^2).
    groan_lines_hz : tuple of float
        Periodogram lines within :data:`GROAN_TIE_DB` of the peak, the peak first (Hz).
    """

    groan: bool
    stick_fraction: float
    stick_intervals: tuple
    n_stick_phases: int
    stick_slip_frequency_hz: float | None
    episodes: tuple
    burst_rate_hz: float | None
    groan_frequency_hz: float | None
    groan_band_hz: tuple
    spectrum_resolution_hz: float
    pad_accel_rms_m_s2: float
    groan_lines_hz: tuple = ()

    def to_dict(self) -> dict:
        """JSON-ready dict (tuples become lists)."""
        out = asdict(self)
        out["stick_intervals"] = [list(p) for p in self.stick_intervals]
        out["episodes"] = [list(p) for p in self.episodes]
        out["groan_band_hz"] = list(self.groan_band_hz)
        out["groan_lines_hz"] = list(self.groan_lines_hz)
        return out


def stick_intervals(events, duration: float, stuck_at_start: bool) -> list[tuple[float, float]]:
    """Stick phases ``(start, end)`` in ``[0, duration]`` from ``(t, kind)`` events."""
    out, start = [], 0.0 if stuck_at_start else None
    for t, kind in events:
        if kind == "stick" and start is None:
            start = t
        elif kind == "breakaway" and start is not None:
            out.append((max(start, 0.0), min(t, duration)))
            start = None
    if start is not None:
        out.append((start, duration))
    return [(a, b) for a, b in out if b > a]


def episodes_of(breakaways: np.ndarray) -> list[np.ndarray]:
    """Breakaway times grouped into episodes (see the module docstring)."""
    if breakaways.size < MIN_BREAKAWAYS:
        return []
    gaps = np.diff(breakaways)
    limit = EPISODE_GAP * float(np.median(gaps))
    groups = np.split(breakaways, np.flatnonzero(gaps > limit) + 1)
    return [g for g in groups if g.size >= MIN_BREAKAWAYS]


def spectrum_lines(values: np.ndarray, fs: float, band_hz=GROAN_BAND_HZ,
                   tie_db: float = GROAN_TIE_DB) -> tuple[tuple[float, ...], float]:
    """``(lines, bin width)`` of the Hann periodogram of ``values`` in band: the peak
    frequency and the local maxima within ``tie_db`` of it, strongest first (Hz); no
    line for a silent band."""
    f, p = periodogram(values - np.mean(values), fs=fs, window="hann", detrend=False)
    sel = np.flatnonzero((f >= band_hz[0]) & (f <= band_hz[1]))
    width = fs / values.size
    if not sel.size or not np.any(p[sel] > 0):
        return (), width
    q = p[sel]
    inner = np.r_[False, (q[1:-1] >= q[:-2]) & (q[1:-1] > q[2:]), False]
    top = int(np.argmax(q))
    inner[top] = True
    near = np.flatnonzero(inner & (q >= q[top] * 10 ** (-tie_db / 10)))
    near = near[np.argsort(-q[near], kind="stable")]
    return tuple(float(f[sel][k]) for k in near), width


def spectrum_peak(values: np.ndarray, fs: float, band_hz=GROAN_BAND_HZ):
    """``(peak frequency or None, bin width)`` of the Hann periodogram of ``values`` in band."""
    lines, width = spectrum_lines(values, fs, band_hz)
    return (lines[0] if lines else None), width


def truth_of(events, *, duration: float, stuck_at_start: bool, pad_accel: np.ndarray,
             fs: float, band_hz=GROAN_BAND_HZ) -> Truth:
    """The :class:`Truth` of a run whose events are ``(t, kind)`` with t in s from its start."""
    intervals = stick_intervals(events, duration, stuck_at_start)
    breakaways = np.array([t for t, kind in events if kind == "breakaway" and 0 <= t <= duration])
    groups = episodes_of(breakaways)
    rates = np.concatenate([1.0 / np.diff(g) for g in groups]) if groups else np.array([])
    starts = np.array([g[0] for g in groups])
    lines, width = spectrum_lines(pad_accel, fs, band_hz)
    peak = lines[0] if lines else None
    rms = float(np.std(pad_accel))
    return Truth(
        groan=bool(groups),
        stick_fraction=float(sum(b - a for a, b in intervals) / duration),
        stick_intervals=tuple(intervals),
        n_stick_phases=len(intervals),
        stick_slip_frequency_hz=float(np.median(rates)) if rates.size else None,
        episodes=tuple((float(g[0]), float(g[-1])) for g in groups),
        burst_rate_hz=float(1.0 / np.median(np.diff(starts))) if starts.size >= 3 else None,
        groan_frequency_hz=peak if rms > 0 else None,
        groan_band_hz=tuple(float(x) for x in band_hz),
        spectrum_resolution_hz=width,
        pad_accel_rms_m_s2=rms,
        groan_lines_hz=lines if rms > 0 else (),
    )
