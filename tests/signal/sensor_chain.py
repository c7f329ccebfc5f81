"""A measurement chain for the analytic rig generator (shares no groanlab code).

What an accelerometer and a logger make of a true acceleration: a mounting resonance
(second-order, ``f_n``, ``Q``), a causal anti-alias filter (8th-order Butterworth at
0.4 fs), mains hum (50 Hz and 150 Hz), white noise at a stated SNR (RMS of the true
signal over the noise RMS, in dB) and a clock error (the logger's rate differs from the
stated one). Built on scipy only.
"""

from __future__ import annotations

import numpy as np
from rig_generator import pad_motion
from scipy import optimize
from scipy import signal as sps


def resonance(x: np.ndarray, fs: float, f_n: float, q: float) -> np.ndarray:
    """Base-excited accelerometer: ``w² / (s² + s w / Q + w²)``, bilinear, causal."""
    if f_n >= fs / 2:
        return np.asarray(x, dtype=np.float64)
    w = 2 * fs * np.tan(np.pi * f_n / fs)  # pre-warped: the resonance lands on f_n
    b, a = sps.bilinear([w * w], [1.0, w / q, w * w], fs=fs)
    return sps.lfilter(b, a, x)


def chain(x: np.ndarray, fs: float, *, f_n: float = 9000.0, q: float = 15.0,
          snr_db: float = 25.0, hum: float = 0.3, seed: int = 0) -> np.ndarray:
    """``x`` (m/s²) as a sensor and logger would record it (m/s²).

    ``hum`` is the hum amplitude (50 Hz; 150 Hz at half of it) as a share of the RMS of
    ``x``.
    """
    rng = np.random.default_rng(seed)
    y = resonance(x, fs, f_n, q)
    sos = sps.butter(8, 0.4 * fs, fs=fs, output="sos")
    y = sps.sosfilt(sos, y)
    rms = float(np.sqrt(np.mean(x**2)))
    t = np.arange(x.size) / fs
    y = y + hum * rms * (np.sin(2 * np.pi * 50 * t + 0.3) + 0.5 * np.sin(2 * np.pi * 150 * t))
    return y + rng.normal(0.0, rms / 10 ** (snr_db / 20), x.size)


def _slip_rate(w: float, t_stick: float) -> float:
    return (2 * np.pi - 2 * np.arctan(w * t_stick / 2)) / w


def stick_slip(*, f_ss: float, stick_fraction: float, duration: float, fs: float,
               clock_error: float = 2e-4, spread: float = 0.0, seed: int = 0, **chain_kw):
    """A Coulomb stick-slip pad acceleration of given frequency and stick fraction, through
    :func:`chain`; returns ``(recorded pad, true stick mask, true breakaways s)``.

    The true signal is generated at ``fs (1 + clock_error)`` and labelled ``fs``: times
    are those the logger writes. ``spread`` widens the static friction per cycle.
    """
    period = 1.0 / f_ss
    t_stick = stick_fraction * period
    w = optimize.brentq(lambda w: _slip_rate(w, t_stick) - (period - t_stick), 1.0, 1e7)
    v_b, mu_k = 0.01, 0.4
    d = v_b * t_stick / 2
    k = w * w  # m = 1 kg
    normal = d * k / 0.1
    mu_s = mu_k + 0.1
    fs_true = fs * (1 + clock_error)
    _t, acc, stick, breaks, _ = pad_motion(
        duration=duration, fs=fs_true, m=1.0, k=k, normal_force=normal, mu_k=mu_k,
        mu_s=(mu_s * (1 - spread), mu_s * (1 + spread)), v_b=v_b, t_first=0.5 * period,
        seed=seed)
    return chain(acc, fs, seed=seed + 1, **chain_kw), stick, breaks * (1 + clock_error)


def _recorded(x: np.ndarray, fs: float, seed: int, hum_rms: float, **chain_kw):
    """``x`` through :func:`chain` with hum of an absolute RMS (m/s²)."""
    rms = float(np.sqrt(np.mean(x**2))) or 1.0
    return chain(x, fs, seed=seed, hum=hum_rms / rms, **chain_kw)


def road_vibration(*, fs: float, duration: float, band=(5.0, 60.0), rms: float = 5.0,
                   seed: int = 0, hum_rms: float = 0.5, **chain_kw) -> np.ndarray:
    """Band-limited Gaussian vibration (a car body on a road), recorded."""
    rng = np.random.default_rng(seed)
    sos = sps.butter(4, band, btype="bandpass", fs=fs, output="sos")
    x = sps.sosfilt(sos, rng.standard_normal(round(duration * fs)))
    return _recorded(x * rms / np.std(x), fs, seed + 1, hum_rms, **chain_kw)


def sine_sweep(*, fs: float, duration: float, f_lo: float = 10.0, f_hi: float = 500.0,
               amplitude: float = 5.0, seed: int = 0, hum_rms: float = 0.5,
               **chain_kw) -> np.ndarray:
    """A logarithmic sine sweep (a shaker), recorded."""
    t = np.arange(round(duration * fs)) / fs
    x = amplitude * sps.chirp(t, f_lo, duration, f_hi, method="logarithmic")
    return _recorded(x, fs, seed, hum_rms, **chain_kw)


def impacts(*, fs: float, duration: float, rate: float = 6.0, f_ring: float = 180.0,
            tau: float = 0.01, amplitude: float = 20.0, seed: int = 0,
            hum_rms: float = 0.5, **chain_kw) -> np.ndarray:
    """Decaying ringing after impacts at about ``rate`` per second, recorded."""
    rng = np.random.default_rng(seed)
    n = round(duration * fs)
    x = np.zeros(n)
    t_hit = 0.05
    while t_hit < duration:
        k = round(t_hit * fs)
        tt = np.arange(n - k) / fs
        x[k:] += amplitude * rng.uniform(0.5, 1.0) * np.exp(-tt / tau) * np.sin(
            2 * np.pi * f_ring * tt)
        t_hit += rng.uniform(0.6, 1.4) / rate
    return _recorded(x, fs, seed + 1, hum_rms, **chain_kw)


def sliding(*, fs: float, duration: float, f_vib: float = 80.0, amplitude: float = 3.0,
            seed: int = 0, hum_rms: float = 0.5, **chain_kw) -> np.ndarray:
    """Steady sliding: a friction-excited vibration of wandering amplitude, recorded."""
    rng = np.random.default_rng(seed)
    n = round(duration * fs)
    t = np.arange(n) / fs
    sos = sps.butter(2, 2.0, fs=fs, output="sos")
    wander = 1.0 + 0.3 * sps.sosfilt(sos, rng.standard_normal(n)) / 0.05
    x = amplitude * wander * np.sin(2 * np.pi * f_vib * t + rng.uniform(0, 6))
    return _recorded(x, fs, seed + 1, hum_rms, **chain_kw)


def quiet(*, fs: float, duration: float, hum_rms: float = 0.5, seed: int = 0,
          noise_rms: float = 0.05) -> np.ndarray:
    """Hum and noise only (no motion), recorded."""
    rng = np.random.default_rng(seed)
    n = round(duration * fs)
    t = np.arange(n) / fs
    hum = hum_rms * np.sqrt(2) * (np.sin(2 * np.pi * 50 * t) + 0.5 * np.sin(2 * np.pi * 150 * t))
    return hum + rng.normal(0, noise_rms, n)
