"""Spectrogram levels, and the frames of the viewer's scrolling spectrogram (pure numpy).

The report draws :func:`spectrogram_levels` as one figure over the whole record; the
Rerun view logs :func:`scrolling_frames` on the ``time`` timeline: at each step of the
time cursor an image of the spectrogram over :data:`SPAN_S` seconds centred on the
cursor, so the spectrogram scrolls with the time-series views.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab.recording import Signal
from groanlab.viz import content

#: Time span (s) of one frame of the scrolling spectrogram (the whole record if shorter).
SPAN_S = 2.0
#: Time step (s) between frames: how far the time cursor moves before the image changes.
FRAME_STEP_S = 0.05
#: Most frames per spectrogram (the step grows for long records; keeps the .rrd small).
MAX_FRAMES = 600
#: Most bytes of all frames of one spectrogram (RGB, before the .rrd's compression).
MAX_BYTES = 12_000_000
#: Most frequency rows of a frame: finer bins are merged (mean power) above it.
MAX_ROWS = 128
#: Width : height of a frame, reached by drawing each frequency bin as several pixel rows.
ASPECT = 3.0
#: Colour of the columns beyond either end of the record (RGB).
NO_DATA_RGB = (48, 48, 48)


@dataclass(frozen=True)
class SpectrogramLevels:
    """Short-time spectrum of one channel in dB, within a frequency band.

    Attributes
    ----------
    t : ndarray, shape (j,)
        Centre of each short-time window (s from the recording start), uniform.
    f : ndarray, shape (r,)
        Frequencies (Hz), ascending, within the band.
    level : ndarray, shape (r, j)
        Level (dB re ``reference``/Hz); -inf where the power is 0.
    top_db : float
        Highest finite level (dB): the top of the colour scale.
    reference : str
        Reference power of the dB (``"(1 µm/s²)²"``, ISO 1683).
    """

    t: np.ndarray
    f: np.ndarray
    level: np.ndarray
    top_db: float
    reference: str

    @property
    def step_s(self) -> float:
        """Time between two columns (s)."""
        return float(self.t[1] - self.t[0])

    @property
    def range_db(self) -> tuple[float, float]:
        """Bottom and top of the colour scale (dB): ``SPECTROGRAM_RANGE_DB`` below the top."""
        return self.top_db - content.SPECTROGRAM_RANGE_DB, self.top_db


def spectrogram_levels(sig: Signal, *, band_hz: tuple[float, float] | None = None,
                       highpass_hz: float = content.DEFAULT_HIGHPASS_HZ
                       ) -> SpectrogramLevels | None:
    """The spectrogram (dB) of ``sig`` high-passed at ``highpass_hz``, within ``band_hz``
    (Hz; default every bin above 0 Hz). ``None`` when ``sig`` is not uniformly sampled,
    shorter than 64 samples, or the band holds fewer than 2 bins or 2 windows."""
    if not sig.is_uniform or sig.n < 64:
        return None
    t, f, S = content.short_time_spectrum(content.filtered(sig, highpass_hz=highpass_hz) or sig)
    lo, hi = band_hz if band_hz is not None else (f[1], f[-1])
    keep = (f >= lo) & (f <= hi)
    if keep.sum() < 2 or t.size < 2:
        return None
    ref, label = content.level_reference(sig.unit)
    level = content.to_db(S[keep], ref)
    finite = np.isfinite(level)
    top = float(np.max(level[finite])) if finite.any() else 0.0
    return SpectrogramLevels(t, f[keep], level, top, label)


def merged_bins(levels: SpectrogramLevels, max_rows: int = MAX_ROWS) -> SpectrogramLevels:
    """``levels`` with at most ``max_rows`` frequency bins: runs of ``ceil(r / max_rows)``
    adjacent bins merged into one (mean power, at the mean frequency); unchanged when it
    has no more than ``max_rows``."""
    rows = levels.f.size
    group = -(-rows // max_rows)
    if group <= 1:
        return levels
    usable = rows // group * group
    with np.errstate(over="ignore"):
        power = 10.0 ** (levels.level[:usable] / 10.0)
    mean = power.reshape(-1, group, power.shape[1]).mean(axis=1)
    level = content.to_db(mean, 1.0)
    f = levels.f[:usable].reshape(-1, group).mean(axis=1)
    finite = np.isfinite(level)
    top = float(np.max(level[finite])) if finite.any() else levels.top_db
    return SpectrogramLevels(levels.t, f, level, top, levels.reference)


def colour_image(levels: SpectrogramLevels) -> np.ndarray:
    """``levels`` as an RGB image (uint8, shape (r, j, 3)): ``magma`` over
    :attr:`SpectrogramLevels.range_db`, the highest frequency in the top row."""
    from matplotlib import colormaps

    lo, hi = levels.range_db
    scaled = np.clip((levels.level[::-1] - lo) / (hi - lo), 0.0, 1.0)
    return (colormaps["magma"](np.nan_to_num(scaled))[..., :3] * 255).astype(np.uint8)


@dataclass(frozen=True)
class ScrollingFrames:
    """The frames of a scrolling spectrogram on the ``time`` timeline.

    Frame ``k`` is shown from ``times[k]`` (s) until the next one. Its columns are
    consecutive short-time windows ``levels.step_s`` apart; column ``centre_column`` is
    the window nearest to the time cursor, the columns left of it earlier windows and
    right of it later ones (:data:`NO_DATA_RGB` beyond either end of the record). Rows
    run from the highest frequency of ``levels.f`` (top) to the lowest, each frequency
    bin ``rows_per_bin`` pixel rows high.

    Attributes
    ----------
    times : ndarray, shape (k,)
        Time from which each frame is shown (s from the recording start), increasing.
    frames : ndarray, shape (k, height, width, 3)
        The images (uint8 RGB).
    centre_column : int
        Column of the window at the cursor (0-based).
    rows_per_bin : int
        Pixel rows per frequency bin.
    windows_per_frame : int
        Short-time windows the cursor moves from one frame to the next.
    levels : SpectrogramLevels
        The spectrogram the frames show.
    """

    times: np.ndarray
    frames: np.ndarray
    centre_column: int
    rows_per_bin: int
    windows_per_frame: int
    levels: SpectrogramLevels

    @property
    def span_s(self) -> float:
        """Time covered by one frame (s)."""
        return float(self.frames.shape[2] * self.levels.step_s)

    def to_dict(self) -> dict[str, Any]:
        """The frames' geometry (no pixels), SI units."""
        lv = self.levels
        return {"frames": int(self.frames.shape[0]), "width_px": int(self.frames.shape[2]),
                "height_px": int(self.frames.shape[1]), "centre_column": self.centre_column,
                "rows_per_bin": self.rows_per_bin, "span_s": self.span_s,
                "window_step_s": lv.step_s,
                "frame_step_s": self.windows_per_frame * lv.step_s,
                "f_bottom_hz": float(lv.f[0]), "f_top_hz": float(lv.f[-1]),
                "bin_hz": float(lv.f[1] - lv.f[0]),
                "level_range_db": list(lv.range_db), "reference": lv.reference}


