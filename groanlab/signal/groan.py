"""Groan features in engineering terms: frequency, level, bursts, sound pressure.

A groan is heard and measured as pad acceleration: its frequency is the peak of the
pad-acceleration spectrum in the groan band (not of a twice-integrated displacement,
which the integration tilts towards the lowest frequencies), its level the RMS of the
pad acceleration in that band (m/s² and g), and with a microphone its sound pressure
level (dB re 20 µPa, unweighted and A-weighted per IEC 61672-1). Bursty groan repeats
stick-slip bursts at a rate of its own (:func:`burst_rate`).

All functions are pure; PSDs are one-sided ``(f [Hz], S [U²/Hz])`` from
:func:`groanlab.signal.spectral.welch_psd`.
"""

from __future__ import annotations

import numpy as np

from groanlab.errors import GroanlabError
from groanlab.signal.intervals import cycle_rate
from groanlab.signal.spectral import welch_psd

#: Default groan band (Hz): creep groan lives between about 10 Hz and 1 kHz.
GROAN_BAND_HZ = (10.0, 1000.0)

#: Reference sound pressure (Pa).
P_REF = 20e-6

#: Breakaway intervals longer than this many median intervals end a burst (a breakaway
#: the detector missed makes an interval of two).
BURST_GAP = 2.5

#: Burst starts repeat this regularly at most (coefficient of variation of their
#: intervals) for a burst rate.
BURST_CV = 0.35

#: Fewest bursts a burst rate is given for.
MIN_BURSTS = 3


#: Longest segment (samples) of :func:`groan_spectrum`.
MAX_SEGMENT = 2**21


def groan_spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """PSD of a pad acceleration for the groan features: one Hann segment over the whole
    record (bins of ``fs / n``; Welch averaging beyond :data:`MAX_SEGMENT` samples),
    mean removed."""
    x = np.asarray(x, dtype=np.float64)
    return welch_psd(x - np.mean(x), fs, nperseg=min(x.size, MAX_SEGMENT))


def check_band(band: tuple[float, float] | list[float]) -> tuple[float, float]:
    """``(lo, hi)`` in Hz with ``0 <= lo < hi``, or :class:`GroanlabError`."""
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise GroanlabError(f"groan band must be two numbers LO:HI in Hz, got {band!r}") \
            from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
        raise GroanlabError(f"groan band must satisfy 0 <= LO < HI (Hz), got {lo:g}:{hi:g}")
    return lo, hi


def _in_band(f: np.ndarray, band: tuple[float, float], exclude=()) -> np.ndarray:
    """Bins inside ``band`` and more than one bin from every ``exclude`` line (Hz)."""
    df = float(f[1] - f[0])
    keep = (f >= band[0]) & (f <= band[1])
    for line in exclude:
        keep &= np.abs(f - line) > 1.5 * df
    return keep


#: A hum line within this share of its frequency (or 1.5 bins) of a harmonic of the
#: stick-slip frequency is a groan line too (the stick-slip frequency is known to 1 %).
HARMONIC_TOLERANCE = 0.01


def hum_off_groan_lines(hum_hz, cycle_hz: float | None, df: float) -> tuple[float, ...]:
    """The hum lines (Hz) that lie on no harmonic of the stick-slip frequency ``cycle_hz``.

    Hum is found on the stick samples, whatever the groan; where a mains multiple
    coincides with a harmonic of the stick-slip (150 Hz hum under 149.5 Hz stick-slip),
    the line is the groan's own as well, and leaving it out of the spectrum would leave
    out the groan's line with it (the groan frequency would move to a sideband).
    """
    if not cycle_hz or not np.isfinite(cycle_hz) or cycle_hz <= 0:
        return tuple(hum_hz)
    kept = []
    for line in hum_hz:
        order = max(1, round(line / cycle_hz))
        if abs(line - order * cycle_hz) > max(1.5 * df, HARMONIC_TOLERANCE * line):
            kept.append(float(line))
    return tuple(kept)


