"""Where the stick phases of a decided set begin and end, to a fraction of a sample.

Stick detection (:mod:`~groanlab.signal.stickslip`) decides which stick phases there
are on a signal smoothed for the decision: a zero-phase Gaussian well below the
mounting resonance and the anti-alias filter's ringing. A slip of a few samples is
spread by that smoothing: its lobes of ``|a|`` come out lower and wider, and the
half-way crossings of the lower lobes lie outside the slip (the stick onsets late and
the breakaways early by up to the smoothing's reach). Once the phases are decided, each
edge is placed on a less-smoothed copy of the same signal, within the smoothing's reach
of the decided edge, so that which phases there are (and every figure judged on them)
stays as decided:

- a stick onset is a step of the friction force (the slip's deceleration stops at
  once), seen through the causal anti-alias filter as its step response: a lobe of
  ``|a|`` falling to zero, then the filter's ringing (an 8th-order Butterworth rings
  at about 15 % of the step). The onset is where the last lobe reaching half the
  window's largest ``|a|`` falls through half its height; the ringing after it, below
  half, is stick;
- a breakaway that jumps (Coulomb friction) is where the first such lobe rises
  through half its height; one that ramps up from zero (a law continuous at zero slip
  speed, Stribeck's ``mu(0+) = mu_H``; :func:`breakaways_ramp`) is the foot of that
  lobe's ramp (:func:`ramp_foot`): a smoothing wider than the ramp turns it into the
  smoothing's own step response, whose foot lies before the ramp's.

Both edges go through the same causal chain, so both carry its group delay (0.19 ms
for an 8th-order Butterworth at 4 kHz); the stick fraction and the breakaway intervals
do not depend on it.
"""

from __future__ import annotations

import numpy as np


def crossing(mag: np.ndarray, i: int, level: float) -> float:
    """Where (fractional sample) ``mag`` crosses ``level`` between samples ``i - 1`` and ``i``."""
    if i <= 0 or i >= mag.size or mag[i] == mag[i - 1]:
        return float(i)
    return float(np.clip(i - 1 + (mag[i - 1] - level) / (mag[i - 1] - mag[i]), i - 1, i))


def ramp_foot(mag: np.ndarray, start: int, peak: int, jump: float) -> float | None:
    """Where (fractional sample) a ramp of ``|a|`` rising to ``jump`` at ``peak`` leaves zero:
    the line through its last crossings of 10 % and 50 % of ``jump`` before ``peak``,
    extrapolated back to zero (steep enough there for the noise to move it little);
    ``None`` without both crossings after ``start``."""
    found = foot_and_slope(mag, start, peak, jump)
    return None if found is None else found[0]


def foot_and_slope(mag: np.ndarray, start: int, peak: int, jump: float
                   ) -> tuple[float, float] | None:
    """:func:`ramp_foot` and the slope (unit of ``mag`` per sample) of its line."""
    crossings = []
    for share in (0.1, 0.5):
        below = np.flatnonzero(mag[start:peak] < share * jump)
        if not below.size:
            return None
        i = start + int(below[-1]) + 1
        crossings.append(crossing(mag, i, share * jump))
    t10, t50 = crossings
    slope = 0.4 * jump / max(t50 - t10, 1e-9)
    return max(float(start), t10 - 0.25 * (t50 - t10)), slope


def _tall_lobes(seg: np.ndarray) -> np.ndarray:
    """Indices of the local maxima of ``seg`` (ends included) reaching half its largest."""
    if seg.size < 2:
        return np.zeros(seg.size, dtype=np.int64)
    left = np.concatenate(([True], seg[1:] >= seg[:-1]))
    right = np.concatenate((seg[:-1] > seg[1:], [True]))
    return np.flatnonzero(left & right & (seg >= 0.5 * seg.max()))


