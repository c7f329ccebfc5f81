"""A measurement chain for the validation tests, written independently of groanlab.

What a real accelerometer channel does to the true acceleration ``a`` (m/s²), in the
order of the signal path: the mounting resonance (a second-order resonant low-pass,
natural frequency ``resonance_hz``, damping ratio ``zeta``), the converter's causal
anti-alias filter (8th-order Butterworth at ``aa_fraction · fs``), mains hum (lines at
50 and 150 Hz), white noise at a given SNR (relative to the RMS of the filtered
signal), and the export in g. Built on scipy only: none of groanlab's filters.
"""

from __future__ import annotations

import numpy as np
from scipy import signal as sps

G = 9.80665


def resonance(x: np.ndarray, fs: float, f_n: float, zeta: float) -> np.ndarray:
    """``x`` through ``w² / (s² + 2 zeta w s + w²)``, bilinear with ``w`` prewarped so
    that the digital resonance sits at ``f_n``."""
    w = 2 * fs * np.tan(np.pi * f_n / fs)
    b, a = sps.bilinear([w * w], [1.0, 2 * zeta * w, w * w], fs=fs)
    return sps.lfilter(b, a, x)


def chain(a: np.ndarray, fs: float, *, seed: int, resonance_hz: float | None = 9000.0,
          zeta: float = 0.05, aa_fraction: float = 0.45, hum=((50.0, 0.3), (150.0, 0.15)),
          snr_db: float = 25.0, in_g: bool = True) -> np.ndarray:
    """The recorded channel of the true acceleration ``a`` (m/s²) sampled at ``fs``.

    ``hum`` holds (frequency Hz, amplitude relative to the signal RMS) pairs.
    """
    rng = np.random.default_rng(seed)
    y = np.asarray(a, dtype=float)
    if resonance_hz is not None:
        y = resonance(y, fs, resonance_hz, zeta)
    y = sps.sosfilt(sps.butter(8, aa_fraction * fs, fs=fs, output="sos"), y)
    level = float(np.sqrt(np.mean((y - y.mean()) ** 2)))
    t = np.arange(y.size) / fs
    for f, amp in hum:
        y = y + amp * level * np.sqrt(2) * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    y = y + rng.normal(0.0, level * 10 ** (-snr_db / 20), y.size)
    return y / G if in_g else y
