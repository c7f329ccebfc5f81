"""Spectral analysis: Welch PSD, spectrogram and the spectral features of a groan.

All functions take 1-D float arrays and the sample rate ``fs`` in Hz, or a one-sided
PSD ``(f, S)`` as returned by :func:`welch_psd`. The features follow Seemann and
Hetzler, "Vehicle brake vibrations at very low driving velocities": the band-power
ratio r200 (their eq. 10) and the spectral centre of gravity, both on the PSD of the
pad displacement (docs/design.md "Features").
"""

from __future__ import annotations

import numpy as np
from scipy import signal as sps

from groanlab.errors import GroanlabError
from groanlab.signal.streaming import welch_chunked

#: Minimum samples for a PSD.
MIN_PSD_SAMPLES = 8


def default_nperseg(n: int, fs: float) -> int:
    """Welch segment length: the power of two nearest above ``fs`` (about 1 Hz bins).

    Parameters
    ----------
    n : int
        Number of samples available (the segment is at most that long).
    fs : float
        Sample rate (Hz).
    """
    return int(min(n, 2 ** int(np.ceil(np.log2(max(fs, 8.0))))))


def welch_psd(x: np.ndarray, fs: float, *, nperseg: int | None = None,
              window: str = "hann", detrend: str = "constant",
              noverlap: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch power spectral density, computed in bounded memory.

    Same numbers as ``scipy.signal.welch`` to rounding (see
    :func:`groanlab.signal.streaming.welch_chunked`), so a memory-mapped input of any
    length works.

    Parameters
    ----------
    x : ndarray
        Samples in some unit U.
    fs : float
        Sample rate (Hz).
    nperseg : int, optional
        Segment length (samples); default :func:`default_nperseg` (about 1 Hz bins).
    window : str
        Window name for :func:`scipy.signal.get_window`.
    detrend : {"constant", "linear", "none"}
        Per-segment detrending.
    noverlap : int, optional
        Segment overlap (samples), default half a segment.

    Returns
    -------
    f : ndarray
        Frequencies (Hz), 0 .. fs/2.
    S : ndarray
        PSD in U²/Hz.
    """
    if np.ndim(x) != 1:
        raise GroanlabError(f"PSD needs a 1-D signal, got shape {np.shape(x)}")
    if len(x) < MIN_PSD_SAMPLES:
        raise GroanlabError(f"PSD needs at least {MIN_PSD_SAMPLES} samples, got {len(x)}")
    if not np.isfinite(fs) or fs <= 0:
        raise GroanlabError(f"PSD: sample rate must be a positive number, got {fs}")
    if nperseg is None:
        nperseg = default_nperseg(len(x), fs)
    nperseg = min(int(nperseg), len(x))
    return welch_chunked(x, fs, nperseg=nperseg, noverlap=noverlap, window=window,
                         detrend=detrend)


def spectrogram(x: np.ndarray, fs: float, *, nperseg: int | None = None,
                noverlap: int | None = None,
                window: str = "hann") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Short-time PSD of ``x``: ``(f [Hz], t [s, segment centres], S [U²/Hz])``.

    Parameters
    ----------
    x : ndarray
        Samples in U.
    fs : float
        Sample rate (Hz).
    nperseg : int, optional
        Segment length (samples); default ``fs / 8`` rounded to a power of two (8 Hz bins,
        1/8 s steps), at most ``len(x)``.
    noverlap : int, optional
        Overlap (samples), default ``nperseg // 2``.
    window : str
        Window name.

    Returns
    -------
    f, t, S : ndarray
        ``S[i, j]`` is the PSD at ``f[i]`` in the segment centred at ``t[j]``.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1 or x.size < MIN_PSD_SAMPLES:
        raise GroanlabError(f"spectrogram needs a 1-D signal of at least {MIN_PSD_SAMPLES} "
                            f"samples, got shape {x.shape}")
    if nperseg is None:
        nperseg = default_nperseg(x.size, fs / 8)
    nperseg = min(int(nperseg), x.size)
    f, t, S = sps.spectrogram(x, fs=fs, window=window, nperseg=nperseg, noverlap=noverlap,
                              detrend="constant", scaling="density", mode="psd")
    return f, t, S


def _check_psd(f: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(f, dtype=np.float64)
    S = np.asarray(S, dtype=np.float64)
    if f.ndim != 1 or f.shape != S.shape or f.size < 3:
        raise GroanlabError(f"PSD must be two 1-D arrays of equal length >= 3, got "
                            f"{f.shape} and {S.shape}")
    if not (np.all(np.isfinite(S)) and np.all(S >= 0)):
        raise GroanlabError("PSD contains negative, NaN or infinite values")
    return f, S


def _refine_peak(f: np.ndarray, S: np.ndarray, k: int) -> tuple[float, float]:
    """Sub-bin frequency and level of the peak at bin ``k``: parabola through log S."""
    df = f[1] - f[0]
    if 0 < k < f.size - 1 and np.all(S[k - 1:k + 2] > 0):
        lo, mid, hi = np.log(S[k - 1:k + 2])
        curvature = lo - 2 * mid + hi
        if curvature < 0:
            delta = float(np.clip(0.5 * (lo - hi) / curvature, -0.5, 0.5))
            return float(f[k] + delta * df), float(np.exp(mid - 0.25 * (lo - hi) * delta))
    return float(f[k]), float(S[k])


def dominant_frequency(f: np.ndarray, S: np.ndarray, *, f_min: float | None = None,
                       f_max: float | None = None) -> float:
    """Frequency (Hz) of the highest PSD peak, interpolated between bins.

    A parabola through the logarithm of the three bins around the maximum gives the
    peak to a small fraction of a bin (a windowed sine's log-spectrum is nearly a
    parabola near its peak).

    Parameters
    ----------
    f, S : ndarray
        One-sided PSD (uniform frequency grid starting at 0 Hz).
    f_min, f_max : float, optional
        Search band (Hz); default from the first bin above 0 Hz to fs/2.

    Returns
    -------
    float
        Peak frequency (Hz); NaN when the PSD in the band is all zero.
    """
    f, S = _check_psd(f, S)
    lo = f[1] if f_min is None else f_min
    hi = f[-1] if f_max is None else f_max
    band = np.flatnonzero((f >= lo) & (f <= hi))
    if band.size == 0:
        raise GroanlabError(f"dominant frequency: no PSD bin between {lo:g} and {hi:g} Hz")
    if not np.any(S[band] > 0):
        return float("nan")
    k = int(band[np.argmax(S[band])])
    return _refine_peak(f, S, k)[0]


def _integral_to(f: np.ndarray, S: np.ndarray, f_edge: float) -> float:
    """Trapezoidal integral of S df from 0 to ``f_edge`` (partial last bin interpolated)."""
    if f_edge >= f[-1]:
        return float(np.trapezoid(S, f))
    k = int(np.searchsorted(f, f_edge, side="right"))
    edge_value = np.interp(f_edge, f, S)
    return float(np.trapezoid(np.append(S[:k], edge_value), np.append(f[:k], f_edge)))


def band_power_ratio(f: np.ndarray, S: np.ndarray, *, f_band: float = 200.0) -> float:
    """Share of the power below ``f_band``: r200 of Seemann and Hetzler (eq. 10).

    ``r = ∫_0^f_band S df / ∫_0^f_max S df`` with ``f_max`` the last PSD bin (fs/2).

    Parameters
    ----------
    f, S : ndarray
        One-sided PSD.
    f_band : float
        Upper edge of the band (Hz); 200 Hz gives r200.

    Returns
    -------
    float
        The ratio in [0, 1]; NaN when the total power is zero.
    """
    f, S = _check_psd(f, S)
    if not f_band > 0:
        raise GroanlabError(f"band edge must be > 0 Hz, got {f_band}")
    total = float(np.trapezoid(S, f))
    if total <= 0:
        return float("nan")
    return _integral_to(f, S, f_band) / total


def spectral_centroid(f: np.ndarray, S: np.ndarray) -> float:
    """Spectral centre of gravity ``Σ f S / Σ S`` (Hz); NaN when the PSD is all zero."""
    f, S = _check_psd(f, S)
    total = float(S.sum())
    return float(np.dot(f, S) / total) if total > 0 else float("nan")


def peak_at(f: np.ndarray, S: np.ndarray, f_target: float, *,
            search_fraction: float = 0.03) -> dict[str, float]:
    """The PSD peak nearest ``f_target`` and how far it stands above its surroundings.

    Parameters
    ----------
    f, S : ndarray
        One-sided PSD.
    f_target : float
        Where to look (Hz); the search covers ± ``search_fraction`` of it, at least ±2 bins.
    search_fraction : float
        Half-width of the search band relative to ``f_target``.

    Returns
    -------
    dict
        ``frequency_hz`` (interpolated), ``psd`` (level, U²/Hz) and ``prominence_db``:
        the peak over the median PSD between 0.75 and 1.25 ``f_target`` outside the
        search band (the local floor).
    """
    f, S = _check_psd(f, S)
    df = f[1] - f[0]
    half = max(2 * df, search_fraction * f_target)
    near = np.flatnonzero(np.abs(f - f_target) <= half)
    around = np.flatnonzero((np.abs(f - f_target) > half)
                            & (f >= 0.75 * f_target) & (f <= 1.25 * f_target))
    if near.size == 0:
        return {"frequency_hz": float("nan"), "psd": float("nan"),
                "prominence_db": float("nan")}
    k = int(near[np.argmax(S[near])])
    freq, level = _refine_peak(f, S, k)
    floor = float(np.median(S[around])) if around.size else 0.0
    if level <= 0:
        prominence = float("nan")
    elif floor <= 0:
        prominence = float("inf")
    else:
        prominence = 10 * np.log10(level / floor)
    return {"frequency_hz": freq, "psd": level, "prominence_db": float(prominence)}


def harmonic_peaks(f: np.ndarray, S: np.ndarray, *, f0: float | None = None,
                   n_harmonics: int = 5, prominence_db: float = 10.0) -> dict:
    """Harmonics of the fundamental and the subharmonic that marks period doubling.

    A period-2 limit cycle repeats every two cycles of its dominant oscillation, so its
    spectrum has a line at half the fundamental (and at 3/2, 5/2 ...).

    Parameters
    ----------
    f, S : ndarray
        One-sided PSD.
    f0 : float, optional
        Fundamental (Hz); default :func:`dominant_frequency`.
    n_harmonics : int
        Harmonics 2 .. n_harmonics + 1 are looked for (those below fs/2).
    prominence_db : float
        A line counts as present when it stands this far above its local floor.

    Returns
    -------
    dict
        ``fundamental_hz``; ``harmonics``: list of ``{"order", "frequency_hz", "psd",
        "prominence_db", "present"}``, each line within half a fundamental of its order's
        multiple (so positive and increasing; none when the fundamental spans fewer than
        three bins); ``subharmonic``: the same for f0/2 (``order``
        0.5); ``period_doubling``: whether the f0/2 line is present.
    """
    f, S = _check_psd(f, S)
    if f0 is None:
        f0 = dominant_frequency(f, S)
    if not np.isfinite(f0) or f0 <= 0:
        return {"fundamental_hz": float("nan"), "harmonics": [], "subharmonic": None,
                "period_doubling": False}

    df = float(f[1] - f[0])

    def line(order: float) -> dict:
        # 3 % around the multiple, within a third of the spacing of the orders
        half = min(0.03 * order * f0, f0 / 3)
        peak = peak_at(f, S, order * f0, search_fraction=half / (order * f0))
        present = bool(np.isfinite(peak["prominence_db"])
                       and peak["prominence_db"] >= prominence_db)
        return {"order": order, **peak, "present": present}

    if f0 < 3 * df:  # orders closer than three bins are not resolved
        return {"fundamental_hz": float(f0), "harmonics": [], "subharmonic": None,
                "period_doubling": False}
    harmonics = [line(k) for k in range(2, n_harmonics + 2) if k * f0 * 1.03 < f[-1]]
    harmonics = [h for h in harmonics if abs(h["frequency_hz"] - h["order"] * f0) <= f0 / 2]
    sub = line(0.5) if 0.5 * f0 > 3 * df else None
    return {"fundamental_hz": float(f0), "harmonics": harmonics, "subharmonic": sub,
            "period_doubling": bool(sub is not None and sub["present"])}
