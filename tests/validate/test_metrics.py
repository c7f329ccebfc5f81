"""Fit metrics against answers known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from groanlab.errors import GroanlabError
from groanlab.signal.spectral import welch_psd
from groanlab.validate import metrics as m


def test_relative_error_and_difference():
    assert m.relative_error(105.0, 100.0) == pytest.approx(0.05)
    assert m.relative_error(0.0, 0.0) == 0.0
    assert m.relative_error(1.0, 0.0) == math.inf
    assert math.isnan(m.relative_error(math.nan, 1.0))
    assert m.difference(0.3, 0.5) == pytest.approx(-0.2)


def test_rms_ratio_of_sines_is_amplitude_ratio():
    t = np.arange(10_000) / 1000.0
    a = 3.0 * np.sin(2 * np.pi * 7 * t)
    b = 1.5 * np.sin(2 * np.pi * 7 * t + 0.4)
    assert m.rms(a) == pytest.approx(3.0 / math.sqrt(2), rel=1e-3)
    assert m.rms_ratio(a, b) == pytest.approx(2.0, rel=1e-3)


def test_log_spectral_distance_of_a_doubled_signal_is_6_dB():
    rng = np.random.default_rng(1)
    x = rng.normal(size=20_000)
    f, s1 = welch_psd(x, 1000.0)
    _, s2 = welch_psd(2 * x, 1000.0)
    assert m.log_spectral_distance(f, s2, s1, band=(10, 400)) == pytest.approx(
        20 * math.log10(2), rel=1e-9)
    assert m.log_spectral_distance(f, s1, s1, band=(10, 400)) == 0.0
    with pytest.raises(GroanlabError, match="no frequency bin"):
        m.log_spectral_distance(f, s1, s1, band=(600, 700))


def test_mean_cycle_recovers_a_sawtooth_and_shape_distance():
    period, n_cycles = 50, 8
    saw = np.tile(np.linspace(0, 1, period, endpoint=False), n_cycles)
    starts = np.arange(0, period * n_cycles, period)
    c = m.mean_cycle(saw, starts, n_phase=25)
    np.testing.assert_allclose(c, np.arange(25) / 25, atol=1e-12)
    # scaled and offset: same shape; inverted: distance exactly 2
    c2 = m.mean_cycle(5 * saw - 3, starts, n_phase=25)
    assert m.cycle_shape_distance(c2, c) == pytest.approx(0.0, abs=1e-12)
    assert m.cycle_shape_distance(-c, c) == pytest.approx(2.0)
    assert np.isnan(m.mean_cycle(saw, [3], n_phase=4)).all()
    assert math.isnan(m.cycle_shape_distance(np.full(4, np.nan), np.zeros(4)))


def test_alignment_finds_the_lag_and_nrmse_measures_the_noise():
    rng = np.random.default_rng(3)
    x = np.convolve(rng.normal(size=4100), np.hanning(25), mode="valid")[:4000]
    ref = x[1000:1500]
    assert m.best_lag(ref, x, max_lag=1200) == 1000
    assert m.aligned_nrmse(x[137:], ref, max_lag=1200) == pytest.approx(0.0, abs=1e-12)
    sigma = 0.1 * m.rms(ref)
    noisy = x + rng.normal(0, sigma, x.size)
    assert m.aligned_nrmse(noisy, ref, max_lag=1200) == pytest.approx(0.1, rel=0.15)


def test_standard_error_and_segments():
    assert m.standard_error([1.0, 2.0, 3.0, 4.0]) == pytest.approx(
        np.std([1, 2, 3, 4], ddof=1) / 2)
    assert math.isnan(m.standard_error([1.0]))
    assert m.segment_bounds(0.0, 4.0, 4) == [(0, 1), (1, 2), (2, 3), (3, 4)]


def test_pass_rules():
    assert m.passes("rms_ratio_pad_accel", 1.2, 0.3)
    assert not m.passes("rms_ratio_pad_accel", 0.6, 0.3)
    assert m.passes("stick_fraction_difference", -0.04, 0.05)
    assert not m.passes("stick_slip_frequency_error", math.nan, 0.05)
    assert not m.passes("stick_slip_frequency_error", math.inf, 0.05)


def test_docs_list_every_metric_with_its_default_tolerance():
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "validation-spec.md").read_text()
    rows = {line.split("|")[1].strip().strip("`"): line for line in doc.splitlines()
            if line.startswith("| `")}
    for name, definition in m.METRICS.items():
        assert name in rows, f"docs/validation-spec.md lacks metric {name}"
        cells = [c.strip() for c in rows[name].split("|")]
        assert f"{definition.tolerance:g}" in cells, name
        assert definition.unit in cells, name


@pytest.mark.parametrize(("name", "value", "u", "tol", "expected"), [
    ("stick_fraction_difference", 0.01, 0.01, 0.05, "pass"),       # 0.01 + 0.02 <= 0.05
    ("stick_fraction_difference", -0.03, 0.01, 0.05, "pass"),      # 0.03 + 0.02 <= 0.05
    ("stick_fraction_difference", 0.04, 0.01, 0.05, "undecided"),  # 0.06 > 0.05 >= 0.02
    ("stick_fraction_difference", 0.08, 0.01, 0.05, "fail"),       # 0.06 > 0.05
    ("stick_fraction_difference", 0.08, 0.19, 0.05, "undecided"),  # the case
    ("rms_ratio_pad_accel", 1.25, 0.01, 0.3, "pass"),              # |v - 1| = 0.25
    ("rms_ratio_pad_accel", 0.6, 0.01, 0.3, "fail"),
    ("rms_ratio_pad_accel", 0.72, 0.02, 0.3, "undecided"),
    ("stick_slip_frequency_error", math.nan, 0.0, 0.05, "fail"),
    ("stick_slip_frequency_error", math.inf, 0.0, 0.05, "fail"),
    ("stick_slip_frequency_error", 0.04, math.nan, 0.05, "pass"),  # one segment: u unknown
    ("stick_slip_frequency_error", 0.04, math.inf, 0.05, "undecided"),
])
def test_status_decides_beyond_two_uncertainties(name, value, u, tol, expected):
    assert m.status(name, value, u, tol) == expected


def test_combined_status_fail_over_undecided_over_pass():
    assert m.combined_status(["pass", "undecided", "fail"]) == "fail"
    assert m.combined_status(["pass", "undecided"]) == "undecided"
    assert m.combined_status(["pass", "pass"]) == "pass"
    assert m.combined_status([]) == "pass"