def scrolling_frames(levels: SpectrogramLevels, *, t_start: float | None = None,
                     span_s: float = SPAN_S, frame_step_s: float = FRAME_STEP_S,
                     max_frames: int = MAX_FRAMES, max_bytes: int = MAX_BYTES
                     ) -> ScrollingFrames:
    """Cut ``levels`` into frames of about ``span_s`` seconds centred on the time cursor.

    Parameters
    ----------
    levels : SpectrogramLevels
        The spectrogram of the whole record.
    t_start : float, optional
        Start of the record (s); the first frame is shown from there (default: the
        first window's centre).
    span_s : float
        Time covered by one frame (s); at most the record's windows, an odd number of
        columns so that one sits at the cursor.
    frame_step_s : float
        Time between frames (s), a whole number of window steps; larger when the record
        would need more than ``max_frames``.
    max_frames : int
        Upper bound on the number of frames.
    max_bytes : int
        Upper bound on the bytes of all frames (the step grows to keep within it); the
        frequency bins are merged to at most :data:`MAX_ROWS` first.
    """
    levels = merged_bins(levels)
    image = colour_image(levels)
    rows, n_windows = image.shape[:2]
    step = levels.step_s
    width = min(n_windows, max(1, round(span_s / step)))
    width -= 1 - width % 2  # odd: a centre column
    half = width // 2
    rows_per_bin = max(1, min(8, round(width / (ASPECT * rows))))
    frame_bytes = width * rows * rows_per_bin * 3
    per_frame = max(1, round(frame_step_s / step), -(-n_windows // max_frames),
                    -(-n_windows * frame_bytes // max_bytes))
    tall = np.repeat(image, rows_per_bin, axis=0)
    blank = np.broadcast_to(np.array(NO_DATA_RGB, dtype=np.uint8), (tall.shape[0], half, 3))
    padded = np.concatenate([blank, tall, blank], axis=1)
    centres = np.arange(0, n_windows, per_frame)
    frames = np.stack([padded[:, j:j + width] for j in centres])
    times = levels.t[centres] - per_frame * step / 2
    times[0] = levels.t[0] if t_start is None else min(float(t_start), levels.t[0])
    return ScrollingFrames(times, frames, half, rows_per_bin, per_frame, levels)
