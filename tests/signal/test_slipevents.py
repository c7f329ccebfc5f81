"""Stick-slip events from a friction force: a synthetic sawtooth and the Colas 2019 data.

The measured data are J. Colas et al., Phys. Rev. E (2019), repository npusteln/stickslip,
licence CeCILL-B (see /work/shared/datasets/colas2019-stickslip/README.md): friction force
normalised by the load, 2 kHz, driving velocity 42 um/s, spring stiffness 168, 1002 and
2254 N/m. The counts are checked against an independent route (scipy.signal.find_peaks
on the drop of a median-filtered signal), and the 10 s windows against events read off
plots of the median-filtered force by eye.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from scipy import io as sio
from scipy import ndimage
from scipy.signal import find_peaks

from groanlab.errors import GroanlabError
from groanlab.signal.slipevents import force_events, groan_episodes

COLAS = Path("/work/shared/datasets/colas2019-stickslip")


def _sawtooth(seed: int = 0):
    """Load linearly, drop within 4 ms at known times; spikes, noise, quantisation."""
    fs = 2000.0
    rng = np.random.default_rng(seed)
    periods = rng.uniform(0.5, 0.9, 40)
    peaks = 0.3 + np.cumsum(periods)
    t = np.arange(int((peaks[-1] + 0.4) * fs)) / fs
    rate, drop = 0.15, 0.1  # per s, per event
    force = 0.3 + rate * t
    for p in peaks:
        force -= drop * np.clip((t - p) / 0.004, 0, 1)  # each drop takes 4 ms
    force += rng.normal(0, 0.003, t.size)
    spikes = rng.choice(t.size, 300, replace=False)
    force[spikes] -= rng.uniform(0.05, 0.2, spikes.size)  # impulsive noise, downwards
    force = np.round(force / 0.002) * 0.002
    return t, force, fs, peaks, drop


def test_sawtooth_events_are_found_exactly():
    _t, force, fs, peaks, drop = _sawtooth()
    ev = force_events(force, fs)
    assert ev.n_events == peaks.size
    assert np.max(np.abs(ev.peaks - peaks)) < 0.01
    assert np.all(np.abs(ev.drops - drop) < 0.15 * drop)
    assert ev.mean_period_s == pytest.approx(np.mean(np.diff(peaks)), rel=0.01)
    sticks = ev.stick_phases()
    assert sticks.stick_fraction > 0.98  # drops last 4 ms of each ~0.7 s cycle
    assert ev.stick_slip_frequency_hz == pytest.approx(1 / np.mean(np.diff(peaks)), rel=0.01)


def test_threshold_adapts_to_the_noise():
    t, force, fs, _, _ = _sawtooth()
    quiet = force_events(force, fs)
    noisy = force_events(force + np.random.default_rng(9).normal(0, 0.01, t.size), fs)
    assert noisy.threshold > 2 * quiet.threshold
    assert noisy.n_events == quiet.n_events


@functools.cache
def _load(k: int):
    data = sio.loadmat(COLAS / f"k{k}Nm_v42.mat")
    t, force = data["t"].ravel(), data["Fnorm"].ravel()
    return t, force, force_events(force, 2000.0, t0=t[0])


def _colas(k: int):
    """Times, normalised friction force and the events found, of one v42 file."""
    if not (COLAS / f"k{k}Nm_v42.mat").exists():
        pytest.skip(f"{COLAS} not available")
    return _load(k)


def _independent_count(force: np.ndarray, threshold: float, lag: int = 100) -> np.ndarray:
    smooth = ndimage.median_filter(force, size=21)
    drop = smooth[:-lag] - smooth[lag:]
    found, _ = find_peaks(drop, height=threshold, distance=lag)
    return found


@pytest.mark.parametrize("k", [168, 1002, 2254])
def test_colas_counts_match_an_independent_route(k):
    _, force, ev = _colas(k)
    other = _independent_count(force, ev.threshold)
    assert abs(ev.n_events - other.size) <= max(3, 0.05 * other.size)
    assert np.all(ev.drops >= ev.threshold)


def test_colas_events_follow_the_stiffness():
    """Loading rate kV grows with k; so do drop and event rate (k 168 -> 1002 N/m)."""
    results = {}
    for k in (168, 1002, 2254):
        t, force, ev = _colas(k)
        slopes = []
        for a, b in ev.stick_phases().intervals:
            lo, hi = np.searchsorted(t, [a + 0.05, b - 0.05])
            if b - a > 0.3 and hi - lo > 100:
                slopes.append(np.polyfit(t[lo:hi], force[lo:hi], 1)[0])
        results[k] = (ev, float(np.median(slopes)))
    (ev1, rate1), (ev2, rate2) = results[168], results[1002]
    assert 200 <= ev1.n_events <= 280 and 500 <= ev2.n_events <= 620
    assert ev2.stick_slip_frequency_hz > 2 * ev1.stick_slip_frequency_hz
    assert ev2.mean_drop > 1.8 * ev1.mean_drop
    assert rate2 / rate1 == pytest.approx(1002 / 168, rel=0.2)  # loading rate ~ k V
    # the thresholds follow each file's noise (its quantisation step grows with k)
    thresholds = [results[k][0].threshold for k in (168, 1002, 2254)]
    assert thresholds == sorted(thresholds)


@pytest.mark.slow
@pytest.mark.parametrize("k,window,by_eye", [
    (168, (200, 210), [201.3, 202.25, 203.25, 204.25, 204.8, 207.6, 208.8]),
    (1002, (200, 203), [200.15, 201.15, 201.8, 202.6]),
])
def test_colas_events_match_a_count_by_eye(k, window, by_eye):
    _, _, ev = _colas(k)
    inside = ev.peaks[(ev.peaks > window[0]) & (ev.peaks < window[1])]
    assert inside.size == len(by_eye)
    assert np.max(np.abs(inside - np.array(by_eye))) < 0.08


def test_force_episodes_and_bad_input():
    _t, force, fs, peaks, _ = _sawtooth(seed=2)
    ev = force_events(force, fs)
    episodes = groan_episodes(ev.stick_phases(), breakaways=ev.peaks)
    assert len(episodes) == 1 and episodes[0].n_cycles == peaks.size
    with pytest.raises(GroanlabError, match="constant"):
        force_events(np.ones(5000), fs)
    with pytest.raises(GroanlabError, match="finite"):
        force_events(np.r_[force[:100], np.nan], fs)
    with pytest.raises(GroanlabError, match="too few"):
        force_events(force[:50], fs)
