"""Truth accelerations without stick-slip: road vibration, sine sweeps, impacts, silence.

Each function returns an acceleration in m/s^2 sampled at ``fs`` for ``n`` samples; the
random ones draw from the ``rng`` given, so a seed fixes them.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, chirp, sosfiltfilt


def road_vibration(n: int, fs: float, band_hz, rms: float, rng: np.random.Generator
                   ) -> np.ndarray:
    """Band-limited Gaussian vibration: white noise through a 4th-order Butterworth band
    pass ``band_hz`` (zero phase), scaled to ``rms`` (m/s^2)."""
    x = sosfiltfilt(butter(4, band_hz, btype="bandpass", fs=fs, output="sos"),
                    rng.standard_normal(n))
    return x * rms / np.std(x)


def sine_sweep(n: int, fs: float, f0: float, f1: float, amplitude: float) -> np.ndarray:
    """Logarithmic sine sweep from ``f0`` to ``f1`` (Hz) over the record, ``amplitude`` m/s^2."""
    t = np.arange(n) / fs
    return amplitude * chirp(t, f0, t[-1], f1, method="logarithmic")


def impacts(n: int, fs: float, times, ring_hz: float, damping_ratio: float,
            peak: float) -> np.ndarray:
    """Decaying sinusoids ``peak e^(-zeta w t) sin(w_d t)`` starting at each of ``times`` (s):
    a structure ringing at ``ring_hz`` after each knock."""
    t = np.arange(n) / fs
    w = 2 * np.pi * ring_hz
    wd = w * np.sqrt(1 - damping_ratio ** 2)
    out = np.zeros(n)
    for t0 in times:
        tau = t - t0
        on = tau >= 0
        out[on] += peak * np.exp(-damping_ratio * w * tau[on]) * np.sin(wd * tau[on])
    return out
