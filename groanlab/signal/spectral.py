"""Spectral analysis: Welch PSD and spectral features.

All functions take 1-D float arrays and the sample rate ``fs`` in Hz.
"""

from __future__ import annotations

import numpy as np
from scipy import signal as sps

from groanlab.errors import GroanlabError


def welch_psd(x: np.ndarray, fs: float, *, nperseg: int | None = None,
              window: str = "hann", detrend: str = "constant") -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch power spectral density.

    Parameters
    ----------
    x : ndarray
        Samples in some unit U.
    fs : float
        Sample rate (Hz).
    nperseg : int, optional
        Segment length (samples); default ``min(len(x), 2**ceil(log2(fs)))`` (about 1 Hz
        resolution).
    window : str
        Window name for :func:`scipy.signal.get_window`.
    detrend : str
        Per-segment detrending (``"constant"``, ``"linear"`` or ``"none"``).

    Returns
    -------
    f : ndarray
        Frequencies (Hz), 0 .. fs/2.
    S : ndarray
        PSD in U²/Hz.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.size < 8:
        raise GroanlabError(f"PSD needs at least 8 samples, got {x.size}")
    if nperseg is None:
        nperseg = int(min(x.size, 2 ** int(np.ceil(np.log2(max(fs, 8.0))))))
    f, S = sps.welch(x, fs=fs, nperseg=min(nperseg, x.size), window=window,
                     detrend=False if detrend == "none" else detrend)
    return f, S
