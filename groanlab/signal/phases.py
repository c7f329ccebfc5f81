"""Stick phases as data: intervals, per-sample state, and the summaries derived from them.

:class:`StickPhases` is what every stick detector returns (the pad/disc detector of
:mod:`groanlab.signal.stickslip`, the friction-force events of
:mod:`groanlab.signal.slipevents`, a simulator's stick flag, a relative-velocity
threshold), so the stick fraction, stick-slip frequency and mean durations are computed
one way. Times are seconds from the recording start.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from groanlab.signal.intervals import cycle_rate


@dataclass(frozen=True)
class StickPhases:
    """Stick phases found in one contact.

    Attributes
    ----------
    intervals : ndarray, shape (n, 2)
        Start and end of each stick phase (s from the recording start); the end of a
        phase that does not reach the end of the window is a breakaway.
    mask : ndarray of bool
        Per-sample stick state.
    fs : float
        Sample rate (Hz).
    t0 : float
        Time of the first sample (s).
    rel_vel : ndarray or None
        Relative velocity (m/s), zero in stick.
    rel_acc : ndarray or None
        Relative acceleration after offset and drift removal (m/s²).
    noise : float
        Noise floor (sigma) of the detection quantity (m/s², or m/s for a velocity
        criterion).
    threshold : float
        Breakaway threshold in the same unit.
    confidence : float
        In [0, 1]: how far the slip motion stands above the threshold
        (``1 - threshold / RMS in slip``); falls as the noise rises.
    period_s : float or None
        Cycle period the detector estimated and scaled its minimum durations by (s).
    hum_hz : tuple of float
        Mains-hum lines notched before detection (Hz).
    lowpass_hz, resonance_hz : float or None
        Cutoff of the detection low-pass and the sensor resonance seen (Hz).
    decided_intervals, decided_mask : ndarray or None
        The phases with the edges the detection decided them with, when ``intervals``
        and ``mask`` hold them placed more finely (:mod:`groanlab.signal.edges`); see
        :meth:`decision`.
    """

    intervals: np.ndarray
    mask: np.ndarray
    fs: float
    t0: float
    rel_vel: np.ndarray | None = None
    rel_acc: np.ndarray | None = None
    noise: float = float("nan")
    threshold: float = float("nan")
    confidence: float = float("nan")
    period_s: float | None = None
    hum_hz: tuple[float, ...] = ()
    lowpass_hz: float | None = None
    resonance_hz: float | None = None
    decided_intervals: np.ndarray | None = None
    decided_mask: np.ndarray | None = None

    def decision(self) -> StickPhases:
        """The phases with the detection's own edges: what is judged stick-slip or not
        (:mod:`groanlab.signal.evidence`), which the finer placement of the edges does
        not move."""
        if self.decided_intervals is None or self.decided_mask is None:
            return self
        return replace(self, intervals=self.decided_intervals, mask=self.decided_mask,
                       decided_intervals=None, decided_mask=None)

    @property
    def duration(self) -> float:
        """Length of the analysed window (s)."""
        return self.mask.size / self.fs

    @property
    def t_end(self) -> float:
        """End of the analysed window (s)."""
        return self.t0 + self.duration

    @property
    def n_stick_phases(self) -> int:
        """Number of stick phases."""
        return len(self.intervals)

    @property
    def stick_fraction(self) -> float:
        """Share of the samples in stick, in [0, 1]."""
        return float(self.mask.mean()) if self.mask.size else float("nan")

    @property
    def breakaways(self) -> np.ndarray:
        """Breakaway times (s): ends of stick phases before the end of the window."""
        ends = self.intervals[:, 1] if len(self.intervals) else np.empty(0)
        return ends[ends < self.t_end - 0.5 / self.fs]

    @property
    def stick_slip_frequency_hz(self) -> float:
        """Breakaways per second, ``(n - 1) / (last - first)``; 0 Hz without breakaway."""
        return cycle_rate(self.breakaways, self.duration)

    @property
    def mean_stick_s(self) -> float:
        """Mean duration of the stick phases that lie wholly inside the window (s)."""
        inner = _inner(self.intervals, self.t0, self.t_end, 0.5 / self.fs)
        return float(np.mean(inner[:, 1] - inner[:, 0])) if len(inner) else float("nan")

    @property
    def mean_slip_s(self) -> float:
        """Mean duration of the slips between consecutive stick phases (s)."""
        if len(self.intervals) < 2:
            return float("nan")
        return float(np.mean(self.intervals[1:, 0] - self.intervals[:-1, 1]))


def _inner(intervals: np.ndarray, t_lo: float, t_hi: float, tol: float) -> np.ndarray:
    if not len(intervals):
        return intervals
    keep = (intervals[:, 0] > t_lo + tol) & (intervals[:, 1] < t_hi - tol)
    return intervals[keep]
