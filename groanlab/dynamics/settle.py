"""Settled transients: integrate until successive windows of section points agree.

A run is cut into windows of ``settings.duration`` seconds. After a first stretch of at
least :func:`linear_settle_time` (the time the slowest decaying linear mode of steady
sliding takes to fall by ``SETTLE_DECAY``), window after window is integrated until two
successive windows agree (:func:`windows_agree`) or ``MAX_TRANSIENT`` seconds have
passed. The last window is the kept one: its section points are classified
(:func:`groanlab.dynamics.poincare.classify_period`) with the tolerance
``PERIOD_RANGE_FRACTION * (max - min)`` of the reported channel over that window.

Statuses: ``"periodic"`` (period n), ``"equilibrium"`` (the channel no longer moves:
steady sliding or a stuck rest, reported as period 1), ``"aperiodic"`` (settled, no
period up to ``max_period``: chaotic or quasi-periodic), ``"still settling"`` (the
windows never agreed before ``MAX_TRANSIENT``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from groanlab.dynamics.poincare import classify_period, local_maxima
from groanlab.dynamics.sections import Section, highest_frequency_hz, sampled_run
from groanlab.dynamics.stability import stability
from groanlab.engine.simulate import trajectory
from groanlab.errors import ParameterError
from groanlab.models.lumped import Model

#: Factor by which the slowest decaying linear mode must have fallen (1e-3).
SETTLE_DECAY = 1e-3
#: Roots with |Re lambda| below this fraction of max |lambda| are ignored (rigid-body modes).
RIGID_ROOT_RATIO = 1e-6
#: Longest transient a settled run integrates (s).
MAX_TRANSIENT = 20.0
#: Period tolerance as a fraction of the reported channel's range over the kept window.
PERIOD_RANGE_FRACTION = 1e-3
#: Aperiodic windows agree when their section extremes differ by less than this
#: fraction of the channel's range.
APERIODIC_AGREEMENT = 0.05
#: A channel whose range is below this fraction of its magnitude does not move.
EQUILIBRIUM_RATIO = 1e-7
#: Section points a window should hold for the settle test (else windows get longer).
MIN_WINDOW_POINTS = 12
#: Sample rate of maxima sections, times the highest natural frequency.
MAXIMA_RATE_FACTOR = 40.0


def linear_settle_time(model: Model) -> tuple[float, list[str]]:
    """Time (s) the slowest decaying mode of steady sliding takes to fall by SETTLE_DECAY.

    Roots with ``|Re lambda| < RIGID_ROOT_RATIO max |lambda|`` (a rigid-body mode) and
    growing roots are ignored; the time is capped at ``MAX_TRANSIENT``.

    Returns
    -------
    seconds : float
    notes : list of str
        Why the time is what it is when it is capped or undefined.
    """
    try:
        lam = np.asarray(stability(model).sliding.eigenvalues)
    except ParameterError as exc:  # no steady sliding state (or no contact)
        return 0.0, [f"no linear settle time: {exc}"]
    if lam.size == 0:
        return 0.0, []
    floor = RIGID_ROOT_RATIO * float(np.max(np.abs(lam)))
    decaying = -lam.real[lam.real < -floor]
    if decaying.size == 0:
        return 0.0, []
    seconds = math.log(1.0 / SETTLE_DECAY) / float(decaying.min())
    if seconds > MAX_TRANSIENT:
        return MAX_TRANSIENT, [f"the slowest linear mode ({-decaying.min():.4g} 1/s) needs "
                               f"{seconds:.3g} s to fall by {SETTLE_DECAY:g}: capped at "
                               f"{MAX_TRANSIENT:g} s"]
    return seconds, []


@dataclass(frozen=True)
class Window:
    """Section points of one window of a run.

    Attributes
    ----------
    values : array (k,)
        Reported channel at the section points (SI).
    channel : str
        Its name.
    low, high : float
        Minimum and maximum of the channel over the window (SI).
    final_state : array (2n,)
        State at the end of the window.
    """

    values: np.ndarray
    channel: str
    low: float
    high: float
    final_state: np.ndarray

    @property
    def range(self) -> float:
        """``high - low`` (SI of the channel)."""
        return self.high - self.low

    @property
    def tolerance(self) -> float:
        """Period tolerance: PERIOD_RANGE_FRACTION times the channel's range."""
        return PERIOD_RANGE_FRACTION * self.range

    @property
    def still(self) -> bool:
        """Whether the channel no longer moves (an equilibrium)."""
        scale = max(abs(self.high), abs(self.low))
        return self.range <= EQUILIBRIUM_RATIO * scale


def _window_rate(model: Model, section: Section) -> float:
    """Sample rate (Hz) a window of ``section`` is recorded at."""
    return section.fs or MAXIMA_RATE_FACTOR * highest_frequency_hz(model)


def advanced(model: Model, state, duration: float, section: Section, *, rtol: float,
             atol: float) -> np.ndarray:
    """The state after ``duration`` seconds from ``state``: a window's
    ``final_state`` (the same run) without cutting it, for a transient."""
    return trajectory(model, duration=duration, fs=_window_rate(model, section), x0=state,
                      rtol=rtol, atol=atol).y[-1].copy()


def window(model: Model, state, duration: float, section: Section, *, rtol: float,
           atol: float) -> Window:
    """Integrate one window of ``duration`` seconds from ``state`` and cut it: one run
    records the channel at the window's rate and (a ``"crossing"`` section) its crossings
    (:func:`~groanlab.dynamics.sections.sampled_run`)."""
    run = sampled_run(model, duration=duration, fs=_window_rate(model, section),
                      section=section, x0=state, rtol=rtol, atol=atol)
    channel = run.samples
    if section.kind == "maxima":
        level = -np.inf if section.level is None else float(section.level)
        ripple = PERIOD_RANGE_FRACTION * float(np.ptp(channel))
        values = local_maxima(run.t, channel, level=level, prominence=ripple)[1]
    else:
        values = run.crossings.values
    return Window(values, run.crossings.channel, float(np.min(channel)),
                  float(np.max(channel)), run.crossings.final_state)


