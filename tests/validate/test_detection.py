"""The stick detector's part of a stick metric's uncertainty: its resolution."""

from __future__ import annotations

import math

import numpy as np
import pytest

from groanlab.signal.phases import StickPhases
from groanlab.validate.detection import (
    EDGE_SAMPLES,
    MIN_CYCLES,
    cycles,
    detection_uncertainty,
    side_uncertainty,
)
from groanlab.validate.metrics import status

FS = 10_000.0


def phases(starts: np.ndarray, sticks: np.ndarray, fs: float = FS) -> StickPhases:
    """Stick phases starting at ``starts`` (s) lasting ``sticks`` (s)."""
    intervals = np.column_stack([starts, starts + sticks])
    n = round(float(intervals[-1, 1] + 0.01) * fs)
    t = np.arange(n) / fs
    mask = np.zeros(n, dtype=bool)
    for a, b in intervals:
        mask |= (t >= a) & (t < b)
    return StickPhases(intervals=intervals, mask=mask, fs=fs, t0=0.0)


def test_a_steady_detection_is_known_to_its_edges_within_a_sample():
    period, stick = 0.01, 0.008  # 100 Hz, stick fraction 0.8
    steady = phases(np.arange(20) * period, np.full(20, stick))
    found = cycles(steady)
    assert len(found) == 19
    np.testing.assert_allclose(found.fraction, 0.8)
    # two edges, each uniform within one sample: sqrt(2/12) samples per duration
    assert EDGE_SAMPLES == pytest.approx(math.sqrt(2) / math.sqrt(12))
    # over the 100-sample period, the 80-sample stick and the 20-sample slip
    assert side_uncertainty(found, "fraction") == pytest.approx(EDGE_SAMPLES / 100)
    assert side_uncertainty(found, "stick_s") == pytest.approx(EDGE_SAMPLES / 80)
    assert side_uncertainty(found, "slip_s") == pytest.approx(EDGE_SAMPLES / 20)
    # both sides alike: quadrature
    u = detection_uncertainty("stick_fraction_difference", steady, steady)
    assert u == pytest.approx(math.sqrt(2) * EDGE_SAMPLES / 100)


def test_a_multi_slip_pattern_is_the_motions_spread_not_the_detectors():
    period = 0.01
    # a two-mass cycle: stick phases of 8 and 4 ms alternate, the same on both sides
    sticks = np.where(np.arange(20) % 2 == 0, 0.008, 0.004)
    pattern = phases(np.arange(20) * period, sticks)
    assert float(np.std(cycles(pattern).fraction, ddof=1)) == pytest.approx(0.2, rel=0.03)
    u = detection_uncertainty("stick_fraction_difference", pattern, pattern)
    # the resolution only: a spread of 0.2 over 19 cycles (0.046) would leave a
    # difference of 0.02 between two detections of the same pattern undecided
    assert u == pytest.approx(math.sqrt(2) * EDGE_SAMPLES / 100)
    assert status("stick_fraction_difference", 0.02, u, 0.05) == "pass"
    assert status("stick_fraction_difference", 0.12, u, 0.05) == "fail"


def test_the_breakaway_rate_is_known_to_its_end_points():
    steady = phases(np.arange(20) * 0.01, np.full(20, 0.008))
    # 19 cycles over 0.19 s: sqrt(2/12) samples of 0.1 ms over 0.19 s, on each side
    expected = math.sqrt(2) * (EDGE_SAMPLES / FS / 0.19)
    assert detection_uncertainty("stick_slip_frequency_error", steady, steady) == \
        pytest.approx(expected)


def test_relative_metrics_scale_by_the_ratio_and_other_metrics_get_none():
    steady = phases(np.arange(20) * 0.01, np.full(20, 0.008))
    one = detection_uncertainty("mean_slip_error", steady, steady)
    assert detection_uncertainty("mean_slip_error", steady, steady, ratio=2.0) == \
        pytest.approx(2 * one)
    assert detection_uncertainty("psd_log_spectral_distance", steady, steady) == 0.0


def test_too_few_cycles_leave_the_feature_unknown():
    few = phases(np.arange(MIN_CYCLES) * 0.01, np.full(MIN_CYCLES, 0.008))
    assert len(cycles(few)) == MIN_CYCLES - 1
    assert side_uncertainty(cycles(few), "fraction") == math.inf
    assert detection_uncertainty("stick_fraction_difference", few, few) == math.inf
    assert cycles(None) is None
