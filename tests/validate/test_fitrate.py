"""The fit's sample rate: decimated as far as the spectral band and the cycles allow."""

from __future__ import annotations

import math

import numpy as np
import pytest

from groanlab.recording import Recording, Signal
from groanlab.validate.fitrate import (
    MIN_SAMPLES,
    SAMPLES_PER_CYCLE,
    decimated,
    decimation_factor,
)


def test_the_factor_keeps_the_band_below_the_anti_alias_region_and_the_cycles_sampled():
    # 25.6 kHz, band top 1 kHz, 10 Hz stick-slip: the band needs 2.5 kHz -> factor 10
    assert decimation_factor(25_600.0, 153_601, 1000.0, 10.0) == 10
    # 200 Hz stick-slip needs SAMPLES_PER_CYCLE x 200 Hz = 16 kHz: no integer factor > 1
    assert SAMPLES_PER_CYCLE * 200.0 > 25_600.0 / 2
    assert decimation_factor(25_600.0, 153_601, 1000.0, 200.0) == 1
    # 60 Hz at 51.2 kHz: 4.8 kHz needed -> factor 10
    assert decimation_factor(51_200.0, 102_401, 1000.0, 60.0) == 10
    # a short window keeps MIN_SAMPLES samples
    assert decimation_factor(25_600.0, 3 * MIN_SAMPLES, 1000.0, 10.0) == 3
    # no stick-slip frequency: the recording's rate
    assert decimation_factor(25_600.0, 153_601, 1000.0, math.nan) == 1


def test_decimation_keeps_a_tone_in_the_band_and_removes_one_above_the_new_nyquist():
    fs, q = 25_600.0, 10
    t = np.arange(int(2 * fs)) / fs
    inside = np.sin(2 * np.pi * 400.0 * t)           # kept: amplitude 1
    above = 0.5 * np.sin(2 * np.pi * 2_000.0 * t)    # above fs / (2 q) = 1280 Hz: removed
    rec = Recording([Signal("pad", inside + above, "m/s^2", fs=fs, t0=0.25,
                            meta={"role": "pad_accel"}),
                     Signal("p", np.full(t.size, 1e5), "Pa", fs=fs, t0=0.25,
                            meta={"role": "brake_pressure"})])
    out = decimated(rec, q)
    pad = out.by_role("pad_accel")
    assert pad.rate == pytest.approx(fs / q) and pad.t0 == 0.25
    assert pad.n == math.ceil(t.size / q)
    core = pad.values[100:-100]
    expected = np.sin(2 * np.pi * 400.0 * pad.t[100:-100])
    # the remaining error is the FIR's pass-band ripple and the alias of the 2 kHz tone
    assert np.max(np.abs(core - expected)) < 0.01
    assert out.by_role("brake_pressure").n == t.size  # other channels are left alone
    assert decimated(rec, 1) is rec
