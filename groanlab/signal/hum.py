"""Mains hum: find the lines at 50/60 Hz and their harmonics, and notch them out.

A hum line is a narrow spectral peak within ``MAINS_TOLERANCE`` of ``k · f_mains``
that stands ``prominence_db`` above the median level of its neighbourhood
(``±NEIGHBOURHOOD_HZ``, the line's own bins left out).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from scipy import signal as sps

from groanlab.errors import GroanlabError
from groanlab.signal.spectral import welch_psd

#: Mains frequencies looked for (Hz).
MAINS_HZ: tuple[float, ...] = (50.0, 60.0)
#: Relative deviation of the mains frequency from nominal that is still hum (grids hold
#: 50/60 Hz within about 0.4 %; a line 1 % off is a stick-slip harmonic, not the mains).
MAINS_TOLERANCE = 0.005
#: Half-width (Hz) of the neighbourhood a line is compared with (at least 5 bins).
NEIGHBOURHOOD_HZ = 6.0
#: Coarsest spectral resolution (Hz) hum is looked for at (recordings of 0.2 s or more).
MAX_BIN_HZ = 5.0
#: Default prominence (dB) of a hum line over its neighbourhood.
HUM_PROMINENCE_DB = 12.0
#: A line on a harmonic of another series is hum when it stands this far (dB) above the
#: series' neighbouring lines.
HUM_EXCESS_DB = 6.0
#: Width (Hz) of a notch, and of the bins left out around a line in spectral metrics.
NOTCH_WIDTH_HZ = 2.0


def _prominent(f: np.ndarray, S: np.ndarray, centre: float, half_width: float,
               prominence_db: float) -> float | None:
    """The peak frequency near ``centre`` (within ``half_width``) if it stands
    ``prominence_db`` above the median of its neighbourhood, else None."""
    df = float(f[1] - f[0])
    near = np.abs(f - centre) <= half_width
    hood = ((np.abs(f - centre) <= max(NEIGHBOURHOOD_HZ, half_width + 5 * df))
            & (np.abs(f - centre) > half_width + df))
    if not near.any() or hood.sum() < 4:
        return None
    peak = int(np.flatnonzero(near)[np.argmax(S[near])])
    floor = float(np.median(S[hood]))
    if not (floor > 0 and 10 * np.log10(S[peak] / floor) >= prominence_db):
        return None
    if 0 < peak < f.size - 1 and np.all(S[peak - 1: peak + 2] > 0):
        a, b, c = np.log(S[peak - 1: peak + 2])  # Gaussian interpolation of the peak
        if a - 2 * b + c < 0:
            return float(f[peak] + 0.5 * (a - c) / (a - 2 * b + c) * df)
    return float(f[peak])


def _peak_level(f: np.ndarray, S: np.ndarray, centre: float, tolerance: float) -> float:
    near = np.abs(f - centre) <= tolerance
    return float(np.max(S[near])) if near.any() else 0.0


def _explained(f: np.ndarray, S: np.ndarray, line: float, others: np.ndarray,
               tolerance: float, ceiling: float) -> bool:
    """True when ``line`` is a harmonic n·p (n >= 2) of one of the ``others`` (Hz) and
    either no stronger than that series around it (at most :data:`HUM_EXCESS_DB` above
    the median of its peaks at (n-2..n+2)·p) or stronger than ``ceiling`` (the PSD of
    its family's anchor line: a mains harmonic above the mains line it is a multiple of
    is the motion's line)."""
    below = others[(others > 0) & (others < line - tolerance)]
    n = np.round(line / below)
    level = _peak_level(f, S, line, tolerance)
    for p, k in zip(below[(n >= 2) & (np.abs(line - n * below) <= tolerance)],
                    n[(n >= 2) & (np.abs(line - n * below) <= tolerance)], strict=True):
        series = [_peak_level(f, S, j * p, tolerance) for j in (k - 2, k - 1, k + 1, k + 2)
                  if j >= 1]
        if level <= np.median(series) * 10 ** (HUM_EXCESS_DB / 10) or level > ceiling:
            return True
    return False


def _one_family_per_line(candidates: dict[float, list[float]], tolerance: float
                         ) -> dict[float, list[float]]:
    """Each line in the family whose multiple it lies closer to (relative)."""
    def misfit(line: float, nominal: float) -> float:
        return abs(line / nominal - round(line / nominal)) / max(round(line / nominal), 1)

    out = {}
    for nominal, lines in candidates.items():
        out[nominal] = [c for c in lines if not any(
            abs(c - d) <= tolerance and misfit(d, other) < misfit(c, nominal)
            for other, theirs in candidates.items() if other != nominal for d in theirs)]
    return out


def _anchor(lines: list[float], nominal: float, df: float) -> float | None:
    """The mains frequency (Hz) a family's fundamental or third harmonic among ``lines``
    fixes (within :data:`MAINS_TOLERANCE` of ``nominal``), or None."""
    return next((c / k for k in (1, 3) for c in lines
                 if abs(c - k * nominal) <= MAINS_TOLERANCE * k * nominal + 0.5 * df), None)


def hum_lines(x: np.ndarray, fs: float, *, f_max: float,
              mains: Sequence[float] = MAINS_HZ,
              prominence_db: float = HUM_PROMINENCE_DB) -> tuple[float, ...]:
    """Frequencies (Hz) of the hum lines of ``x`` up to ``f_max``.

    Candidates are the prominent peaks near the multiples of a mains frequency. A
    candidate that is a harmonic of another prominent peak of the spectrum (one that is
    no candidate: e.g. the fundamental of a stick-slip motion) and no stronger than
    that series' lines around it belongs to that series, not to the mains. A family
    needs its fundamental or its third harmonic within ``MAINS_TOLERANCE`` of nominal;
    that line (its frequency interpolated between bins) fixes the actual mains
    frequency, and the family's lines are the remaining candidates at its multiples
    (within a quarter bin, at least 0.3 Hz, plus 0.1 %).

    Parameters
    ----------
    x : ndarray
        Samples.
    fs : float
        Sample rate (Hz).
    f_max : float
        Highest harmonic looked at (Hz).
    mains : sequence of float
        Nominal mains frequencies (Hz).
    prominence_db : float
        How far (dB) a line stands above the median of its neighbourhood.

    Returns
    -------
    tuple of float
        The lines' peak frequencies (Hz), ascending.
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    nperseg = min(x.size // 2, int(2 ** np.ceil(np.log2(2 * fs))))  # about 0.5 Hz bins
    if nperseg < fs / MAX_BIN_HZ:
        return ()
    f, S = welch_psd(x - np.mean(x), fs, nperseg=nperseg)
    df = float(f[1] - f[0])
    top = min(f_max, fs / 2 - NEIGHBOURHOOD_HZ)
    candidates: dict[float, list[float]] = {}
    for nominal in mains:
        lines = []
        for k in range(1, int(top // nominal) + 1):
            line = _prominent(f, S, k * nominal, MAINS_TOLERANCE * k * nominal + df,
                              prominence_db)
            if line is not None:
                lines.append(line)
        candidates[nominal] = lines
    candidates = _one_family_per_line(candidates, 1.5 * df)
    # a family without its anchor is no hum: its candidates stay the spectrum's lines
    every = np.array(sorted({c for nominal, lines in candidates.items()
                             if _anchor(lines, nominal, df) is not None for c in lines}))
    level = 10 * np.log10(np.maximum(S, np.finfo(float).tiny))
    peaks, _ = sps.find_peaks(level, prominence=prominence_db)
    others = np.array([f[i] for i in peaks
                       if 0 < f[i] <= top and not np.any(np.abs(every - f[i]) <= 2 * df)])
    found: set[float] = set()
    for nominal, lines in candidates.items():
        first = _anchor(lines, nominal, df)
        ceiling = max((_peak_level(f, S, c, 2 * df) for c in lines if first is not None
                       and round(c / first) in (1, 3) and abs(c - round(c / first) * first)
                       <= 2 * df), default=np.inf)
        lines = [c for c in lines if not _explained(f, S, c, others, 2 * df, ceiling)]
        anchor = _anchor(lines, nominal, df)
        if anchor is not None:  # the interpolated anchor is good to a few hundredths of a Hz
            found |= {c for c in lines if abs(c - round(c / anchor) * anchor)
                      <= max(0.25 * df, 0.3) + 1e-4 * c}
    return tuple(sorted(found))


def notch(x: np.ndarray, fs: float, lines: Sequence[float], *,
          width_hz: float = NOTCH_WIDTH_HZ) -> np.ndarray:
    """``x`` with a zero-phase notch of ``width_hz`` (-3 dB) at each of ``lines`` (Hz).

    The notches (``scipy.signal.iirnotch``, Q = line / width) run as one cascade of
    second-order sections, forwards and backwards, the ends padded by reflection.
    """
    y = np.asarray(x, dtype=float)
    if not len(lines):
        return y
    sections = []
    for line in lines:
        if not 0 < line < fs / 2:
            raise GroanlabError(f"notch at {line:g} Hz must lie between 0 and fs/2")
        b, a = sps.iirnotch(line, line / width_hz, fs=fs)
        sections.append(np.concatenate([b, a]))
    return sps.sosfiltfilt(np.array(sections), y, padtype="even",
                           padlen=min(y.size - 1, int(fs)))


#: Length (s) of the blocks in which :func:`subtract_lines` fits the hum tones (the mains
#: frequency and phase wander over minutes).
TONE_BLOCK_S = 1.0


def subtract_lines(x: np.ndarray, fs: float, lines: Sequence[float], *,
                   block_s: float = TONE_BLOCK_S) -> np.ndarray:
    """``x`` minus the stationary tones at ``lines`` (Hz), fitted by least squares.

    In each block of ``block_s`` seconds (a short tail joins the block before it) the
    amplitude and phase of every line are fitted together (cosine and sine columns)
    and subtracted. Unlike a notch, nothing rings after a jump of ``x`` (a breakaway):
    only the tone goes, and the stick phases stay as quiet as they were.
    """
    y = np.array(x, dtype=float)
    lines = [float(h) for h in lines]
    if not lines or y.size == 0:
        return y
    for line in lines:
        if not 0 < line < fs / 2:
            raise GroanlabError(f"hum line at {line:g} Hz must lie between 0 and fs/2")
    block = max(8, round(block_s * fs))
    starts = list(range(0, y.size, block))
    if len(starts) > 1 and y.size - starts[-1] < block // 2:
        starts.pop()
    bounds = [*starts, y.size]
    for lo, hi in itertools.pairwise(bounds):
        t = np.arange(lo, hi) / fs
        phase = 2 * np.pi * np.outer(t, lines)
        basis = np.hstack([np.cos(phase), np.sin(phase)])
        coef, *_ = np.linalg.lstsq(basis, y[lo:hi] - np.mean(y[lo:hi]), rcond=None)
        y[lo:hi] -= basis @ coef
    return y


def line_mask(f: np.ndarray, lines: Sequence[float], *,
              width_hz: float = NOTCH_WIDTH_HZ) -> np.ndarray:
    """True for the bins of ``f`` farther than ``width_hz`` from every line."""
    f = np.asarray(f, dtype=float)
    keep = np.ones(f.size, bool)
    for line in lines:
        keep &= np.abs(f - line) > width_hz
    return keep
