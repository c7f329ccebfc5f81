"""The scrolling spectrogram's frames: their geometry, byte bound and merged bins."""

from __future__ import annotations

import numpy as np

from groanlab.viz.spectrogram import (
    MAX_BYTES,
    MAX_ROWS,
    SpectrogramLevels,
    merged_bins,
    scrolling_frames,
)


def _levels(n_windows: int, n_bins: int, step_s: float = 0.01) -> SpectrogramLevels:
    t = 0.02 + step_s * np.arange(n_windows)
    f = 25.0 * (1 + np.arange(n_bins))
    level = (np.linspace(0.0, 50.0, n_bins)[:, None]
             + 10.0 * (np.arange(n_windows) % 7 == 0)[None, :])  # every 7th window louder
    return SpectrogramLevels(t, f, level, 60.0, "(1 µm/s²)²")


def test_merged_bins_average_the_power():
    levels = _levels(3, 4)
    power = np.array([[1.0], [3.0], [10.0], [30.0]]) * np.ones((1, 3))
    levels = SpectrogramLevels(levels.t, levels.f, 10 * np.log10(power), 14.8, "x")
    merged = merged_bins(levels, max_rows=2)
    np.testing.assert_allclose(merged.level[:, 0], 10 * np.log10([2.0, 20.0]))
    np.testing.assert_allclose(merged.f, [37.5, 87.5])
    assert merged_bins(levels, max_rows=4) is levels


def test_a_long_wide_band_record_stays_within_the_byte_bound():
    """60 s in 10 ms windows over 512 bins: bins merged to at most MAX_ROWS, frames
    within MAX_BYTES, still covering the record from its start to its end."""
    levels = _levels(6000, 512)
    scroll = scrolling_frames(levels, t_start=0.0)
    height, width = scroll.frames.shape[1:3]
    assert height // scroll.rows_per_bin <= MAX_ROWS
    assert scroll.frames.nbytes <= MAX_BYTES
    assert width == 199 and scroll.centre_column == 99
    assert scroll.times[0] == 0.0 and scroll.times[-1] > 59.0
    step = scroll.windows_per_frame * levels.step_s
    np.testing.assert_allclose(np.diff(scroll.times[1:]), step, rtol=1e-9)
    assert scroll.to_dict()["frame_step_s"] == step


def test_short_record_frames_every_50_ms_and_span_the_record():
    levels = _levels(101, 20)  # 1 s of windows
    scroll = scrolling_frames(levels)
    assert scroll.frames.shape[2] == 101  # the whole record in one frame
    assert scroll.windows_per_frame == 5 and scroll.times[0] == levels.t[0]
    # frame k's centre column is window 5k: frame 2's column 10 left of centre is
    # window 0, frame 0's centre; windows 7 and 10 differ (7 is louder)
    centre = scroll.centre_column
    np.testing.assert_array_equal(scroll.frames[2][:, centre - 10], scroll.frames[0][:, centre])
    np.testing.assert_array_equal(scroll.frames[2][:, centre - 3], scroll.frames[0][:, centre + 7])
    assert not np.array_equal(scroll.frames[2][:, centre], scroll.frames[2][:, centre - 3])