def band_peak(f: np.ndarray, S: np.ndarray, band: tuple[float, float], *,
              exclude=()) -> float:
    """Frequency (Hz) of the highest PSD bin in ``band``, refined by a parabola through
    the logarithm of the three bins around it (within half a bin); hum lines in
    ``exclude`` (Hz) are left out. NaN without a bin or power in the band."""
    keep = np.flatnonzero(_in_band(f, band, exclude))
    if keep.size == 0 or not np.any(S[keep] > 0):
        return float("nan")
    k = int(keep[np.argmax(S[keep])])
    if 0 < k < f.size - 1 and np.all(S[k - 1:k + 2] > 0):
        lo, mid, hi = np.log(S[k - 1:k + 2])
        curvature = lo - 2 * mid + hi
        if curvature < 0:
            delta = float(np.clip(0.5 * (lo - hi) / curvature, -0.5, 0.5))
            return float(f[k] + delta * (f[1] - f[0]))
    return float(f[k])


def band_rms(f: np.ndarray, S: np.ndarray, band: tuple[float, float], *,
             exclude=()) -> float:
    """RMS (unit of the signal) in ``band``: the square root of the PSD's integral there,
    hum lines in ``exclude`` bridged by their neighbours' level."""
    inside = (f >= band[0]) & (f <= band[1])
    if inside.sum() < 2:
        return float("nan")
    keep = _in_band(f, band, exclude)
    level = np.interp(f, f[keep], S[keep]) if keep.any() else S
    df = float(f[1] - f[0])
    return float(np.sqrt(np.sum(np.where(inside, level, 0.0)) * df))


def a_weighting_db(f: np.ndarray) -> np.ndarray:
    """A-weighting (dB) of IEC 61672-1, 0 dB at 1 kHz."""
    f2 = np.asarray(f, dtype=np.float64) ** 2
    with np.errstate(divide="ignore"):
        ra = (12194.0**2 * f2**2) / ((f2 + 20.6**2)
                                     * np.sqrt((f2 + 107.7**2) * (f2 + 737.9**2))
                                     * (f2 + 12194.0**2))
        return 20.0 * np.log10(ra) + 2.00


def sound_pressure_levels(f: np.ndarray, S: np.ndarray) -> tuple[float, float]:
    """Unweighted and A-weighted sound pressure level (dB re 20 µPa) of a pressure PSD
    (Pa²/Hz), DC left out."""
    df = float(f[1] - f[0])
    band = f > 0
    power = float(np.sum(S[band]) * df)
    weighted = float(np.sum(S[band] * 10 ** (a_weighting_db(f[band]) / 10)) * df)
    def level(p2: float) -> float:
        return 10 * np.log10(p2 / P_REF**2) if p2 > 0 else float("-inf")
    return level(power), level(weighted)


def burst_starts(breakaways: np.ndarray) -> np.ndarray:
    """Times (s) where bursts of stick-slip start: the first breakaway and every one after
    an interval longer than :data:`BURST_GAP` median intervals and than the geometric
    mean of the median and the longest interval.

    The intervals are of two kinds, the stick-slip cycles inside bursts and the sliding
    between them; the geometric mean splits the two however far apart they are, so an
    interval of two or three cycles (the short last stick phases of a burst missed)
    does not end a burst when the bursts are separated by many cycles of sliding."""
    t = np.asarray(breakaways, dtype=np.float64)
    if t.size < 3:
        return t[:1]
    gaps = np.diff(t)
    median = float(np.median(gaps))
    long = gaps > max(BURST_GAP * median, float(np.sqrt(median * gaps.max())))
    return np.concatenate(([t[0]], t[1:][long]))


def burst_rate(breakaways: np.ndarray) -> float | None:
    """Bursts per second (Hz) of bursty groan; ``None`` for continuous groan (fewer than
    :data:`MIN_BURSTS` bursts, or burst starts that do not repeat within
    :data:`BURST_CV`)."""
    starts = burst_starts(breakaways)
    if starts.size < MIN_BURSTS:
        return None
    gaps = np.diff(starts)
    if np.std(gaps) > BURST_CV * np.mean(gaps):
        return None
    return cycle_rate(starts, float(starts[-1] - starts[0]))