def _onset(mag: np.ndarray, lo: int, hi: int) -> float | None:
    """Where the last tall lobe of ``mag[lo:hi]`` falls through half its height."""
    seg = mag[lo:hi]
    last = int(_tall_lobes(seg)[-1])
    half = 0.5 * float(seg[last])
    below = np.flatnonzero(seg[last:] < half)
    return crossing(mag, lo + last + int(below[0]), half) if below.size else None


def _breakaway(mag: np.ndarray, lo: int, hi: int, *, foot_from: int | None = None
               ) -> float | None:
    """Where the first tall lobe of ``mag[lo:hi]`` rises through half its height; with
    ``foot_from``, the foot of its ramp (:func:`ramp_foot`, crossings after that sample)."""
    seg = mag[lo:hi]
    first = int(_tall_lobes(seg)[0])
    if foot_from is not None:
        return ramp_foot(mag, foot_from, lo + first, float(seg[first]))
    half = 0.5 * float(seg[first])
    below = np.flatnonzero(seg[:first] < half)
    return crossing(mag, lo + int(below[-1]) + 1, half) if below.size else None


def _width(mag: np.ndarray, peak: int, stop: int, jump: float) -> float | None:
    """Samples (fractional, crossings interpolated) ``mag`` takes from 90 % to 10 % of
    ``jump`` going from ``peak`` towards ``stop`` (either side); ``None`` if it does not
    get down to 10 % before ``stop``."""
    seg = mag[peak:stop] if stop > peak else mag[stop + 1:peak + 1][::-1]
    times = []
    for share in (0.9, 0.1):
        level = share * jump
        below = np.flatnonzero(seg < level)
        if not below.size or below[0] == 0:
            return None
        times.append(crossing(seg, int(below[0]), level))
    return float(times[1] - times[0])


def edge_widths(mag: np.ndarray, starts: np.ndarray, ends: np.ndarray, *, reach: int,
                rise: int, jump_level: float) -> tuple[np.ndarray, np.ndarray]:
    """90-10 % widths (samples) of the stick onsets' falls and of the breakaways' rises on
    ``mag``: from the last tall lobe before each decided onset and the first tall lobe
    after each decided breakaway (in the windows :func:`place_edges` looks in), where
    that lobe reaches ``jump_level``.

    Parameters
    ----------
    mag : ndarray
        ``|a|`` (m/s²).
    starts, ends : ndarray of int
        Decided stick phases ``[start, end)`` (samples).
    reach, rise : int
        The windows' half-width about a decided edge and their extent after a decided
        breakaway (samples), as in :func:`place_edges`.
    jump_level : float
        Smallest top of ``|a|`` (m/s²) in a window that is a jump, not noise.

    Returns
    -------
    falls, rises : ndarray
        Widths (fractional samples) of the edges whose lobe gets down to 10 %.
    """
    n = mag.size
    falls, rises = [], []
    for k, (start, end) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
        before = int(ends[k - 1]) if k else 0
        after = int(starts[k + 1]) if k + 1 < len(starts) else n
        lo, hi = max(before, start - reach), min(end, start + reach)
        if start > 0 and hi - lo >= 2 and mag[lo:hi].max() >= jump_level:
            top = lo + int(_tall_lobes(mag[lo:hi])[-1])
            falls.append(_width(mag, top, end, float(mag[top])))
        lo, hi = max(start, end - reach), min(after, end + rise)
        if end < n and hi - lo >= 2 and mag[lo:hi].max() >= jump_level:
            top = lo + int(_tall_lobes(mag[lo:hi])[0])
            rises.append(_width(mag, top, start - 1, float(mag[top])))
    pick = [np.asarray([w for w in ws if w is not None], dtype=np.float64)
            for ws in (falls, rises)]
    return pick[0], pick[1]


#: Breakaways whose median 90-10 % rise takes more than this many times the median fall
#: of the stick onsets ramp rather than jump (:func:`breakaways_ramp`).
RAMP_RISE_RATIO = 1.25


