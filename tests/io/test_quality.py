"""Checks shared by the readers: time order, duplicates, gaps, NaN/inf runs, clipping."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from groanlab.errors import GroanlabError
from groanlab.io import columns, quality


def test_clipped_sine_count_matches_closed_form():
    # x = A sin(2 pi f t) clipped at +-c spends 1 - (2/pi) asin(c/A) of the time clipped
    fs, f, amplitude, c = 100_000.0, 50.0, 3.0, 2.0
    t = np.arange(int(fs)) / fs  # 1 s = 50 periods
    x = np.clip(amplitude * np.sin(2 * np.pi * f * t), -c, c)
    messages = quality.value_problems("pad", x, t, where="rig.csv")
    share = 1 - 2 / np.pi * np.arcsin(c / amplitude)
    counts = [int(m.split("clipped: ")[1].split()[0]) for m in messages if "clipped" in m]
    assert len(counts) == 2  # both rails
    # each rail holds half the clipped time; at most one sample per crossing differs
    for count in counts:
        assert abs(count - share * t.size / 2) <= 2 * 50 + 1


def test_unclipped_signals_are_not_flagged():
    t = np.arange(10_000) / 1e4
    for x in (np.sin(2 * np.pi * 7 * t), np.where(np.sin(2 * np.pi * 7 * t) > 0, 1.0, 0.0),
              np.maximum(0.0, np.sin(2 * np.pi * 7 * t))):  # sine, flag, rest at exactly 0
        assert not [m for m in quality.value_problems("x", x, t, where="f")
                    if "clipped" in m]


def test_nan_runs_and_constant():
    x = np.ones(100)
    x[10:17] = np.nan
    x[50] = np.nan
    msgs = quality.value_problems("a", x, np.arange(100) * 0.01, where="f")
    assert msgs == ["f: channel 'a': 8 NaN sample(s), longest run 7 at t=0.1 s "
                    "(kept as recorded)", "f: channel 'a': constant (1) over 92 samples"]


def test_gap_length_and_duplicates_exact():
    t = np.r_[np.arange(100) * 1e-3, 0.099, 0.25 + np.arange(10) * 1e-3]
    msgs = quality.time_problems(t, where="f")
    assert msgs[0].startswith("f: 1 duplicated timestamp(s), first at t=0.099 s")
    assert "1 gap(s) in time, longest 0.151 s after t=0.099 s" in msgs[1]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 50), min_size=2, max_size=60))
def test_order_time_sorts_or_refuses(steps):
    t = np.cumsum(np.asarray(steps, dtype=float)) * 1e-3
    rng = np.random.default_rng(len(steps))
    if t.size > 3:
        i = int(rng.integers(0, t.size - 1))
        t[[i, i + 1]] = t[[i + 1, i]]  # one local swap
    try:
        order, note = quality.order_time(t, where="f")
    except GroanlabError as exc:
        assert "time goes back" in str(exc)
        return
    sorted_t = t if order is None else t[order]
    assert np.all(np.diff(sorted_t) >= 0)
    assert (order is None) == bool(np.all(np.diff(t) >= 0))
    assert (note is None) == (order is None)


@pytest.mark.parametrize("raw, scale, start", [
    (np.array([1714557600123456789, 1714557600123556789]), None, 1714557600123456789),
    (np.array([1714557600123456, 1714557600123556]), None, 1714557600123456000),
    (np.array([1714557600.5, 1714557601.0]), 1.0, 1714557600500000000),
    (np.array([5.0, 6.0]), None, None),
    (np.array([1e10, 2e10]), 1.0, None),  # beyond int64 ns: relative
])
def test_epoch_detection(raw, scale, start):
    t, found, offset = columns.seconds_from_start(raw, scale)
    assert found == start
    assert t[0] == 0.0 and (offset == 0.0) == (start is not None or raw[0] == 0)


def _times_with_problems(rng: np.random.Generator, n: int) -> np.ndarray:
    """A 1 kHz base with duplicates, gaps and jitter at random places (some on block
    edges of 64 intervals)."""
    dt = np.full(n - 1, 1e-3)
    picks = rng.choice(n - 1, size=12, replace=False)
    dt[picks[:4]] = 0.0  # duplicates
    dt[picks[4:8]] = rng.uniform(5e-3, 5e-2, 4)  # gaps
    dt[[63, 64, 127]] = [0.0, 2e-2, 3e-2]  # on and beside block edges
    dt[picks[8:]] *= 1.0 + rng.uniform(-1e-3, 1e-3, 4)
    return np.concatenate(([0.0], np.cumsum(dt)))


@pytest.mark.parametrize("seed", range(8))
def test_block_wise_time_checks_give_what_the_whole_array_gives(monkeypatch, seed):
    rng = np.random.default_rng(seed)
    t = _times_with_problems(rng, 1000 + seed * 37)
    uniform = np.arange(2000 + seed) / 2000.0
    jittered = uniform + rng.uniform(-1e-9, 1e-9, uniform.size)
    whole = (quality.time_problems(t, where="f"), quality.uniform_rate(uniform),
             quality.uniform_rate(jittered), quality.uniform_rate(t))
    monkeypatch.setattr(quality, "BLOCK", 64)
    blocks = (quality.time_problems(t, where="f"), quality.uniform_rate(uniform),
              quality.uniform_rate(jittered), quality.uniform_rate(t))
    assert blocks == whole
    assert len(whole[0]) == 2  # the duplicates and the gaps are found
    # the rule of recording.uniform_rate, which checks the whole array at once
    from groanlab.recording import uniform_rate

    assert whole[1:] == (uniform_rate(uniform), uniform_rate(jittered), uniform_rate(t))
    assert whole[1] == pytest.approx(2000.0) and whole[3] is None


def test_block_wise_median_step_is_the_strided_sample_of_all_intervals(monkeypatch):
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 250_001))
    forward = np.diff(t)
    monkeypatch.setattr(quality, "MEDIAN_SAMPLE", 1000)
    monkeypatch.setattr(quality, "BLOCK", 777)
    assert quality._typical_forward_step(t, forward.size) == quality.typical_step(forward)
