"""groanlab.signal.conditioning: hum tones fitted on the stick samples of a gated record."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.signal.conditioning import hum_tones

FS = 25600.0


def _gated(seconds: float = 1.0, *, cycle_hz: float = 35.0, stick_share: float = 0.4,
           hum_amp: float = 0.3, noise: float = 1.3, seed: int = 3):
    """A 50 Hz hum of ``hum_amp`` and white noise of ``noise`` everywhere, a strong motion
    (sawtooth slips) outside the stick phases, which repeat at ``cycle_hz``."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds * FS)) / FS
    phase = (t * cycle_hz) % 1.0
    stick = phase < stick_share
    motion = np.where(stick, 0.0, 20.0 * np.sin(2 * np.pi * (phase - stick_share)
                                                / (1 - stick_share)))
    hum = hum_amp * np.cos(2 * np.pi * 50.0 * t + 0.7)
    return motion + hum + noise * rng.standard_normal(t.size), stick, t


def test_a_hum_tone_is_fitted_on_gated_samples_without_ghost_tones():
    """Gated at 35 Hz, a 50 Hz tone has a component at 50 + 2 x 35 = 120 Hz, a 60 Hz
    multiple: the 50 Hz tone keeps its amplitude and no 120 Hz line is taken for hum."""
    x, stick, _ = _gated(hum_amp=2.0, noise=0.2)
    tones = hum_tones(x, FS, stick, 0.2, cycle_hz=35.0)
    freqs = [f for f, _, _ in tones]
    assert freqs and abs(freqs[0] - 50.0) < 0.05
    amp = np.hypot(tones[0][1], tones[0][2])
    assert amp == pytest.approx(2.0, rel=0.02)
    assert not any(abs(f - 120.0) < 2.0 for f in freqs)


def test_the_detection_noise_is_read_in_the_quietest_stretches():
    """White noise of sigma 1 everywhere, and in 70 % of each 190 Hz cycle a ringing at
    0.4 fs (an anti-alias filter's) of amplitude 6 that the detection smoothing removes:
    second differences read the ringing, the quiet stretches of the smoothed signal
    only the noise."""
    from groanlab.signal.conditioning import lowpass, quiet_noise_sigma
    from groanlab.signal.intervals import white_noise_sigma

    fs, cutoff = 5000.0, 500.0
    rng = np.random.default_rng(7)
    t = np.arange(2**15) / fs
    ringing = 6.0 * np.sin(2 * np.pi * 0.4 * fs * t) * ((t * 190.0) % 1.0 < 0.7)
    x = rng.standard_normal(t.size) + ringing
    assert white_noise_sigma(x) > 3.0
    gain = np.std(lowpass(rng.standard_normal(t.size), fs, cutoff))
    # (the ringing switched on and off leaks sidebands into the detection band: 1.13)
    assert quiet_noise_sigma(lowpass(x, fs, cutoff), fs, cutoff) / gain == \
        pytest.approx(1.0, rel=0.2)
    noise = rng.standard_normal(t.size)  # plain noise reads as itself
    assert quiet_noise_sigma(lowpass(noise, fs, cutoff), fs, cutoff) / gain == \
        pytest.approx(1.0, rel=0.1)
