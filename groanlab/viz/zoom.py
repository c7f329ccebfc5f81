"""The zoom window of the time traces: a few stick-slip cycles that can be read.

A whole record holds tens to hundreds of stick-slip cycles; drawn in 700 px none of them
can be seen. The report and the figures therefore show the overlaid traces over a zoom
window: by default :data:`ZOOM_CYCLES` cycles from the breakaway nearest the middle of
the longest groan episode, or the window given as ``--zoom A:B`` (s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab.analysis import Analysis
from groanlab.errors import GroanlabError
from groanlab.recording import Recording
from groanlab.viz import content

#: Stick-slip cycles in the default zoom window.
ZOOM_CYCLES = 5
#: Without breakaways, the zoom window holds this many periods of the groan frequency:
#: 3 to 10 stick-slip cycles whether the PSD peak is the fundamental or its 2nd or 3rd
#: harmonic.
FALLBACK_PERIODS = 10
#: Length of the zoom window when neither cycles nor a groan frequency are known (s).
FALLBACK_ZOOM_S = 0.25


@dataclass(frozen=True)
class ZoomWindow:
    """A time window of the traces (s from the recording start).

    Attributes
    ----------
    t_from, t_to : float
        Start and end (s).
    cycles : float
        Stick-slip cycles inside it (NaN when no cycle is known).
    reason : str
        How it was chosen, for captions.
    """

    t_from: float
    t_to: float
    cycles: float
    reason: str

    @property
    def duration(self) -> float:
        """Length of the window (s)."""
        return self.t_to - self.t_from

    def to_dict(self) -> dict[str, Any]:
        """``{"t_from_s", "t_to_s", "cycles", "reason"}``."""
        return {"t_from_s": self.t_from, "t_to_s": self.t_to, "cycles": self.cycles,
                "reason": self.reason}


def parse_zoom(text: str) -> tuple[float, float]:
    """``"A:B"`` (seconds) as ``(A, B)`` with ``A < B``; a GroanlabError otherwise."""
    parts = str(text).split(":")
    try:
        a, b = (float(p) for p in parts)
    except ValueError:
        raise GroanlabError(f"--zoom {text}: expected A:B in seconds, e.g. 1.2:1.5") from None
    if not (math.isfinite(a) and math.isfinite(b) and a < b):
        raise GroanlabError(f"--zoom {text}: need finite A < B (s)")
    return a, b


def _cycles_in(breakaways: np.ndarray, a: float, b: float) -> float:
    inside = breakaways[(breakaways >= a) & (breakaways <= b)]
    return float(max(inside.size - 1, 0)) if inside.size else math.nan


def choose_zoom(rec: Recording, analysis: Analysis | None = None, *,
                zoom: tuple[float, float] | None = None,
                cycles: int = ZOOM_CYCLES) -> ZoomWindow:
    """The zoom window of ``rec``: ``zoom`` when given, else ``cycles`` cycles from the
    breakaway nearest the middle of the longest episode.

    Parameters
    ----------
    rec : Recording
        The (measured) recording the window is chosen on.
    analysis : Analysis, optional
        Its analysis (episodes, breakaways, stick-slip frequency).
    zoom : (float, float), optional
        Explicit window (s), clipped to the recording.
    cycles : int
        Cycles of the default window.

    Returns
    -------
    ZoomWindow
        Without episodes: ``cycles`` cycles from the breakaway nearest the middle of the
        record; without breakaways: :data:`FALLBACK_PERIODS` periods of the groan
        frequency (else :data:`FALLBACK_ZOOM_S`) where the pad vibrates most.
    """
    start, end = rec.t_start, rec.t_end
    breakaways = (np.sort(np.asarray(analysis.breakaways, dtype=float))
                  if analysis is not None else np.empty(0))
    if zoom is not None:
        a, b = max(zoom[0], start), min(zoom[1], end)
        if a >= b:
            raise GroanlabError(f"--zoom {zoom[0]:g}:{zoom[1]:g} lies outside the recording "
                                f"({start:g} to {end:g} s)")
        return ZoomWindow(a, b, _cycles_in(breakaways, a, b), "as given (--zoom)")
    episodes = analysis.episodes if analysis is not None else ()
    if episodes:
        longest = max(episodes, key=lambda e: e.end_s - e.start_s)
        middle, where = 0.5 * (longest.start_s + longest.end_s), "the longest episode"
        inside = breakaways[(breakaways >= longest.start_s) & (breakaways <= longest.end_s)]
    else:
        middle, where, inside = 0.5 * (start + end), "the record", breakaways
    if inside.size >= 2:
        first = int(np.argmin(np.abs(inside - middle)))
        first = min(first, max(inside.size - 1 - cycles, 0))
        period = float(np.median(np.diff(inside)))
        last = first + cycles
        b = inside[last] if last < inside.size else inside[first] + cycles * period
        a = inside[first] - 0.1 * period  # the stick before the breakaway in view
        a, b = max(a, start), min(b + 0.1 * period, end)
        return ZoomWindow(a, b, _cycles_in(breakaways, a, b),
                          f"{cycles} cycles from the breakaway nearest the middle of {where}")
    f0 = analysis.features.get("groan_frequency_hz") if analysis is not None else None
    if f0 is not None and math.isfinite(f0) and f0 > 0:
        length, how = FALLBACK_PERIODS / f0, f"{FALLBACK_PERIODS} periods of the groan frequency"
    else:
        length, how = FALLBACK_ZOOM_S, f"{FALLBACK_ZOOM_S:g} s"
    length = min(length, end - start)
    a = loudest_start(rec, length)
    if a is None:
        a = max(0.5 * (start + end) - 0.5 * length, start)
        return ZoomWindow(a, a + length, math.nan, f"{how} in the middle of the record")
    return ZoomWindow(a, a + length, math.nan,
                      f"{how} where the pad acceleration is strongest (no breakaways found)")


def loudest_start(rec: Recording, length: float) -> float | None:
    """Start (s) of the ``length``-second window of highest RMS of the high-passed pad
    acceleration (the strongest burst), ``None`` without a uniform pad acceleration."""
    sig = content.role_signal(rec, "pad_accel")
    if sig is None or not sig.is_uniform or sig.n < 64:
        return None
    x = (content.filtered(sig) or sig).values
    width = max(round(length * sig.fs), 1)
    if width >= x.size:
        return sig.t0
    energy = np.concatenate(([0.0], np.cumsum(np.nan_to_num(x) ** 2)))
    window = energy[width:] - energy[:-width]
    return float(sig.t0 + np.argmax(window) / sig.fs)
