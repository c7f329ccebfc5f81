"""What both sides go through: the hum lines kept apart from the motion's, the measured
noise floor, and the pieces r200 is judged on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from groanlab.recording import Recording, Signal
from groanlab.signal.conditioning import noise_gain
from groanlab.signal.intervals import white_noise_sigma
from groanlab.signal.phases import StickPhases
from groanlab.validate.compare import noise_floors, r200_pieces, shared_noise
from groanlab.validate.conditioning import Conditioning, without_motion_lines


def conditioning(hum_hz):
    return Conditioning(tuple(hum_hz), 1000.0, (10.0, 1000.0))


def test_a_stick_slip_series_on_mains_multiples_is_the_motions():
    # 250 Hz stick-slip beside 50 Hz mains: its harmonics are all mains multiples
    found = conditioning([50.0, 150.1, 250.03, 500.14, 750.16, 1000.3])
    kept = without_motion_lines(found, 249.89)
    assert kept.hum_hz == (50.0, 150.1)
    # a 49 Hz stick-slip is off the 50 Hz line (2 %): the hum stays hum
    assert without_motion_lines(conditioning([50.0, 100.0]), 49.0).hum_hz == (50.0, 100.0)
    # 10 Hz stick-slip: 50 Hz is its fifth harmonic, but the fundamental is no mains line
    assert without_motion_lines(conditioning([50.0, 150.0]), 10.0).hum_hz == (50.0, 150.0)
    assert without_motion_lines(conditioning([50.0]), None).hum_hz == (50.0,)


def test_the_noise_floor_is_at_most_what_the_detector_reads_in_the_relative_motion():
    fs, n = 5000.0, 20_000
    rng = np.random.default_rng(3)
    t = np.arange(n) / fs
    # a tone at 0.45 fs is not smooth at the sample rate: second differences take it in
    pad = rng.normal(0.0, 1.0, n) + 10.0 * np.sin(2 * np.pi * 0.45 * fs * t)
    disc = rng.normal(0.0, 0.5, n)
    rec = Recording([Signal("p", pad, "m/s^2", fs=fs, meta={"role": "pad_accel"}),
                     Signal("d", disc, "m/s^2", fs=fs, meta={"role": "disc_accel"})])
    assert white_noise_sigma(pad) > 5.0
    plain = noise_floors(rec)
    assert plain["disc_accel"] == pytest.approx(0.5, rel=0.03)
    assert plain["pad_accel"] == pytest.approx(white_noise_sigma(pad))
    # the detector's sigma of the relative acceleration (noise 1.118 before its
    # smoothing at 750 Hz) bounds the sum of the channels' variances: the disc keeps its
    # 0.5, the pad gets what is left, its true sigma of 1
    rel = float(np.hypot(1.0, 0.5))
    stick = StickPhases(intervals=np.empty((0, 2)), mask=np.zeros(n, dtype=bool), fs=fs,
                        t0=0.0, noise=rel * noise_gain(fs, 750.0), lowpass_hz=750.0)
    bounded = noise_floors(rec, stick)
    assert bounded["disc_accel"] == plain["disc_accel"]
    assert bounded["pad_accel"] == pytest.approx(np.sqrt(rel**2 - plain["disc_accel"] ** 2))
    assert bounded["pad_accel"] == pytest.approx(1.0, rel=0.03)


def test_channels_share_the_relative_noise_when_both_estimates_exceed_it():
    # both second-difference estimates inflated (ringing after the jumps on both):
    # each channel gets half the variance the detector reads in their difference
    shared = shared_noise({"pad_accel": 2.5, "disc_accel": 2.5}, 1.4)
    assert shared == pytest.approx({"pad_accel": 1.4 / np.sqrt(2), "disc_accel": 1.4 / np.sqrt(2)})
    # within the bound, each keeps its estimate; without a bound as well
    assert shared_noise({"pad_accel": 0.3, "disc_accel": 0.4}, 1.0) == {"pad_accel": 0.3,
                                                                       "disc_accel": 0.4}
    assert shared_noise({"pad_accel": 3.0}, math.inf) == {"pad_accel": 3.0}
    assert shared_noise({"pad_accel": 3.0}, 1.0) == {"pad_accel": 1.0}


@pytest.mark.parametrize(("seconds", "segments", "pieces"), [
    (0.5, 4, 0),    # one period of the 2 Hz high-pass: no second piece to judge by
    (0.4, 1, 0),    # shorter than the period: r200 is its few lowest bins
    (0.5, 1, 1),    # uncertainties switched off: one piece is enough
    (1.0, 4, 2),    # two pieces of 0.5 s instead of four of 0.25 s
    (2.0, 4, 4),
    (6.0, 4, 4),
])
def test_r200_is_judged_on_pieces_one_highpass_period_long(seconds, segments, pieces):
    fs = 10_000.0
    assert r200_pieces(round(seconds * fs), fs, 2.0, segments) == pieces
