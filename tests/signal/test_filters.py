"""Filters, chunked zero-phase filtering and drift-controlled integration."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal as sps

from groanlab.errors import GroanlabError
from groanlab.signal import filters, streaming

FS = 10_000.0


def _noise(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.standard_normal(n) + np.linspace(0.0, 3.0, n)


@pytest.mark.parametrize("kind,cutoff", [("highpass", 5.0), ("lowpass", 800.0),
                                         ("bandpass", (20.0, 400.0))])
def test_filters_equal_scipy_sosfiltfilt(kind, cutoff):
    x = _noise(50_000)
    sos = filters.butter_sos(kind, FS, cutoff, order=4)
    if kind == "bandpass":
        ours = filters.bandpass(x, FS, *cutoff, order=4)
    else:
        ours = getattr(filters, kind)(x, FS, cutoff, order=4)
    ref = sps.sosfiltfilt(sos, x)
    assert np.max(np.abs(ours - ref)) <= 1e-12 * np.max(np.abs(ref))


@pytest.mark.parametrize("chunk,n", [(1, 500), (7, 5000), (1000, 20_000), (1 << 18, 20_000)])
def test_chunked_filtfilt_matches_scipy_to_rounding(chunk, n):
    x = _noise(n, seed=1)
    sos = filters.butter_sos("highpass", FS, 2.0, order=6)
    ours = streaming.sosfiltfilt_chunked(sos, x, chunk=chunk)
    ref = sps.sosfiltfilt(sos, x)
    # the issue asks 1e-6 relative away from the ends; it holds everywhere, to rounding
    assert np.max(np.abs(ours - ref)) <= 1e-9 * np.max(np.abs(ref))


@pytest.mark.parametrize("extra", [1, 2, 3])
def test_chunked_filtfilt_of_the_shortest_signals_matches_scipy(extra):
    # n = padlen + 1 made the right-hand extension's slice wrap round to empty (found by
    # the property test: a ValueError, not a GroanlabError, for 16 samples)
    sos = filters.butter_sos("lowpass", FS, 100.0, order=4)
    x = _noise(filters.filtfilt_padlen(sos) + extra, seed=3)
    ours = streaming.sosfiltfilt_chunked(sos, x, chunk=5)
    ref = sps.sosfiltfilt(sos, x)
    assert np.max(np.abs(ours - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_chunked_filtfilt_on_memory_maps(tmp_path):
    x = _noise(300_001, seed=2)
    src = tmp_path / "x.npy"
    np.save(src, x)
    before = src.read_bytes()
    mapped = np.load(src, mmap_mode="r")
    out = np.lib.format.open_memmap(tmp_path / "y.npy", mode="w+", dtype=np.float64,
                                    shape=x.shape)
    sos = filters.butter_sos("bandpass", FS, (10.0, 1000.0), order=4)
    result = streaming.sosfiltfilt_chunked(sos, mapped, chunk=65_536, out=out)
    assert result is out
    out.flush()
    ref = sps.sosfiltfilt(sos, x)
    assert np.max(np.abs(np.load(tmp_path / "y.npy") - ref)) <= 1e-9 * np.max(np.abs(ref))
    assert src.read_bytes() == before  # input untouched


def test_chunked_filtfilt_rejects_bad_input():
    sos = filters.butter_sos("highpass", FS, 5.0)
    with pytest.raises(GroanlabError, match="too short"):
        streaming.sosfiltfilt_chunked(sos, np.ones(10))
    with pytest.raises(GroanlabError, match="1-D"):
        streaming.sosfiltfilt_chunked(sos, np.ones((100, 2)))
    with pytest.raises(GroanlabError, match="out must be"):
        streaming.sosfiltfilt_chunked(sos, np.ones(100), out=np.empty(99))


def test_butterworth_gain_at_cutoff_is_minus_6_db_zero_phase():
    f0 = 50.0
    t = np.arange(int(4 * FS)) / FS
    x = np.sin(2 * np.pi * f0 * t)
    y = filters.highpass(x, FS, f0, order=4)
    core = slice(int(FS), int(3 * FS))
    gain = np.sqrt(np.mean(y[core] ** 2) / np.mean(x[core] ** 2))
    assert gain == pytest.approx(0.5, rel=1e-3)  # |H|^2 of one pass = 1/2
    assert np.max(np.abs(y[core] - 0.5 * x[core])) < 1e-3  # zero phase: no lag


def test_mirror_edges_remove_the_end_transient():
    """A recording cut at a large value: the odd extension rings for ~1/cutoff s."""
    t = np.arange(int(3 * FS)) / FS
    x = 10.0 * np.sin(2 * np.pi * 15.0 * t + 1.3) + 0.5  # ends far from its mean
    truth = 10.0 * np.sin(2 * np.pi * 15.0 * t + 1.3)
    odd = filters.highpass(x, FS, 1.0)
    mirror = filters.highpass(x, FS, 1.0, edges="mirror")
    last = slice(int(2 * FS), None)
    err_odd = np.max(np.abs(odd[last] - truth[last]))
    err_mirror = np.max(np.abs(mirror[last] - truth[last]))
    assert err_mirror < 0.02 * 10.0  # 2 % of the amplitude
    assert err_mirror < err_odd / 20


def _offset_drift_case():
    t = np.arange(int(5 * FS)) / FS
    f1, f2 = 23.0, 61.0
    w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
    acc = 0.01 * w1 * np.cos(w1 * t) - 0.004 * w2 * np.sin(w2 * t + 0.3)
    vel = 0.01 * np.sin(w1 * t) + 0.004 * np.cos(w2 * t + 0.3)
    measured = acc + 0.5 + 0.2 * np.sin(2 * np.pi * 0.1 * t) + 0.05 * t  # offset + drift
    return t, measured, vel


def test_integration_with_drift_control_recovers_velocity():
    _t, measured, vel = _offset_drift_case()
    naive = filters.integrate(measured, FS)
    ours = filters.integrate(measured, FS, highpass_hz=2.0)
    core = slice(int(0.5 * FS), int(4.5 * FS))
    rms = np.sqrt(np.mean(vel[core] ** 2))
    err_naive = np.sqrt(np.mean((naive[core] - vel[core]) ** 2)) / rms
    err_ours = np.sqrt(np.mean((ours[core] - vel[core]) ** 2)) / rms
    assert err_naive > 10  # the offset became a ramp of 2.5 m/s
    assert err_ours < 0.02


def test_detrend_then_highpass_beats_highpass_alone():
    """The shown improvement: removing the least-squares line before the high-pass."""
    _t, measured, vel = _offset_drift_case()
    raw = np.cumsum(measured) / FS
    raw -= raw[0]
    hp_only = filters.highpass(raw, FS, 2.0)
    ours = filters.integrate(measured, FS, highpass_hz=2.0)
    core = slice(int(0.2 * FS), int(4.8 * FS))
    err_hp = np.sqrt(np.mean((hp_only[core] - vel[core]) ** 2))
    err_ours = np.sqrt(np.mean((ours[core] - vel[core]) ** 2))
    assert err_ours < 0.75 * err_hp


def test_integrate_twice_gives_displacement_of_a_sine():
    t = np.arange(int(4 * FS)) / FS
    w = 2 * np.pi * 40.0
    acc = -(w**2) * 1e-4 * np.sin(w * t) + 0.3  # 0.1 mm at 40 Hz plus an offset
    disp = filters.integrate_twice(acc, FS, highpass_hz=2.0)
    core = slice(int(FS), int(3 * FS))
    assert np.max(np.abs(disp[core] - 1e-4 * np.sin(w * t[core]))) < 2e-6


@pytest.mark.parametrize("call", [
    lambda: filters.highpass(np.ones(10), FS, 5.0),
    lambda: filters.highpass(np.r_[np.ones(100), np.nan], FS, 5.0),
    lambda: filters.highpass(np.ones(100), FS, 6000.0),
    lambda: filters.highpass(np.ones(100), FS, -1.0),
    lambda: filters.highpass(np.ones(100), float("nan"), 5.0),
    lambda: filters.highpass(np.ones(100), FS, 5.0, edges="even"),
    lambda: filters.bandpass(np.ones(100), FS, 50.0, 20.0),
    lambda: filters.butter_sos("highpass", FS, 5.0, order=0),
    lambda: filters.detrend(np.ones(10), kind="quadratic"),
    lambda: filters.integrate(np.ones(1), FS),
])
def test_bad_arguments_raise_groanlab_error(call):
    with pytest.raises(GroanlabError):
        call()


def test_fill_nonfinite_interpolates_runs_and_keeps_finite_input():
    from groanlab.signal.filters import fill_nonfinite

    t = np.arange(6, dtype=float)
    x = np.array([np.nan, 1.0, np.inf, np.nan, 4.0, np.nan])
    np.testing.assert_array_equal(fill_nonfinite(x, t), [1.0, 1.0, 2.0, 3.0, 4.0, 4.0])
    y = np.arange(3.0)
    assert fill_nonfinite(y, t[:3]) is y
