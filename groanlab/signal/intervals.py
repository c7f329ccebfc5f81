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
    whole = x.size // block
    if np.isnan(x).any():
        padded = np.full(n_blocks * block, np.nan)
        padded[:x.size] = x
        medians = np.nanmedian(padded.reshape(n_blocks, block), axis=1)
    else:  # the same numbers, without a median call per block
        medians = row_medians(x[:whole * block].reshape(whole, block).copy())
        if whole < n_blocks:
            medians = np.append(medians, np.median(x[whole * block:]))
    smooth = ndimage.median_filter(medians, size=min(blocks, n_blocks) | 1, mode="mirror")
    centres = (np.arange(n_blocks) + 0.5) * block - 0.5
    centres[-1] = (n_blocks - 1) * block + (x.size - (n_blocks - 1) * block - 1) / 2
    return np.interp(np.arange(x.size), centres, smooth)


def _run_index(bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample indices of the runs laid end to end, each sample's run number, run lengths."""
    bounds = np.asarray(bounds, dtype=np.int64).reshape(-1, 2)
    lengths = np.maximum(bounds[:, 1] - bounds[:, 0], 0)
    first = np.cumsum(lengths) - lengths
    index = np.repeat(bounds[:, 0] - first, lengths) + np.arange(int(lengths.sum()))
    return index, np.repeat(np.arange(lengths.size), lengths), lengths


def row_medians(table: np.ndarray) -> np.ndarray:
    """``np.median(table, axis=1)``, the same numbers, by a sort of the rows (faster than
    numpy's partition for rows of a few hundred samples); ``table`` is sorted in place."""
    table.sort(axis=1)
    width = table.shape[1]
    lo, hi = table[:, (width - 1) // 2], table[:, width // 2]
    return lo.copy() if width % 2 else (lo + hi) / 2.0


def run_medians(x: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Median of ``x`` over each ``[start, stop)`` of ``bounds``, a few sorts for all runs.

    The same numbers as ``np.median`` run by run (the middle sample, or the mean of the
    two middle ones); NaN for an empty run. Runs may overlap. Runs of similar length
    (same parity, lengths within a factor of 2) share one sort of rows padded with as
    many ``-inf`` before as ``+inf`` after, which leaves the middle in place.
    """
    x = np.asarray(x, dtype=np.float64)
    bounds = np.asarray(bounds, dtype=np.int64).reshape(-1, 2)
    lengths = np.maximum(bounds[:, 1] - bounds[:, 0], 0)
    out = np.full(lengths.size, np.nan)
    octave = np.zeros(lengths.size, dtype=np.int64)
    octave[lengths > 0] = np.floor(np.log2(lengths[lengths > 0])).astype(np.int64)
    for key in np.unique(2 * octave[lengths > 0] + lengths[lengths > 0] % 2):
        rows = np.flatnonzero((lengths > 0) & (2 * octave + lengths % 2 == key))
        size = lengths[rows]
        width = int(size.max())
        left = (width - size) // 2
        table = np.full((rows.size, width), np.inf)
        table[np.arange(width)[None, :] < left[:, None]] = -np.inf
        index, _, _ = _run_index(bounds[rows])
        # flat position: row start + left pad + place in the run
        table.reshape(-1)[index + np.repeat(np.arange(rows.size) * width + left
                                            - bounds[rows, 0], size)] = x[index]
        out[rows] = row_medians(table)
    return out


def run_sums(values: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Sums of consecutive pieces of ``values`` of the given ``lengths`` (0 for an empty one)."""
    lengths = np.asarray(lengths, dtype=np.int64)
    out = np.zeros(lengths.size)
    full = lengths > 0
    if values.size:
        starts = (np.cumsum(lengths) - lengths)[full]
        out[full] = np.add.reduceat(values, starts)
    return out
