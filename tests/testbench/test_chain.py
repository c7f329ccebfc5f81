"""Each stage of the measurement chain against its closed form."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import freqz, lfilter, sosfreqz, welch

from groanlab._util.units import STANDARD_GRAVITY
from groanlab.errors import ParameterError
from groanlab.testbench import chain as ch

FS = 25600.0


@pytest.mark.parametrize(("fn", "q"), [(9000.0, 10.0), (2000.0, 25.0), (300.0, 3.0)])
def test_mounting_resonance_gain_is_q_at_fn_and_one_at_dc(fn, q):
    fs = 102400.0
    x = np.zeros(1 << 16)
    x[0] = 1.0
    h = ch.mounting_resonance(x, fs, fn, q)  # impulse response, decayed long before the end
    f = np.fft.rfftfreq(x.size, 1 / fs)
    gain = np.abs(np.fft.rfft(h))
    assert gain[0] == pytest.approx(1.0, rel=1e-9)
    assert np.interp(fn, f, gain) == pytest.approx(q, rel=2e-3)
    # the exact discrete response at f_n (prewarped bilinear transform): Q to round-off
    b, a = _ba(fs, fn, q)
    _, H = freqz(b, a, worN=[fn], fs=fs)
    assert abs(H[0]) == pytest.approx(q, rel=1e-9)


def _ba(fs, fn, q):
    from scipy.signal import bilinear
    warped = 2 * fs * np.tan(np.pi * fn / fs)
    return bilinear([warped ** 2], [1.0, warped / q, warped ** 2], fs=fs)


def test_mounting_resonance_sine_at_fn_grows_q_times():
    fs, fn, q = 102400.0, 5000.0, 8.0
    t = np.arange(int(0.05 * fs)) / fs
    y = ch.mounting_resonance(np.sin(2 * np.pi * fn * t), fs, fn, q)
    assert np.max(np.abs(y[-2000:])) == pytest.approx(q, rel=1e-3)
    b, a = _ba(fs, fn, q)
    np.testing.assert_allclose(y, lfilter(b, a, np.sin(2 * np.pi * fn * t)))


def test_resonance_above_nyquist_is_refused():
    with pytest.raises(ParameterError, match="f_n"):
        ch.mounting_resonance(np.zeros(10), 10000.0, 6000.0, 10.0)


@pytest.mark.parametrize("kind", ["butter", "ellip"])
def test_antialias_is_causal_and_passes_the_band(kind):
    x = np.zeros(4096)
    x[1000] = 1.0
    y = ch.antialias(x, FS, 0.4 * FS, 8, kind)
    assert np.all(y[:1000] == 0.0) and np.any(y[1000:] != 0.0)
    _, H = sosfreqz(ch.antialias_sos(FS, 0.4 * FS, 8, kind), worN=[1000.0, 0.4 * FS], fs=FS)
    assert abs(H[0]) == pytest.approx(1.0, abs=0.012)     # 0.1 dB ripple at most
    if kind == "butter":
        assert abs(H[1]) == pytest.approx(1 / np.sqrt(2), rel=1e-6)   # -3 dB at the cut-off


def test_clock_error_scales_every_frequency_by_one_plus_ppm():
    fs_in, f, ppm = 4 * FS, 110.0, 200.0
    t = np.arange(int(2.0 * fs_in)) / fs_in
    y = ch.sample_with_clock(np.sin(2 * np.pi * f * t), fs_in, FS, ppm)
    stamped = np.arange(y.size) / FS
    np.testing.assert_allclose(y, np.sin(2 * np.pi * f * (1 + ppm * 1e-6) * stamped), atol=1e-9)
    assert y.size == int(np.floor((t[-1]) * FS / (1 + ppm * 1e-6))) + 1


def test_snr_measured_independently_equals_the_one_asked():
    rng = np.random.default_rng(3)
    t = np.arange(int(3 * FS)) / FS
    signal = 3.0 * np.sin(2 * np.pi * 120 * t) + 0.5 * np.sin(2 * np.pi * 2000 * t)
    for snr, pink in [(15.0, 0.0), (25.0, 0.5), (40.0, 1.0)]:
        chain = ch.Chain(fs=FS, snr_db=snr, pink_fraction=pink, antialias=None,
                         hum_rms_m_s2=0.2)
        m = ch.measure(signal, FS, chain, seed=int(rng.integers(1000)))
        noise = m.values - m.clean - _hum_of(m, t)
        f, p_noise = welch(noise, fs=FS, nperseg=8192)
        _, p_sig = welch(m.clean, fs=FS, nperseg=8192)
        band = (f >= 10) & (f <= 1000)
        measured = 10 * np.log10(np.sum(p_sig[band]) / np.sum(p_noise[band]))
        assert measured == pytest.approx(snr, abs=0.4), (snr, pink)


def _hum_of(m, t):
    """The hum the chain added: rebuilt from its seed (noise is drawn first, then phases)."""
    rng = np.random.default_rng(m.seed)
    rng.standard_normal(t.size)
    rng.standard_normal(t.size)
    c = m.chain
    return ch.hum(t, c.mains_hz, c.hum_rms_m_s2, c.hum_harmonics, rng)


def test_pink_noise_falls_as_one_over_f():
    x = ch.coloured_noise(1 << 18, FS, 1.0, (10.0, 1000.0), np.random.default_rng(1))
    f, p = welch(x, fs=FS, nperseg=1 << 14)
    sel = (f > 20) & (f < 5000)
    slope = np.polyfit(np.log(f[sel]), np.log(p[sel]), 1)[0]
    assert slope == pytest.approx(-1.0, abs=0.05)
    assert ch.band_rms(x, FS, (10.0, 1000.0)) == pytest.approx(1.0, rel=1e-12)


def test_band_rms_of_a_sine_is_amplitude_over_root_two():
    t = np.arange(int(FS)) / FS
    x = 2.0 * np.sin(2 * np.pi * 100 * t) + 5.0 * np.sin(2 * np.pi * 3000 * t)
    assert ch.band_rms(x, FS, (10, 1000)) == pytest.approx(2 / np.sqrt(2), rel=1e-9)


def test_hum_has_its_rms_and_only_mains_harmonics():
    t = np.arange(int(FS)) / FS
    h = ch.hum(t, 60.0, 0.3, (1.0, 0.0, 0.5), np.random.default_rng(0))
    assert np.sqrt(np.mean(h ** 2)) == pytest.approx(0.3, rel=1e-9)
    spectrum = np.abs(np.fft.rfft(h)) / t.size * 2
    lines = np.flatnonzero(spectrum > 1e-6)
    assert list(lines) == [60, 180]
    assert spectrum[180] / spectrum[60] == pytest.approx(0.5, rel=1e-9)


@pytest.mark.parametrize("bits", [16, 24])
def test_quantisation_step_is_span_over_two_to_the_bits(bits):
    fs_g = 20.0
    step = 2 * fs_g / 2 ** bits
    x = 0.37 + np.arange(-5000, 5000) * step / 7.3   # a fine ramp: every level hit
    y = ch.quantise(x, bits, fs_g)
    np.testing.assert_allclose(np.diff(np.unique(y)), step, rtol=1e-6)
    assert np.max(np.abs(y - x)) <= step / 2 * (1 + 1e-6)
    clipped = ch.quantise(np.array([-25.0, 25.0]), bits, fs_g)
    assert clipped[0] == -fs_g and clipped[1] == pytest.approx(fs_g - step)


def test_units_offset_drift_and_time_stamps():
    t = np.arange(int(FS)) / FS
    truth = 9.80665 * np.sin(2 * np.pi * 50 * t)
    chain = ch.Chain(fs=FS, unit="g", antialias=None, offset_m_s2=0.5,
                     drift_m_s2_per_s=0.2, time_decimals=5)
    m = ch.measure(truth, FS, chain)
    np.testing.assert_allclose(m.values * STANDARD_GRAVITY, truth + 0.5 + 0.2 * t, atol=1e-12)
    np.testing.assert_array_equal(m.t, np.round(t, 5))
    assert np.max(np.abs(m.t - t)) == pytest.approx(5e-6, rel=0.05)


def test_chain_settings_are_checked():
    with pytest.raises(ParameterError, match="unit"):
        ch.Chain(unit="V")
    with pytest.raises(ParameterError, match="not both"):
        ch.Chain(snr_db=20.0, noise_rms_m_s2=1.0)
    with pytest.raises(ParameterError, match="full_scale"):
        ch.measure(np.zeros(100), FS, ch.Chain(bits=16), seed=0)


def test_clock_error_scales_the_stick_slip_frequency():
    """Breakaways of a bench run, read from the stamped samples of its stick flag."""
    from groanlab.testbench import generate
    run = generate("caliper-disc-2dof", coefficients={"mu_s": 0.6, "mu_k": 0.4},
                   params={"k1": 1e6, "k2": 2e5, "F": 25.0}, duration=3.0, fs=4 * 6400.0,
                   transient=0.5)
    ppm = 5000.0   # large, so that the scaling shows above the sample spacing
    flag = ch.sample_with_clock(run.stick.astype(float), run.fs, 6400.0, ppm)
    k = np.flatnonzero((flag[:-1] > 0.5) & (flag[1:] <= 0.5))  # stick -> slip
    stamped_rate = (k.size - 1) / ((k[-1] - k[0]) / 6400.0)
    breakaways = np.array([b for _, b in run.truth.stick_intervals if b < run.t[-1]])
    true_rate = (breakaways.size - 1) / (breakaways[-1] - breakaways[0])
    assert k.size == breakaways.size
    assert stamped_rate / true_rate == pytest.approx(1 + ppm * 1e-6, abs=2e-5)
