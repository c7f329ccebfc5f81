"""Runs of samples, robust noise levels and event rates: helpers of stick-slip detection.

Pure numpy: a run is a ``[start, stop)`` pair of sample indices; masks are boolean
arrays, one entry per sample.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage, special


def cycle_rate(times: np.ndarray, duration: float) -> float:
    """Events per second: ``(n - 1) / (last - first)``; ``n / duration`` for one event.

    Counting from the first to the last event avoids the ±1 event of a window edge.
    """
    times = np.asarray(times, dtype=np.float64)
    if times.size >= 2 and times[-1] > times[0]:
        return float((times.size - 1) / (times[-1] - times[0]))
    return float(times.size / duration) if duration > 0 else float("nan")


def runs(mask: np.ndarray) -> np.ndarray:
    """Start and stop indices (stop exclusive) of the runs of True in ``mask``."""
    m = np.concatenate(([False], np.asarray(mask, dtype=bool), [False]))
    edges = np.flatnonzero(m[1:] != m[:-1])
    return edges.reshape(-1, 2)


def mask_from_runs(bounds: np.ndarray, n: int) -> np.ndarray:
    """Boolean mask of length ``n`` that is True on each ``[start, stop)`` of ``bounds``."""
    delta = np.zeros(n + 1, dtype=np.int64)
    if len(bounds):
        np.add.at(delta, bounds[:, 0], 1)
        np.add.at(delta, bounds[:, 1], -1)
    return np.cumsum(delta[:-1]) > 0


def clean_runs(bounds: np.ndarray, *, min_on: int, min_off: int) -> np.ndarray:
    """Merge runs separated by gaps shorter than ``min_off``, then drop runs below ``min_on``."""
    if not len(bounds):
        return bounds
    merged = [list(bounds[0])]
    for start, stop in bounds[1:]:
        if start - merged[-1][1] < min_off:
            merged[-1][1] = stop
        else:
            merged.append([start, stop])
    out = np.asarray(merged, dtype=np.int64).reshape(-1, 2)
    return out[(out[:, 1] - out[:, 0]) >= min_on]


def robust_sigma(x: np.ndarray, *, keep: float = 0.8) -> float:
    """Normal-equivalent standard deviation of ``x``, robust to outliers and quantisation.

    The standard deviation of the central ``keep`` share of the samples, divided by what
    it is for a normal distribution: up to ``(1 - keep) / 2`` of the samples on each side
    may be outliers (spikes, slip events). Unlike the median absolute deviation it stays
    right when the signal has only a few quantisation levels.

    Parameters
    ----------
    x : ndarray
        Samples.
    keep : float
        Central share of the samples used, in (0, 1).
    """
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return float("nan")
    tail = (1.0 - keep) / 2
    lo, hi = np.quantile(x, [tail, 1.0 - tail])
    central = x[(x >= lo) & (x <= hi)]
    z = float(special.ndtri(1.0 - tail))
    truncated_sd = np.sqrt(1.0 - 2.0 * z * np.exp(-0.5 * z * z) / np.sqrt(2 * np.pi) / keep)
    return float(np.std(central) / truncated_sd)


def white_noise_sigma(x: np.ndarray) -> float:
    """Sigma of the white noise on ``x``, from second differences (smooth motion cancels).

    Non-finite samples (NaN/inf runs) are left out; ``0.0`` when nothing finite is left.
    """
    d2 = np.diff(np.asarray(x, dtype=np.float64), n=2)
    d2 = d2[np.isfinite(d2)]
    return robust_sigma(d2) / np.sqrt(6.0) if d2.size else 0.0


def rolling_median(x: np.ndarray, window: int, *, blocks: int = 9) -> np.ndarray:
    """A running median of ``x`` over about ``window`` samples, at the cost of a few sorts.

    The median of each block of ``window // blocks`` samples, then the running median of
    ``blocks`` consecutive block medians, interpolated linearly back to every sample:
    a robust, slowly varying baseline (offset and drift) that ignores short pulses.

    Parameters
    ----------
    x : ndarray
        Samples (1-D).
    window : int
        Length (samples) the median runs over.
    blocks : int
        Blocks per window (odd).
    """
    x = np.asarray(x, dtype=np.float64)
    window = min(int(window), x.size)  # a longer window is the whole record
    block = max(1, window // blocks)
    n_blocks = -(-x.size // block)
    padded = np.full(n_blocks * block, np.nan)
    padded[:x.size] = x
    medians = np.nanmedian(padded.reshape(n_blocks, block), axis=1)
    smooth = ndimage.median_filter(medians, size=min(blocks, n_blocks) | 1, mode="mirror")
    centres = (np.arange(n_blocks) + 0.5) * block - 0.5
    centres[-1] = (n_blocks - 1) * block + (x.size - (n_blocks - 1) * block - 1) / 2
    return np.interp(np.arange(x.size), centres, smooth)