def classify_window(win: Window, max_period: int):
    """Period verdict of a window's section points (tolerance: ``win.tolerance``)."""
    return classify_period(win.values, rtol=np.finfo(float).tiny, floor=0.0,
                           atol=win.tolerance, max_period=max_period)


def _monotone(values: np.ndarray) -> bool:
    """Whether successive section points only rise or only fall."""
    steps = np.diff(values)
    return steps.size > 0 and bool(np.all(steps > 0) or np.all(steps < 0))


def windows_agree(a: Window, b: Window, max_period: int) -> bool:
    """Whether two successive windows show the same attractor.

    Both still; or both periodic with the same period and the same points (each within
    the period tolerance); or both aperiodic with section extremes and channel ranges
    within ``APERIODIC_AGREEMENT`` of the range, neither window's section points
    monotone (a growing or decaying oscillation is a transient, however slow).
    """
    if a.still and b.still:
        return abs(a.high - b.high) <= PERIOD_RANGE_FRACTION * max(abs(a.high), 1e-300)
    va, vb = classify_window(a, max_period), classify_window(b, max_period)
    tol = max(a.tolerance, b.tolerance)
    if va.period is not None and va.period == vb.period:
        p = va.period
        return bool(np.all(np.abs(np.sort(a.values[-p:]) - np.sort(b.values[-p:])) <= tol))
    if va.aperiodic and vb.aperiodic and a.values.size and b.values.size and not (
            _monotone(a.values) or _monotone(b.values)):
        scale = APERIODIC_AGREEMENT * max(a.range, b.range)
        return (abs(a.range - b.range) <= scale
                and abs(a.values.max() - b.values.max()) <= scale
                and abs(a.values.min() - b.values.min()) <= scale)
    return False


@dataclass(frozen=True)
class SettledRun:
    """A run integrated until settled, and its kept window.

    Attributes
    ----------
    window : Window
        The kept (last) window.
    transient : float
        Time integrated before the kept window (s).
    settled : bool
        Whether two successive windows agreed before ``MAX_TRANSIENT``.
    notes : list of str
    """

    window: Window
    transient: float
    settled: bool
    notes: list[str] = field(default_factory=list)


def settle(model: Model, *, duration: float, section: Section, x0=None, rtol: float,
           atol: float, max_period: int = 64, min_transient: float = 0.0,
           max_transient: float = MAX_TRANSIENT) -> SettledRun:
    """Integrate ``model`` from ``x0`` until two successive windows of ``duration`` agree.

    Parameters
    ----------
    duration : float
        Window length (s); the kept window is the last one. Windows with fewer than
        ``MIN_WINDOW_POINTS`` section points are doubled (within ``max_transient``).
    min_transient : float
        Integrate at least this long before comparing windows (s), beside the linear
        settle time.
    max_transient : float
        Stop comparing after this much time (s): ``settled`` is False then.
    """
    lead, notes = linear_settle_time(model)
    lead = max(lead, float(min_transient))
    state = x0
    elapsed = 0.0
    if lead > 0:
        state = advanced(model, state, lead, section, rtol=rtol, atol=atol)
        elapsed = lead
    span = float(duration)
    previous = window(model, state, span, section, rtol=rtol, atol=atol)
    while previous.values.size < MIN_WINDOW_POINTS and not previous.still and (
            4 * span <= max_transient):
        elapsed += span
        span *= 2  # too few section points to compare: longer windows
        previous = window(model, previous.final_state, span, section, rtol=rtol, atol=atol)
    if span > duration:
        notes = [*notes, f"windows of {span:g} s (fewer than {MIN_WINDOW_POINTS} section "
                         f"points in {duration:g} s)"]
    while True:
        current = window(model, previous.final_state, span, section, rtol=rtol, atol=atol)
        elapsed += span
        if windows_agree(previous, current, max_period):
            return SettledRun(current, elapsed, True, notes)
        if elapsed + span > max(max_transient, lead + span):
            notes = [*notes, f"still settling after {elapsed + span:.4g} s: successive "
                             f"{span:g} s windows of section points disagree"]
            return SettledRun(current, elapsed, False, notes)
        previous = current


def fixed(model: Model, *, duration: float, transient: float, section: Section, x0=None,
          rtol: float, atol: float) -> SettledRun:
    """Integrate a fixed ``transient`` (s), then keep one window of ``duration``."""
    state = x0
    if transient > 0:
        state = advanced(model, state, transient, section, rtol=rtol, atol=atol)
    kept = window(model, state, duration, section, rtol=rtol, atol=atol)
    return SettledRun(kept, float(transient), True, [])


def settled_point(run: SettledRun, max_period: int = 64) -> dict[str, Any]:
    """The diagram point of a run: status, period, tolerance and transient."""
    win = run.window
    verdict = classify_window(win, max_period)
    if win.still:
        status, period = "equilibrium", 1
    elif not run.settled:
        status, period = "still settling", None
    elif verdict.period is not None:
        status, period = "periodic", verdict.period
    else:
        status, period = "aperiodic", None
    return {"status": status, "period": period, "aperiodic": status == "aperiodic",
            "settling": status == "still settling", "n_section_points": verdict.n_points,
            "max_period_checked": verdict.max_period_checked, "tolerance": win.tolerance,
            "transient": run.transient, "notes": list(run.notes)}
