"""How well the stick detector pins down the stick features of one recording.

A stick metric compares features (stick fraction, mean stick and slip durations,
breakaways per second) that the stick detector measures cycle by cycle. The segment
spread (:func:`~groanlab.validate.metrics.standard_error`) holds what varies along the
record; what it does not hold is the detector's **resolution**: the edges are placed at
an interpolated crossing of half the jump, not on whole samples, and what stays is the
difference between how the measurement's chain (its anti-alias filter, a mounting
resonance) and the model's converter view shape the jumps. A duration between two
edges is known to ``e = EDGE_SAMPLES / fs`` on each side (:data:`EDGE_SAMPLES`), a share
of a cycle to ``e / T``; the breakaway rate ``(n - 1) / (t_last - t_first)`` to
``e / (t_last - t_first)`` relative. A bias of every edge by the same part of a sample
does not average out over the cycles, so the resolution is not divided by their
number.

The spread of the per-cycle values is not added: it is mostly the motion's own (a
multi-slip cycle of a two-mass system alternates stick phases of 4 and 30 ms), the
same on both sides, and a mean over a patterned sequence is known far better than
``std / sqrt(n)``. A detector that splits or merges phases irregularly makes the
segments' means differ, and so shows in the segment spread (the batch-means estimate
of the uncertainty of a mean of correlated values).

:func:`detection_uncertainty` adds both sides in quadrature; for the relative metrics
the uncertainties are relative to the means. Without at least :data:`MIN_CYCLES`
complete cycles on a side the feature is not pinned down and the uncertainty is
infinite (a finite value is then undecided).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import signal as sps

from groanlab.signal.phases import StickPhases

if TYPE_CHECKING:
    from groanlab.validate.observe import Observation

#: Fewest complete cycles (stick, slip, next stick) a feature is pinned down by.
MIN_CYCLES = 3

#: Standard deviation of a duration between two edges on one side, in samples. Noise-free
#: (``benchmarks/converter_rate.py``), the same engine run's mean slip through the test
#: bench's chain and through the converter view differs by 0.04 samples (10 kHz DAQ
#: chain), 0.20 (5 kHz field IMU, elliptic filter, 2.4 kHz resonance) and 0.23
#: (25.6 kHz catman, elliptic, 9 kHz resonance): 0.2 a side covers that difference of
#: the two sides at one sigma. Whole-sample placement (sqrt(2 / 12) = 0.41) gave the true
#: model's ``mean_slip_error`` a median of 0.11 uncertainties over 79 recordings.
EDGE_SAMPLES = 0.2

#: Metrics that need stick-slip cycles detected in the measurement.
NEEDS_CYCLES: tuple[str, ...] = ("stick_slip_frequency_error", "stick_fraction_difference",
                                 "mean_stick_error", "mean_slip_error",
                                 "limit_cycle_distance")

#: Stick metrics whose uncertainty holds the detector's -> the per-cycle quantity.
DETECTED: dict[str, str] = {
    "stick_fraction_difference": "fraction",
    "mean_stick_error": "stick_s",
    "mean_slip_error": "slip_s",
    "stick_slip_frequency_error": "period_s",
}


@dataclass(frozen=True)
class Cycles:
    """The complete stick-slip cycles of one detection (s, each one per cycle).

    Attributes
    ----------
    stick_s, slip_s, period_s : ndarray
        Stick duration, the slip that follows it, and their sum (stick start to the
        next stick start), s.
    fs : float
        Sample rate of the detection (Hz).
    start_s : ndarray
        Time (s) of each cycle's stick start.
    """

    stick_s: np.ndarray
    slip_s: np.ndarray
    period_s: np.ndarray
    fs: float
    start_s: np.ndarray

    def within(self, t_from: float, t_to: float) -> Cycles:
        """The cycles that start in ``[t_from, t_to)`` (s)."""
        keep = (self.start_s >= t_from) & (self.start_s < t_to)
        return Cycles(self.stick_s[keep], self.slip_s[keep], self.period_s[keep], self.fs,
                      self.start_s[keep])

    @property
    def fraction(self) -> np.ndarray:
        """Stick fraction of each cycle."""
        return self.stick_s / self.period_s

    def __len__(self) -> int:
        return int(self.period_s.size)


def cycles(stick: StickPhases | None) -> Cycles | None:
    """The complete cycles of ``stick`` (None without a detection): from each stick start
    to the next, leaving out a stick phase the window's start cuts (it starts on the
    detection's first sample)."""
    if stick is None:
        return None
    iv = np.asarray(stick.intervals, dtype=float).reshape(-1, 2)
    iv = iv[iv[:, 0] > stick.t0 + 0.5 / stick.fs]
    if len(iv) < 2:
        empty = np.empty(0)
        return Cycles(empty, empty, empty, stick.fs, empty)
    stick_s = iv[:-1, 1] - iv[:-1, 0]
    period_s = np.diff(iv[:, 0])
    return Cycles(stick_s, period_s - stick_s, period_s, stick.fs, iv[:-1, 0])


def cycle_feature(c: Cycles, quantity: str) -> float:
    """One side's ``quantity`` over the cycles ``c``: the stick fraction
    ``sum(stick) / sum(period)`` (``"fraction"``), the mean stick or slip duration
    (``"stick_s"``, ``"slip_s"``, s), or cycles per second ``n / sum(period)``
    (``"period_s"``, Hz); NaN without a cycle."""
    if len(c) == 0:
        return math.nan
    total = float(np.sum(c.period_s))
    if quantity == "fraction":
        return float(np.sum(c.stick_s)) / total
    if quantity == "period_s":
        return len(c) / total
    return float(np.mean(getattr(c, quantity)))


