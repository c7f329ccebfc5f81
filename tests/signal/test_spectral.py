"""Welch PSD (chunked), spectrogram, dominant frequency, r200, centroid, harmonics."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal as sps

from groanlab.errors import GroanlabError
from groanlab.signal import spectral, streaming


def _noisy(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.standard_normal(n) + 0.3 * np.sin(np.arange(n) * 0.05) + np.linspace(0, 2, n)


@pytest.mark.parametrize("detrend", ["constant", "linear", "none"])
@pytest.mark.parametrize("nperseg,noverlap", [(1024, None), (1000, 300), (257, 0)])
def test_welch_equals_scipy(detrend, nperseg, noverlap):
    x = _noisy(40_000)
    f, S = spectral.welch_psd(x, 5000.0, nperseg=nperseg, noverlap=noverlap, detrend=detrend)
    f_ref, S_ref = sps.welch(x, fs=5000.0, nperseg=nperseg, noverlap=noverlap,
                             detrend=False if detrend == "none" else detrend)
    np.testing.assert_array_equal(f, f_ref)
    np.testing.assert_allclose(S, S_ref, rtol=1e-10, atol=0)


def test_chunked_welch_blocks_do_not_change_the_result():
    x = _noisy(100_003, seed=3)
    _f, whole = streaming.welch_chunked(x, 1000.0, nperseg=512, block_bytes=1 << 30)
    _, tiny = streaming.welch_chunked(x, 1000.0, nperseg=512, block_bytes=1)  # 1 segment
    np.testing.assert_allclose(tiny, whole, rtol=1e-12)
    _, padded = streaming.welch_chunked(x, 1000.0, nperseg=512, nfft=2048)
    _, ref = sps.welch(x, fs=1000.0, nperseg=512, nfft=2048)
    np.testing.assert_allclose(padded, ref, rtol=1e-10)


def test_psd_of_a_sine_integrates_to_its_power():
    fs = 2000.0
    t = np.arange(int(20 * fs)) / fs
    f, S = spectral.welch_psd(3.0 * np.sin(2 * np.pi * 100.0 * t), fs)
    assert np.trapezoid(S, f) == pytest.approx(3.0**2 / 2, rel=1e-3)  # Parseval


@pytest.mark.parametrize("f0", [123.4, 123.25, 123.5, 123.05])
def test_dominant_frequency_within_005_hz_with_1_hz_bins(f0):
    fs = 4096.0
    t = np.arange(int(30 * fs)) / fs
    x = np.sin(2 * np.pi * f0 * t) + 0.05 * np.random.default_rng(1).standard_normal(t.size)
    f, S = spectral.welch_psd(x, fs, nperseg=4096)
    assert f[1] - f[0] == 1.0
    assert abs(spectral.dominant_frequency(f, S) - f0) < 0.05


def test_dominant_frequency_respects_the_band():
    fs = 1000.0
    t = np.arange(int(10 * fs)) / fs
    x = 5 * np.sin(2 * np.pi * 40.0 * t) + np.sin(2 * np.pi * 210.0 * t)
    f, S = spectral.welch_psd(x, fs)
    assert spectral.dominant_frequency(f, S) == pytest.approx(40.0, abs=0.05)
    assert spectral.dominant_frequency(f, S, f_min=100.0) == pytest.approx(210.0, abs=0.05)


def test_r200_and_centroid_closed_forms():
    f = np.linspace(0.0, 5000.0, 5001)  # fs = 10 kHz, 1 Hz bins
    flat = np.ones_like(f)
    assert spectral.band_power_ratio(f, flat) == pytest.approx(200.0 / 5000.0, rel=1e-12)
    assert spectral.band_power_ratio(f, flat, f_band=200.5) == pytest.approx(200.5 / 5000.0)
    assert spectral.spectral_centroid(f, flat) == pytest.approx(2500.0)
    lines = np.zeros_like(f)
    lines[100], lines[1000] = 3.0, 1.0  # 3 parts at 100 Hz, 1 part at 1000 Hz
    assert spectral.spectral_centroid(f, lines) == pytest.approx((3 * 100 + 1000) / 4)
    assert spectral.band_power_ratio(f, lines) == pytest.approx(0.75)
    assert np.isnan(spectral.band_power_ratio(f, np.zeros_like(f)))


def test_r200_of_sines_below_and_above_200_hz():
    fs = 10_000.0
    t = np.arange(int(10 * fs)) / fs
    for freq, expect in ((80.0, 1.0), (600.0, 0.0)):
        f, S = spectral.welch_psd(np.sin(2 * np.pi * freq * t), fs)
        assert spectral.band_power_ratio(f, S) == pytest.approx(expect, abs=1e-4)


def test_period_doubling_shows_as_a_subharmonic():
    fs = 5000.0
    t = np.arange(int(20 * fs)) / fs
    f0 = 60.0
    rng = np.random.default_rng(4)
    period1 = np.sign(np.sin(2 * np.pi * f0 * t)) + 0.05 * rng.standard_normal(t.size)
    # period 2: every other cycle is 30 % larger -> a line at f0/2
    period2 = period1 * (1 + 0.3 * (np.sin(np.pi * f0 * t) > 0)) \
        + 0.05 * rng.standard_normal(t.size)
    f, S1 = spectral.welch_psd(period1, fs)
    _, S2 = spectral.welch_psd(period2, fs)
    one = spectral.harmonic_peaks(f, S1)
    two = spectral.harmonic_peaks(f, S2)
    assert one["fundamental_hz"] == pytest.approx(f0, abs=0.05)
    assert two["fundamental_hz"] == pytest.approx(f0, abs=0.05)
    assert not one["period_doubling"]
    assert two["period_doubling"]
    assert two["subharmonic"]["frequency_hz"] == pytest.approx(f0 / 2, abs=0.1)
    third = next(h for h in one["harmonics"] if h["order"] == 3)  # square wave: odd lines
    assert third["present"] and third["frequency_hz"] == pytest.approx(3 * f0, abs=0.1)


def test_spectrogram_follows_a_frequency_step():
    fs = 4000.0
    t = np.arange(int(4 * fs)) / fs
    x = np.where(t < 2.0, np.sin(2 * np.pi * 100.0 * t), np.sin(2 * np.pi * 300.0 * t))
    f, tt, S = spectral.spectrogram(x, fs)
    peak = f[np.argmax(S, axis=0)]
    assert np.all(np.abs(peak[tt < 1.8] - 100.0) <= f[1])
    assert np.all(np.abs(peak[tt > 2.2] - 300.0) <= f[1])


@pytest.mark.parametrize("call", [
    lambda: spectral.welch_psd(np.ones(4), 100.0),
    lambda: spectral.welch_psd(np.ones((10, 10)), 100.0),
    lambda: spectral.welch_psd(np.ones(100), 0.0),
    lambda: spectral.welch_psd(np.ones(100), 100.0, detrend="cubic"),
    lambda: spectral.welch_psd(np.ones(100), 100.0, nperseg=64, noverlap=64),
    lambda: spectral.dominant_frequency(np.arange(5.0), -np.ones(5)),
    lambda: spectral.dominant_frequency(np.arange(5.0), np.ones(4)),
    lambda: spectral.dominant_frequency(np.arange(5.0), np.ones(5), f_min=10.0),
    lambda: spectral.band_power_ratio(np.arange(5.0), np.ones(5), f_band=0.0),
])
def test_bad_spectral_input_raises(call):
    with pytest.raises(GroanlabError):
        call()


def test_hum_on_a_stick_slip_harmonic_stays_in_the_groan_spectrum():
    from groanlab.signal.groan import band_peak, hum_off_groan_lines

    assert hum_off_groan_lines((50.0, 150.0, 250.0), 149.5, 1.0) == (50.0, 250.0)
    assert hum_off_groan_lines((50.0, 150.0), None, 1.0) == (50.0, 150.0)
    assert hum_off_groan_lines((60.0, 300.0), 99.7, 1.0) == (60.0,)  # 3 x 99.7 within 1 %
    # a 150 Hz groan line (plus hum) with sidebands 2 dB down at +-5.8 Hz (bursts)
    f = np.arange(0.0, 1000.0, 1.0)
    S = np.full(f.size, 1e-6)
    S[150], S[144], S[156], S[50] = 1.0, 0.63, 0.63, 0.5
    exclude = hum_off_groan_lines((50.0, 150.0), 149.5, 1.0)
    assert band_peak(f, S, (10.0, 1000.0), exclude=exclude) == pytest.approx(150.0, abs=0.5)
    assert abs(band_peak(f, S, (10.0, 1000.0), exclude=(50.0, 150.0)) - 150.0) > 5


def test_a_burst_with_missed_last_cycles_stays_one_burst():
    """Bursts of 10 stick-slip cycles of 3.6 ms every 90 ms (11.1 Hz), in each the last
    two breakaways missed: the interval of three cycles (10.8 ms, 3 medians) is not the
    sliding between bursts (the longest intervals, 68 ms); continuous stick-slip with a
    missed breakaway has no burst rate."""
    from groanlab.signal.groan import burst_rate

    cycle, period = 3.6e-3, 0.09
    one = np.arange(10) * cycle
    breakaways = np.concatenate([k * period + np.delete(one, [7, 8]) for k in range(11)])
    assert burst_rate(breakaways) == pytest.approx(1 / period, rel=1e-9)
    continuous = np.delete(np.arange(300) * cycle, [50, 51, 120])
    assert burst_rate(continuous) is None
