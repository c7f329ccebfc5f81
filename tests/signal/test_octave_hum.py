"""Third-octave bands against IEC 61260-1's table, band powers, hum lines and notches."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal as sps

from groanlab.signal.hum import hum_lines, line_mask, notch
from groanlab.signal.octave import band_edges, band_powers

#: IEC 61260-1 nominal mid-band frequencies of the third octaves 10 Hz .. 1 kHz.
NOMINAL = [10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80, 100, 125, 160, 200, 250, 315, 400,
           500, 630, 800, 1000]


def test_third_octave_bands_are_the_standard_ones():
    centres, lower, upper = band_edges(10.0, 1000.0)
    assert centres == pytest.approx(NOMINAL, rel=0.025)
    assert centres[10] == pytest.approx(1000 * 10 ** -1.0)  # exact 100 Hz (x = -10)
    assert upper[:-1] == pytest.approx(lower[1:])
    assert upper / lower == pytest.approx(np.full(centres.size, 10 ** 0.1))
    octaves, lo, hi = band_edges(20.0, 20000.0, fraction=1)
    assert octaves == pytest.approx([31.62, 63.1, 125.9, 251.2, 501.2, 1000, 1995, 3981,
                                     7943, 15849], rel=1e-3)
    assert (hi / lo) == pytest.approx(np.full(octaves.size, 10 ** 0.3))


def test_band_powers_integrate_a_white_psd_and_survive_a_removed_line():
    f = np.arange(0, 2000.5, 0.5)
    S = np.full(f.size, 3.0)
    _, lower, upper = band_edges(20.0, 800.0)
    p = band_powers(f, S, lower, upper)
    assert p == pytest.approx(3.0 * (upper - lower), rel=0.1)
    keep = line_mask(f, [50.0, 150.0])
    assert not keep[(f > 48.5) & (f < 51.5)].any()
    assert band_powers(f, S, lower, upper, keep=keep) == pytest.approx(p, rel=0.05)


def test_hum_lines_are_found_and_notched_and_stick_slip_lines_are_not_hum():
    fs = 10_000.0
    t = np.arange(int(6 * fs)) / fs
    rng = np.random.default_rng(3)
    saw = sps.sawtooth(2 * np.pi * 23.0 * t, 0.9)  # stick-slip-like, harmonics of 23 Hz
    noise = 0.05 * rng.normal(size=t.size)
    hum = 0.3 * np.sin(2 * np.pi * 50.02 * t) + 0.1 * np.sin(2 * np.pi * 150.06 * t + 1)
    assert hum_lines(saw + noise, fs, f_max=1000.0) == ()
    lines = hum_lines(saw + noise + hum, fs, f_max=1000.0)
    assert len(lines) == 2
    assert lines == pytest.approx([50.0, 150.0], abs=0.3)
    cleaned = notch(saw + noise + hum, fs, lines)
    residual = cleaned - notch(saw + noise, fs, lines)
    assert np.sqrt(np.mean(residual[10_000:-10_000] ** 2)) < 0.02 * np.sqrt(np.mean(hum ** 2))


def test_a_groan_harmonic_on_a_mains_multiple_is_not_hum():
    # 232.75 Hz stick-slip, its 3rd harmonic (698.25 Hz) the strongest line and within
    # 0.03 Hz of the 14th harmonic of 49.875 Hz mains; 0.5 s at 5 kHz (4 Hz bins), the
    # fundamental near a 60 Hz multiple (4 x 60 Hz)
    fs, f0 = 5_000.0, 232.75
    t = np.arange(int(0.5 * fs)) / fs
    rng = np.random.default_rng(5)
    groan = sum(a * np.sin(2 * np.pi * k * f0 * t + k)
                for k, a in ((1, 1.0), (2, 0.6), (3, 3.0), (4, 0.4)))
    hum = 0.3 * np.sin(2 * np.pi * 49.875 * t) + 0.2 * np.sin(2 * np.pi * 149.625 * t + 1)
    noise = 0.01 * rng.normal(size=t.size)
    lines = hum_lines(groan + hum + noise, fs, f_max=1000.0)
    assert lines == pytest.approx([49.875, 149.625], abs=1.0)
    assert hum_lines(groan + noise, fs, f_max=1000.0) == ()


def test_subtracting_hum_tones_leaves_a_sawtooth_quiet_where_a_notch_rings():
    """A stick-slip-like sawtooth (flat stick, jump at breakaway) plus 50 Hz hum: the
    fitted tone goes, the flat phases stay flat; a notch rings into them."""
    from groanlab.signal.hum import notch, subtract_lines

    fs, f_ss = 10_000.0, 7.3
    t = np.arange(int(3 * fs)) / fs
    saw = np.where((t * f_ss) % 1.0 < 0.7, 0.0, 1.0)  # flat "stick", then a jump
    hum = 0.05 * np.sin(2 * np.pi * 50.0 * t + 0.4)
    flat = (t * f_ss) % 1.0 < 0.65
    left = subtract_lines(saw + hum, fs, [50.0]) - saw
    rung = notch(saw + hum, fs, [50.0]) - saw
    assert np.std(left[flat]) < 0.2 * np.std(hum)
    assert np.std(rung[flat]) > 2 * np.std(left[flat])