def motion_lag(measured: StickPhases, model: StickPhases, *, max_lag_s: float) -> float:
    """Lag (s) of the model's stick phases behind the measurement's: the shift within
    ``±max_lag_s`` that best lines up the two stick masks (cross-correlation of the
    masks less their means; 0 when they cannot be compared)."""
    a = np.asarray(measured.mask, dtype=float)
    b = np.asarray(model.mask, dtype=float)
    if a.size == 0 or b.size == 0 or measured.fs != model.fs:
        return 0.0
    corr = sps.correlate(b - b.mean(), a - a.mean(), mode="full", method="fft")
    lags = sps.correlation_lags(b.size, a.size, mode="full")
    near = np.abs(lags) <= max_lag_s * measured.fs
    if not np.any(near) or not np.any(corr[near] > 0):
        return 0.0
    best = lags[near][np.argmax(corr[near])]
    return float(best / measured.fs + (model.t0 - measured.t0))


def lagged_edges(measured: StickPhases, model: StickPhases,
                 bounds: list[tuple[float, float]]) -> tuple[np.ndarray, float]:
    """Edges (s) of the measurement's segments, ``len(bounds) + 1`` of them, within the
    span the :func:`motion_lag` (at most one segment) leaves on both sides, and that lag
    (s): the model's segment ``i`` is the measurement's shifted by it."""
    t_from, t_to, k = bounds[0][0], bounds[-1][1], len(bounds)
    lag = motion_lag(measured, model, max_lag_s=(t_to - t_from) / k)
    return np.linspace(t_from + max(0.0, -lag), t_to - max(0.0, lag), k + 1), lag


def segment_values(name: str, measured: StickPhases | None, model: StickPhases | None,
                   bounds: list[tuple[float, float]]) -> list[float]:
    """Stick metric ``name`` on each of ``len(bounds)`` segment pairs of the whole window's
    detections (signed: ``(m - r) / |r|``, or ``m - r`` for the stick fraction; empty for
    a metric the detector does not measure).

    The detector is not run again on a segment, whose few cycles it may not find at
    all: each segment takes the cycles of each side that start in it. The model runs
    from its own start, so its sequence of stick phases is the measurement's shifted
    in time; a segment of a multi-slip pattern (stick phases of 16 to 90 ms repeating
    every 0.24 s) would hold another part of the pattern on each side, and the segments'
    rates differ by 7 % where the whole windows' agree to 0.1 %. So the model's segments
    are cut at the measurement's shifted by :func:`motion_lag` (at most one segment),
    both within the span the shift leaves on both sides, and the pairs hold the same
    stretch of the motion. The spread of these values is the batch-means estimate of
    the whole window's uncertainty.
    """
    quantity = DETECTED.get(name)
    c_r, c_m = cycles(measured), cycles(model)
    if quantity is None or measured is None or model is None or not bounds:
        return []
    assert c_r is not None and c_m is not None  # a detection gives cycles
    edges, lag = lagged_edges(measured, model, bounds)
    out = []
    for a, b in itertools.pairwise(edges):
        r = cycle_feature(c_r.within(a, b), quantity)
        m = cycle_feature(c_m.within(a + lag, b + lag), quantity)
        if quantity == "fraction":
            out.append(m - r)
        else:
            out.append((m - r) / abs(r) if r else math.nan)
    return out


def side_uncertainty(c: Cycles | None, quantity: str) -> float:
    """1-sigma resolution of one side's mean ``quantity`` (``"fraction"``,
    ``"stick_s"``, ``"slip_s"``, ``"period_s"``): absolute for the fraction, relative to
    the mean for the durations and the breakaway rate (``"period_s"``: the first and
    last breakaway over the span between them); infinite with fewer than
    :data:`MIN_CYCLES` cycles."""
    if c is None or len(c) < MIN_CYCLES:
        return math.inf
    edge = EDGE_SAMPLES / c.fs
    if quantity == "period_s":
        return edge / float(np.sum(c.period_s))
    if quantity == "fraction":
        return edge / float(np.mean(c.period_s))
    mean = float(np.mean(getattr(c, quantity)))
    return edge / mean if mean > 0 else math.inf


def detection_uncertainty(name: str, measured: StickPhases | None,
                          model: StickPhases | None, *, ratio: float = 1.0) -> float:
    """The detection part of the uncertainty of stick metric ``name`` (0 for a metric
    the detector does not measure; infinite when a side has too few cycles).

    ``ratio`` is model over measured feature: for a relative error ``m / r - 1`` the
    sides' relative uncertainties ``ε`` give ``|m / r| · sqrt(ε_m² + ε_r²)``; for the
    difference of stick fractions the absolute ones add in quadrature. A breakaway rate
    is the inverse of the mean period, with the same relative uncertainty.
    """
    quantity = DETECTED.get(name)
    if quantity is None:
        return 0.0
    u = math.hypot(side_uncertainty(cycles(measured), quantity),
                   side_uncertainty(cycles(model), quantity))
    if quantity == "fraction" or not math.isfinite(ratio):
        return u
    return abs(ratio) * u


def undetected_reason(name: str, measured: Observation) -> str | None:
    """Why metric ``name`` cannot be judged on this measurement, or None.

    A stick metric needs stick-slip cycles detected in the measurement: without
    :data:`MIN_CYCLES` of them the data cannot tell whether the model's stick phases
    are right, and the metric is undecided (not failed). A model that does not stick
    where the measurement does still fails (its value is NaN).
    """
    if name not in NEEDS_CYCLES:
        return None
    found = cycles(measured.analysis.stick)
    if found is not None and len(found) >= MIN_CYCLES:
        return None
    reason = measured.features.get("stick_fraction_reason")
    return ("the stick detector finds fewer than "
            f"{MIN_CYCLES} stick-slip cycles in the measurement" + (f" ({reason})" if reason
                                                                   else ""))
