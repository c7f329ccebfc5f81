"""Long signals in bounded memory: chunked zero-phase filtering and chunked Welch PSD.

Rig recordings run for minutes at 10-100 kHz; ``scipy.signal.sosfiltfilt`` and
``scipy.signal.welch`` hold several full-length temporaries (the padded copy, the
reversed copy, the segment matrix and its FFT). The functions here walk the signal in
chunks instead, so the input may be a memory-mapped ``.npy`` file and the output a
memory-mapped array, and they return the same numbers as scipy to rounding:

- :func:`sosfiltfilt_chunked` reproduces ``sosfiltfilt`` exactly (same odd-extension
  padding, same initial conditions), carrying the filter state from chunk to chunk in
  the forward pass and again, from the end, in the backward pass, which runs in place
  on the output.
- :func:`welch_chunked` reproduces ``welch`` (mean of modified periodograms, density
  scaling, one-sided) by accumulating the segment periodograms block by block.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.fft
from scipy import signal as sps

from groanlab.errors import GroanlabError

#: Samples per chunk of the chunked filter (2 MB of float64: stays in cache).
DEFAULT_CHUNK = 1 << 18

#: Bytes of segment matrix per block in the chunked Welch estimate.
WELCH_BLOCK_BYTES = 1 << 24


def filtfilt_padlen(sos: np.ndarray) -> int:
    """Edge length (samples) of the odd extension ``sosfiltfilt`` pads with.

    Parameters
    ----------
    sos : ndarray, shape (n_sections, 6)
        Second-order sections.
    """
    sos = np.asarray(sos)
    ntaps = 2 * len(sos) + 1
    ntaps -= min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))
    return 3 * ntaps


def sosfiltfilt_chunked(sos: np.ndarray, x: np.ndarray, *, chunk: int = DEFAULT_CHUNK,
                        out: np.ndarray | None = None) -> np.ndarray:
    """Zero-phase (forward-backward) SOS filter of a long 1-D signal, chunk by chunk.

    Gives the same result as ``scipy.signal.sosfiltfilt(sos, x)`` (odd padding, default
    pad length) to floating-point rounding, with working memory of a few chunks beyond
    ``out``.

    Parameters
    ----------
    sos : ndarray, shape (n_sections, 6)
        Second-order sections (e.g. from :func:`groanlab.signal.filters.butter_sos`).
    x : ndarray
        Input samples (1-D; a ``numpy.memmap`` is read chunk by chunk and never copied
        whole). Not modified.
    chunk : int
        Samples per chunk.
    out : ndarray, optional
        Float64 array of ``x``'s length to write the result into (may be a writable
        memory map, which keeps the process's memory at a few chunks).

    Returns
    -------
    ndarray
        The filtered signal (``out`` if given), in the unit of ``x``.

    Raises
    ------
    GroanlabError
        If ``x`` is not 1-D, is not longer than the pad length, or ``out`` does not fit.
    """
    sos = np.asarray(sos, dtype=np.float64)
    if np.ndim(x) != 1:
        raise GroanlabError(f"chunked filter: x must be 1-D, got shape {np.shape(x)}")
    n = len(x)
    edge = filtfilt_padlen(sos)
    if n <= edge:
        raise GroanlabError(f"chunked filter: signal of {n} samples is too short for this "
                            f"filter (needs more than {edge})")
    if chunk < 1:
        raise GroanlabError(f"chunked filter: chunk must be >= 1, got {chunk}")
    if out is None:
        out = np.empty(n, dtype=np.float64)
    elif out.shape != (n,) or out.dtype != np.float64:
        raise GroanlabError(f"chunked filter: out must be float64 of shape ({n},)")

    first = float(x[0])
    last = float(x[n - 1])
    left = 2.0 * first - np.asarray(x[edge:0:-1], dtype=np.float64)
    # x[n-2], ..., x[n-1-edge] (a negative slice stop would wrap round when n = edge + 1)
    right = 2.0 * last - np.asarray(x[n - 1 - edge:n - 1][::-1], dtype=np.float64)
    zi_unit = sps.sosfilt_zi(sos)

    # forward pass: left extension, the signal chunk by chunk, right extension
    _, state = sps.sosfilt(sos, left, zi=zi_unit * left[0])
    for start in range(0, n, chunk):
        stop = min(n, start + chunk)
        out[start:stop], state = sps.sosfilt(sos, np.asarray(x[start:stop], np.float64),
                                             zi=state)
    right_fwd, _ = sps.sosfilt(sos, right, zi=state)

    # backward pass from the end of the extended signal, in place on out
    _, state = sps.sosfilt(sos, right_fwd[::-1], zi=zi_unit * right_fwd[-1])
    for stop in range(n, 0, -chunk):
        start = max(0, stop - chunk)
        block, state = sps.sosfilt(sos, out[start:stop][::-1], zi=state)
        out[start:stop] = block[::-1]
    return out


def _segment_detrend(block: np.ndarray, kind: str) -> np.ndarray:
    """Detrend each row of ``block`` (segments x samples) like ``scipy.signal.detrend``."""
    if kind == "none":
        return np.array(block, dtype=np.float64)
    if kind == "constant":
        return block - block.mean(axis=1, keepdims=True)
    if kind == "linear":
        return sps.detrend(block, axis=1, type="linear")
    raise GroanlabError(f"detrend must be 'constant', 'linear' or 'none', got {kind!r}")


@functools.lru_cache(maxsize=64)
def _window(name: str, n: int) -> np.ndarray:
    """``scipy.signal.get_window(name, n)``, kept (read-only) for the next call."""
    win = sps.get_window(name, n)
    win.flags.writeable = False
    return win


def welch_chunked(x: np.ndarray, fs: float, *, nperseg: int, noverlap: int | None = None,
                  window: str = "hann", detrend: str = "constant", nfft: int | None = None,
                  block_bytes: int = WELCH_BLOCK_BYTES,
                  workers: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Welch PSD of a long signal with the segment matrix built block by block.

    Same result as ``scipy.signal.welch(x, fs, window, nperseg, noverlap, nfft,
    detrend)`` (density scaling, one-sided, mean average) to rounding.

    Parameters
    ----------
    x : ndarray
        Samples in some unit U (1-D; a memory map is read block by block).
    fs : float
        Sample rate (Hz).
    nperseg : int
        Segment length (samples), at most ``len(x)``.
    noverlap : int, optional
        Overlap between segments (samples); default ``nperseg // 2``.
    window : str
        Window name for :func:`scipy.signal.get_window`.
    detrend : {"constant", "linear", "none"}
        Per-segment detrending.
    nfft : int, optional
        FFT length (zero padding), default ``nperseg``.
    block_bytes : int
        Size of one block of segments (bytes of float64), which bounds the memory.
    workers : int, optional
        FFT threads (``scipy.fft`` ``workers``; ``-1`` = all cores).

    Returns
    -------
    f : ndarray
        Frequencies (Hz), 0 .. fs/2.
    S : ndarray
        PSD in U²/Hz.
    """
    n = len(x)
    if not 1 <= nperseg <= n:
        raise GroanlabError(f"Welch: nperseg must be between 1 and {n}, got {nperseg}")
    noverlap = nperseg // 2 if noverlap is None else int(noverlap)
    if not 0 <= noverlap < nperseg:
        raise GroanlabError(f"Welch: noverlap must be in [0, nperseg), got {noverlap}")
    nfft = nperseg if nfft is None else int(nfft)
    if nfft < nperseg:
        raise GroanlabError(f"Welch: nfft {nfft} must be >= nperseg {nperseg}")
    win = _window(window, nperseg)
    step = nperseg - noverlap
    n_seg = (n - noverlap) // step
    per_block = max(1, block_bytes // (8 * nperseg))
    total = np.zeros(nfft // 2 + 1)
    for first in range(0, n_seg, per_block):
        count = min(per_block, n_seg - first)
        start = first * step
        stop = start + (count - 1) * step + nperseg
        raw = np.asarray(x[start:stop], dtype=np.float64)
        segments = np.lib.stride_tricks.sliding_window_view(raw, nperseg)[::step]
        spec = scipy.fft.rfft(_segment_detrend(segments, detrend) * win, n=nfft, axis=1,
                              workers=workers)
        total += (spec.real**2 + spec.imag**2).sum(axis=0)
    psd = total / (n_seg * fs * float(np.sum(win**2)))
    if nfft % 2:
        psd[1:] *= 2
    else:
        psd[1:-1] *= 2
    return scipy.fft.rfftfreq(nfft, 1.0 / fs), psd
