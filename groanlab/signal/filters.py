"""Zero-phase Butterworth filters, detrending and drift-controlled integration.

All functions take a 1-D float array ``x`` sampled at ``fs`` Hz and return a new array.
"""

from __future__ import annotations

import numpy as np
from scipy import signal as sps
from scipy.integrate import cumulative_trapezoid

from groanlab.errors import GroanlabError


def butter_sos(kind: str, fs: float, cutoff: float | tuple[float, float], *,
               order: int = 4) -> np.ndarray:
    """Second-order sections of a digital Butterworth filter.

    Parameters
    ----------
    kind : {"highpass", "lowpass", "bandpass"}
        Filter type.
    fs : float
        Sample rate (Hz).
    cutoff : float or (float, float)
        -3 dB frequency (Hz), or the band edges for ``"bandpass"``.
    order : int
        Filter order (the zero-phase response is squared, i.e. twice the roll-off).
    """
    edges = np.atleast_1d(np.asarray(cutoff, dtype=float))
    nyq = fs / 2
    if np.any(edges <= 0) or np.any(edges >= nyq):
        raise GroanlabError(f"{kind} cutoff {cutoff} Hz must lie between 0 and fs/2 = {nyq:g} Hz")
    if order < 1:
        raise GroanlabError(f"filter order must be >= 1, got {order}")
    return sps.butter(order, edges if edges.size > 1 else edges[0], btype=kind, fs=fs,
                      output="sos")


def _filtfilt(x: np.ndarray, sos: np.ndarray, what: str) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    padlen = 3 * (2 * len(sos) + 1)
    if x.size <= padlen:
        raise GroanlabError(
            f"{what}: signal of {x.size} samples is too short for this filter "
            f"(needs more than {padlen})"
        )
    return sps.sosfiltfilt(sos, x)


def highpass(x: np.ndarray, fs: float, cutoff: float, *, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth high-pass of ``x`` (sampled at ``fs`` Hz) at ``cutoff`` Hz."""
    return _filtfilt(x, butter_sos("highpass", fs, cutoff, order=order), "highpass")


def lowpass(x: np.ndarray, fs: float, cutoff: float, *, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass of ``x`` (sampled at ``fs`` Hz) at ``cutoff`` Hz."""
    return _filtfilt(x, butter_sos("lowpass", fs, cutoff, order=order), "lowpass")


def bandpass(x: np.ndarray, fs: float, low: float, high: float, *, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth band-pass of ``x`` between ``low`` and ``high`` Hz."""
    if not low < high:
        raise GroanlabError(f"bandpass: low edge {low} Hz must be below high edge {high} Hz")
    return _filtfilt(x, butter_sos("bandpass", fs, (low, high), order=order), "bandpass")


def detrend(x: np.ndarray, *, kind: str = "linear") -> np.ndarray:
    """Remove the mean (``kind="constant"``) or a least-squares straight line (``"linear"``)."""
    if kind not in ("linear", "constant"):
        raise GroanlabError(f"detrend kind must be 'linear' or 'constant', got {kind!r}")
    return sps.detrend(np.asarray(x, dtype=np.float64), type=kind)


def integrate(x: np.ndarray, fs: float, *, highpass_hz: float | None = None,
              order: int = 4) -> np.ndarray:
    """Time integral of ``x`` (trapezoidal, starting at 0), with optional drift removal.

    Parameters
    ----------
    x : ndarray
        Samples (e.g. acceleration in m/s²).
    fs : float
        Sample rate (Hz).
    highpass_hz : float, optional
        Zero-phase high-pass cutoff (Hz) applied after integrating, which removes the
        drift that an offset in ``x`` turns into a ramp.
    order : int
        Butterworth order of that high-pass.

    Returns
    -------
    ndarray
        The integral, in the unit of ``x`` times seconds.
    """
    y = cumulative_trapezoid(np.asarray(x, dtype=np.float64), dx=1.0 / fs, initial=0.0)
    if highpass_hz:
        y = highpass(y, fs, highpass_hz, order=order)
    return y
