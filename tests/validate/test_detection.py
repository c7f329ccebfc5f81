"""The stick detector's part of a stick metric's uncertainty: its resolution."""

from __future__ import annotations

import math

import numpy as np
import pytest

from groanlab.signal.phases import StickPhases
from groanlab.validate.detection import (
    EDGE_SAMPLES,
    MIN_CYCLES,
    cycle_feature,
    cycles,
    detection_uncertainty,
    motion_lag,
    segment_values,
    side_uncertainty,
)
from groanlab.validate.metrics import status

FS = 10_000.0


def phases(starts: np.ndarray, sticks: np.ndarray, fs: float = FS,
           t0: float = -0.001) -> StickPhases:
    """Stick phases starting at ``starts`` (s) lasting ``sticks`` (s), in a window from
    ``t0`` (s)."""
    intervals = np.column_stack([starts, starts + sticks])
    n = round(float(intervals[-1, 1] + 0.01 - t0) * fs)
    t = t0 + np.arange(n) / fs
    mask = np.zeros(n, dtype=bool)
    for a, b in intervals:
        mask |= (t >= a) & (t < b)
    return StickPhases(intervals=intervals, mask=mask, fs=fs, t0=t0)


def test_a_steady_detection_is_known_to_its_edges_resolution():
    period, stick = 0.01, 0.008  # 100 Hz, stick fraction 0.8
    steady = phases(np.arange(20) * period, np.full(20, stick))
    found = cycles(steady)
    assert len(found) == 19
    np.testing.assert_allclose(found.fraction, 0.8)
    # EDGE_SAMPLES per duration between two edges, a share of it per sample of the span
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
    # 19 cycles over 0.19 s: EDGE_SAMPLES of 0.1 ms over 0.19 s, on each side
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


def test_segments_of_one_detection_take_its_own_cycles():
    steady = phases(np.arange(40) * 0.01, np.full(40, 0.008))
    c = cycles(steady)
    assert len(c.within(0.0, 0.1)) == 10 and len(c.within(0.1, 0.39)) == 29
    bounds = [(0.0, 0.1), (0.1, 0.2), (0.2, 0.3), (0.3, 0.4)]
    assert segment_values("stick_fraction_difference", steady, steady, bounds) == \
        [0.0] * 4
    # the model's sticks 10 % shorter in the second half only: fraction 0.8 -> 0.72
    half = np.where(np.arange(40) < 20, 0.008, 0.0072)
    model = phases(np.arange(40) * 0.01, half)
    values = segment_values("stick_fraction_difference", steady, model, bounds)
    np.testing.assert_allclose(values, [0.0, 0.0, -0.08, -0.08], atol=1e-12)
    # relative metrics are signed: the mean stick 10 % short
    stick = segment_values("mean_stick_error", steady, model, bounds)
    np.testing.assert_allclose(stick, [0.0, 0.0, -0.1, -0.1], atol=1e-12)
    # breakaways per second: the periods are unchanged
    rate = segment_values("stick_slip_frequency_error", steady, model, bounds)
    np.testing.assert_allclose(rate, 0.0, atol=1e-12)
    assert segment_values("psd_log_spectral_distance", steady, model, bounds) == []


def test_cycle_features_over_a_segment():
    steady = phases(np.arange(20) * 0.01, np.full(20, 0.008))
    c = cycles(steady)
    assert cycle_feature(c, "fraction") == pytest.approx(0.8)
    assert cycle_feature(c, "slip_s") == pytest.approx(0.002)
    assert cycle_feature(c, "period_s") == pytest.approx(100.0)
    assert math.isnan(cycle_feature(c.within(5.0, 6.0), "fraction"))


def test_a_stick_phase_cut_by_the_window_start_is_no_cycle():
    cut = phases(np.arange(10) * 0.01, np.full(10, 0.008), t0=0.0)
    assert len(cycles(cut)) == 8
    assert float(cycles(cut).start_s[0]) == pytest.approx(0.01)


def test_segments_pair_the_same_stretch_of_a_shifted_pattern():
    # a multi-slip pattern (sticks of 8, 2 and 5 ms in 10 ms cycles), the model's the
    # same two cycles later: the segments' cycles differ, the motion does not
    sticks = np.tile([0.008, 0.002, 0.005], 20)
    measured = phases(np.arange(60) * 0.01, sticks)
    model = phases(np.arange(60) * 0.01, np.roll(sticks, 2))
    bounds = [(0.0, 0.14), (0.14, 0.28), (0.28, 0.42), (0.42, 0.56)]
    # two cycles behind is one ahead of the three-cycle pattern: the nearer shift
    assert motion_lag(measured, model, max_lag_s=0.15) == pytest.approx(-0.01, abs=1e-9)
    values = segment_values("stick_fraction_difference", measured, model, bounds)
    np.testing.assert_allclose(values, 0.0, atol=1e-9)
    # cut at the same times instead, the segments hold other parts of the pattern
    unshifted = [cycle_feature(cycles(model).within(a, b), "fraction")
                 - cycle_feature(cycles(measured).within(a, b), "fraction")
                 for a, b in bounds]
    assert max(abs(v) for v in unshifted) > 0.01