#: Fewest onsets and breakaways whose widths :func:`breakaways_ramp` compares.
MIN_EDGES = 3


def breakaways_ramp(mag: np.ndarray, starts: np.ndarray, ends: np.ndarray, *, reach: int,
                    rise: int, jump_level: float) -> bool | None:
    """Whether the breakaways of the decided stick phases ``[starts, ends)`` ramp up from
    zero rather than jump, judged on ``mag``, a less-smoothed ``|a|`` (:func:`edge_widths`);
    ``None`` when fewer than :data:`MIN_EDGES` onsets or breakaways stand above
    ``jump_level`` (m/s²) there; ``reach`` and ``rise`` (samples) as in
    :func:`place_edges`.

    A stick onset is a step of the acceleration under any friction law (the slip's
    deceleration stops at once), so the onsets' median fall is the step response of the
    chain and the smoothing; a causal filter's ringing after the step only lengthens it.
    A jumping breakaway (Coulomb) rises through the same response; one of a law
    continuous at zero slip speed (Stribeck) rises as the slip grows, longer by its own
    ramp. Judged on the less-smoothed signal, since a detection smoothing wider than
    the ramp hides it: the rise is then about the smoothing's, while the half-way point
    still comes half the ramp late.
    """
    falls, rises = edge_widths(mag, starts, ends, reach=reach, rise=rise,
                               jump_level=jump_level)
    if min(falls.size, rises.size) < MIN_EDGES:
        return None
    return bool(np.median(rises) > RAMP_RISE_RATIO * np.median(falls))


def place_edges(mag: np.ndarray, starts: np.ndarray, ends: np.ndarray, t_starts: np.ndarray,
                t_ends: np.ndarray, *, reach: int, rise: int, jump_level: float,
                ramp: bool) -> tuple[np.ndarray, np.ndarray]:
    """Decided stick phases' edges placed on ``mag``, a less-smoothed ``|a|``.

    Parameters
    ----------
    mag : ndarray
        ``|a|`` (m/s²) smoothed less than the signal the phases were decided on.
    starts, ends : ndarray of int
        Decided phases ``[start, end)`` (samples).
    t_starts, t_ends : ndarray of float
        Their edges (fractional samples), kept where no edge is found on ``mag``.
    reach : int
        How far (samples) the decision's smoothing can move an edge: the window about
        each decided edge the edge is looked for in.
    rise : int
        Samples after a decided breakaway its lobe's top is looked for in.
    jump_level : float
        Smallest top of ``|a|`` (m/s²) in a window that is a jump, not noise.
    ramp : bool
        Breakaways ramp up from zero (:func:`breakaways_ramp`): each is the foot of its
        ramp on ``mag`` (:func:`ramp_foot`).

    Returns
    -------
    t_starts, t_ends : ndarray
        Edges (fractional samples), each phase still inside the slips around it.
    """
    n = mag.size
    t_starts = np.array(t_starts, dtype=np.float64)
    t_ends = np.array(t_ends, dtype=np.float64)
    for k, (start, end) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
        before = int(ends[k - 1]) if k else 0
        if start > 0:
            lo, hi = max(before, start - reach), min(end, start + reach)
            if hi - lo >= 2 and mag[lo:hi].max() >= jump_level:
                found = _onset(mag, lo, hi)
                if found is not None and found < t_ends[k]:
                    t_starts[k] = max(found, t_ends[k - 1] if k else 0.0)
        if end < n:
            after = int(starts[k + 1]) if k + 1 < len(starts) else n
            head = int(np.ceil(t_starts[k]))
            lo, hi = max(head, end - reach), min(after, end + rise)
            if hi - lo >= 2 and mag[lo:hi].max() >= jump_level:
                found = _breakaway(mag, lo, hi, foot_from=head if ramp else None)
                if found is not None and found > t_starts[k]:
                    t_ends[k] = found
    return t_starts, t_ends
