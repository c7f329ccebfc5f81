"""Zero-phase Butterworth filters, detrending and drift-controlled integration.

All functions take a 1-D float array ``x`` sampled at ``fs`` Hz and return a new array.
"""

from __future__ import annotations

import numpy as np
from scipy import signal as sps
from scipy.integrate import cumulative_trapezoid

from groanlab._util.limits import check_samples
from groanlab.errors import GroanlabError
from groanlab.signal.streaming import filtfilt_padlen, sosfiltfilt_chunked


def fill_nonfinite(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``x`` with its NaN/inf samples replaced by linear interpolation over time ``t`` (s).

    Runs at the ends take the nearest finite value. ``x`` is returned unchanged (not
    copied) when every sample is finite; at least one must be.
    """
    x = np.asarray(x, dtype=np.float64)
    finite = np.isfinite(x)
    if finite.all():
        return x
    if not finite.any():
        raise GroanlabError("no finite sample to interpolate from")
    return np.interp(t, t[finite], x[finite])


#: Lowest cutoff, relative to fs/2, of a Butterworth filter in float64 second-order
#: sections (below it the sections' poles round onto the unit circle).
MIN_RELATIVE_CUTOFF = 1e-7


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
    if not np.isfinite(fs) or fs <= 0:
        raise GroanlabError(f"{kind}: sample rate must be a positive number, got {fs}")
    edges = np.atleast_1d(np.asarray(cutoff, dtype=float))
    nyq = fs / 2
    if not np.all(np.isfinite(edges)) or np.any(edges <= 0) or np.any(edges >= nyq):
        raise GroanlabError(f"{kind} cutoff {cutoff} Hz must lie between 0 and fs/2 = {nyq:g} Hz")
    if np.any(edges < MIN_RELATIVE_CUTOFF * nyq):
        raise GroanlabError(f"{kind} cutoff {cutoff} Hz is below {MIN_RELATIVE_CUTOFF:g} x "
                            f"fs/2 = {MIN_RELATIVE_CUTOFF * nyq:g} Hz: no stable digital "
                            "filter (is the sample rate right?)")
    if order < 1:
        raise GroanlabError(f"filter order must be >= 1, got {order}")
    return sps.butter(order, edges if edges.size > 1 else edges[0], btype=kind, fs=fs,
                      output="sos")


def _filtfilt(x: np.ndarray, sos: np.ndarray, what: str) -> np.ndarray:
    """Zero-phase ``sos`` filter of ``x``: ``scipy.signal.sosfiltfilt`` to rounding.

    Runs chunk by chunk (:func:`~groanlab.signal.streaming.sosfiltfilt_chunked`), which
    needs less memory than scipy and is faster on long signals.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1:
        raise GroanlabError(f"{what}: signal must be 1-D, got shape {x.shape}")
    padlen = filtfilt_padlen(sos)
    if x.size <= padlen:
        raise GroanlabError(
            f"{what}: signal of {x.size} samples is too short for this filter "
            f"(needs more than {padlen})"
        )
    if not np.all(np.isfinite(x)):
        raise GroanlabError(f"{what}: signal contains NaN or infinite samples")
    return sosfiltfilt_chunked(sos, x)


#: Edge treatments of :func:`highpass`: scipy's short odd extension, or a long mirror.
EDGES = ("odd", "mirror")

#: Length of the mirror extension in periods of the cutoff (transients decay in it).
MIRROR_PERIODS = 3.0


def highpass(x: np.ndarray, fs: float, cutoff: float, *, order: int = 4,
             edges: str = "odd") -> np.ndarray:
    """Zero-phase Butterworth high-pass of ``x`` (sampled at ``fs`` Hz) at ``cutoff`` Hz.

    Parameters
    ----------
    x : ndarray
        Samples.
    fs : float
        Sample rate (Hz).
    cutoff : float
        -3 dB frequency (Hz) of each pass (the zero-phase response is -6 dB there).
    order : int
        Butterworth order.
    edges : {"odd", "mirror"}
        ``"odd"``: ``scipy.signal.sosfiltfilt``'s padding (a short odd extension about
        the end samples), exact to rounding. ``"mirror"``: the signal is first extended
        by its mirror image over ``MIRROR_PERIODS / cutoff`` seconds at each end, which
        keeps the local level, so an end sample far from the local mean (a recording
        cut in the middle of a slip) does not start a transient that lasts ~1/cutoff.
    """
    sos = butter_sos("highpass", fs, cutoff, order=order)
    if edges == "odd":
        return _filtfilt(x, sos, "highpass")
    if edges != "mirror":
        raise GroanlabError(f"highpass edges must be one of {EDGES}, got {edges!r}")
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1 or x.size < 2:
        raise GroanlabError(f"highpass: need a 1-D signal of at least 2 samples, got {x.shape}")
    n_pad = int(check_samples(np.ceil(MIRROR_PERIODS * fs / cutoff) * 2 + x.size,
                              f"high-pass at {cutoff:g} Hz of samples at {fs:g} Hz "
                              f"(mirrored over {MIRROR_PERIODS:g} periods)") - x.size) // 2
    padded = np.pad(x, n_pad, mode="reflect")  # repeated reflections when x is shorter
    return _filtfilt(padded, sos, "highpass")[n_pad:n_pad + x.size]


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
              order: int = 4, edges: str = "odd") -> np.ndarray:
    """Time integral of ``x`` (trapezoidal, starting at 0), with optional drift control.

    With ``highpass_hz`` the integral is made usable for measured accelerations, whose
    offset turns into a ramp and whose slow drift into a wander: the least-squares line
    is removed (which takes out the integration constant and the whole ramp of a
    constant offset exactly) and then a zero-phase Butterworth high-pass removes what
    is left of the drift. Removing the line first leaves the high-pass less to do, so
    its edge transients are smaller than those of a high-pass alone
    (``tests/signal/test_filters.py`` measures both on a signal with offset and drift).

    Parameters
    ----------
    x : ndarray
        Samples (e.g. acceleration in m/s²).
    fs : float
        Sample rate (Hz).
    highpass_hz : float, optional
        Zero-phase high-pass cutoff (Hz) applied after integrating and detrending.
    order : int
        Butterworth order of that high-pass.
    edges : {"odd", "mirror"}
        Edge treatment of the high-pass (see :func:`highpass`).

    Returns
    -------
    ndarray
        The integral, in the unit of ``x`` times seconds.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1 or x.size < 2:
        raise GroanlabError(f"integrate: need a 1-D signal of at least 2 samples, got {x.shape}")
    y = cumulative_trapezoid(x, dx=1.0 / fs, initial=0.0)
    if highpass_hz:
        y = highpass(sps.detrend(y, type="linear"), fs, highpass_hz, order=order,
                     edges=edges)
    return y


def integrate_twice(x: np.ndarray, fs: float, *, highpass_hz: float, order: int = 4,
                    edges: str = "mirror") -> np.ndarray:
    """Double time integral with drift control after each integration.

    Acceleration (m/s²) -> displacement (m), the way docs/design.md "Features" defines the
    pad displacement: :func:`integrate` with ``highpass_hz`` applied twice.
    """
    once = integrate(x, fs, highpass_hz=highpass_hz, order=order, edges=edges)
    return integrate(once, fs, highpass_hz=highpass_hz, order=order, edges=edges)
