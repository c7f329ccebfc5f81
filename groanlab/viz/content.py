"""What the viewers show: pure extraction of traces, stick phases and spectra.

Rerun logging (:mod:`groanlab.viz.rerun_log`), the matplotlib figures
(:mod:`groanlab.viz.plots`) and the HTML report (:mod:`groanlab.viz.report`) all show the
same things; this module picks them out of a :class:`~groanlab.recording.Recording`, an
analysis result (an ``Analysis`` object or its ``to_dict()``) and a validation result
dict, so that every view agrees. It also holds the escaping of untrusted names (Markdown
text, file names) shared by the outputs.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

import groanlab.analysis as analysis_defaults
from groanlab.errors import GroanlabError
from groanlab.recording import Recording, Signal
from groanlab.signal.intervals import runs

#: Roles shown as time traces, in display order (pad and disc first).
TRACE_ROLES: tuple[str, ...] = ("pad_accel", "disc_accel", "rel_vel", "friction_force")

#: Default high-pass cutoff (Hz) for the "filtered" accelerations: the analysis's own
#: (offsets and drift removed, well below the stick-slip frequency).
DEFAULT_HIGHPASS_HZ = analysis_defaults.DEFAULT_HIGHPASS_HZ

#: Display colours (RGB) per kind of recording, shared by Rerun and matplotlib.
KIND_COLORS: dict[str, tuple[int, int, int]] = {
    "measured": (31, 119, 180),
    "simulated": (214, 39, 40),
}
#: Colour of the filtered copy of a measured/simulated trace (a lighter shade).
FILTERED_COLORS: dict[str, tuple[int, int, int]] = {
    "measured": (23, 190, 207),
    "simulated": (255, 127, 14),
}


@dataclass(frozen=True)
class StickMarks:
    """Stick intervals and breakaway instants of one recording, as the viewers mark them.

    (The analysis's own result is :class:`groanlab.signal.phases.StickPhases`.)

    Attributes
    ----------
    intervals : ndarray, shape (k, 2)
        Start and end of each stick phase (s from the recording start).
    breakaways : ndarray, shape (m,)
        Instants where sticking ends and sliding starts (s).
    source : str
        Where they came from: ``"analysis"`` or the name of the ``stick`` channel.
    """

    intervals: np.ndarray
    breakaways: np.ndarray
    source: str

    @property
    def n(self) -> int:
        """Number of stick phases."""
        return int(self.intervals.shape[0])


def kind_of(rec: Recording) -> str:
    """``"simulated"`` for a model run (``meta["synthetic"]``), else ``"measured"``."""
    return "simulated" if rec.meta.get("synthetic") else "measured"


def role_signal(rec: Recording, role: str, *, channel: str | None = None) -> Signal | None:
    """The signal playing ``role`` (or the named ``channel``), ``None`` if absent.

    Parameters
    ----------
    rec : Recording
        Where to look.
    role : str
        One of :data:`groanlab.recording.ROLES`.
    channel : str, optional
        An explicit channel name that overrides the role lookup (``--pad CH``).
    """
    if channel is not None:
        return rec[channel]
    for sig in rec:
        if sig.role == role:
            return sig
    return None


def filtered(sig: Signal, *, highpass_hz: float = DEFAULT_HIGHPASS_HZ) -> Signal | None:
    """``sig`` high-passed at ``highpass_hz``, or ``None`` when it cannot be (non-uniform,
    too short for the filter, or a cutoff above Nyquist)."""
    if not sig.is_uniform or sig.n < 32 or highpass_hz >= sig.fs / 2:
        return None
    try:
        return sig.highpass(highpass_hz)
    except GroanlabError:
        return None


def _field(obj: Any, *names: str) -> Any:
    """The first of ``names`` present as a key (mapping) or attribute (object)."""
    for name in names:
        if isinstance(obj, Mapping):
            if obj.get(name) is not None:
                return obj[name]
        elif getattr(obj, name, None) is not None:
            return getattr(obj, name)
    return None


def _as_intervals(value: Any) -> np.ndarray:
    """Stick intervals as a (k, 2) float array from pairs or ``{"start_s", "end_s"}``."""
    rows = []
    for item in value:
        if isinstance(item, Mapping):
            start = _field(item, "start_s", "start", "t_start")
            end = _field(item, "end_s", "end", "t_end")
        else:
            start, end = item
        rows.append((float(start), float(end)))
    return np.asarray(rows, dtype=np.float64).reshape(-1, 2)


def intervals_from_flag(t: np.ndarray, flag: np.ndarray) -> np.ndarray:
    """Runs of ``flag > 0.5`` as (k, 2) ``[start, end]`` times (s).

    Parameters
    ----------
    t : ndarray
        Sample times (s).
    flag : ndarray
        Stick state per sample (1 stick, 0 slip).

    Returns
    -------
    ndarray, shape (k, 2)
        First and last sample time of each stick run.
    """
    bounds = runs(np.asarray(flag) > 0.5)
    return np.column_stack((t[bounds[:, 0]], t[bounds[:, 1] - 1])) if len(bounds) \
        else np.empty((0, 2))


def stick_phases(rec: Recording, analysis: Any = None) -> StickMarks | None:
    """Stick phases from the analysis if it has them, else from a ``stick`` channel.

    Parameters
    ----------
    rec : Recording
        The recording (a simulated one carries a 0/1 ``stick`` channel).
    analysis : Analysis or dict, optional
        Result of ``groanlab.analysis.analyze``: a ``stick`` / ``stick_phases`` object with
        ``intervals`` and ``breakaways`` (s), or ``stick_intervals`` pairs and
        ``breakaways`` in a dict.

    Returns
    -------
    StickMarks or None
        ``None`` when neither source knows the stick phases.
    """
    if analysis is not None:
        raw = _field(analysis, "stick", "stick_phases", "stick_intervals")
        if raw is not None:
            # a StickPhases-like object (intervals + breakaways) or a list of pairs
            holder = raw if hasattr(raw, "intervals") else analysis
            intervals = _as_intervals(getattr(raw, "intervals", raw))
            brk = _field(holder, "breakaways", "breakaway_times", "breakaway_times_s")
            breakaways = (intervals[:, 1] if brk is None
                          else np.asarray(brk, dtype=np.float64).reshape(-1))
            return StickMarks(intervals, breakaways, "analysis")
    flag = role_signal(rec, "stick")
    if flag is None:
        return None
    intervals = intervals_from_flag(flag.t, flag.values)
    # A stick run that lasts to the end of the recording has no breakaway.
    ends = intervals[:, 1]
    breakaways = ends[ends < flag.t_end] if flag.n else ends
    return StickMarks(intervals, breakaways, flag.name)


def stick_flag(phases: StickMarks, t: np.ndarray) -> np.ndarray:
    """0/1 stick state at the times ``t`` from the stick intervals."""
    if phases.n == 0:
        return np.zeros(t.shape, dtype=np.float64)
    order = np.argsort(phases.intervals[:, 0])
    starts, ends = phases.intervals[order, 0], phases.intervals[order, 1]
    idx = np.searchsorted(starts, t, side="right") - 1
    inside = (idx >= 0) & (t <= ends[np.clip(idx, 0, None)])
    return inside.astype(np.float64)


def stick_state(rec: Recording, analysis: Any, phases: StickMarks | None, *,
                base: Signal | None = None) -> Signal | None:
    """The 0/1 stick state as a Signal: the analysis's ``stick_signal``, else the stick
    intervals of the analysis sampled on ``base`` (or the first trace channel), else the
    recording's ``stick`` channel. ``None`` when there is none of these."""
    if analysis is not None:
        sig = _field(analysis, "stick_signal")
        if isinstance(sig, Signal):
            return sig
    if phases is not None and phases.source == "analysis":
        if base is None:
            base = next((s for s in rec if s.role in TRACE_ROLES), None)
        if base is None:
            return None
        return base.derive(stick_flag(phases, base.t), "stick state from the stick intervals",
                           name="stick (analysis)", unit="1", meta={"role": "stick"})
    return role_signal(rec, "stick")


def spectrum(rec: Recording, role: str, analysis: Any = None, *,
             channel: str | None = None) -> tuple[np.ndarray, np.ndarray, str] | None:
    """PSD ``(f [Hz], S [unit²/Hz], unit)`` of the ``role`` channel.

    Taken from the analysis when it carries one (``psd`` / ``psds[role]`` as ``(f, S)`` or
    ``{"f": ..., "S": ...}``), else computed with :meth:`Signal.psd` (Welch). ``None``
    when the channel is missing or not uniformly sampled.
    """
    sig = role_signal(rec, role, channel=channel)
    unit = sig.unit if sig is not None else ""
    if analysis is not None:
        table = _field(analysis, "psds")
        found = table.get(role) if isinstance(table, Mapping) else None
        if found is None and role == "pad_accel":
            found = _field(analysis, "psd")
        if found is not None:
            f, s = ((found["f"], found["S"]) if isinstance(found, Mapping) else found)
            return np.asarray(f, dtype=float), np.asarray(s, dtype=float), unit
    if sig is None or not sig.is_uniform or sig.n < 16:
        return None
    f, s = sig.psd()
    return f, s, unit


def rel_vel_signal(rec: Recording, analysis: Any = None) -> Signal | None:
    """The relative sliding velocity: the analysis's ``rel_vel`` Signal, else the channel."""
    if analysis is not None:
        sig = _field(analysis, "rel_vel")
        if isinstance(sig, Signal):
            return sig
    return role_signal(rec, "rel_vel")


def phase_portrait(rec: Recording, analysis: Any = None) -> tuple[Signal, Signal] | None:
    """``(displacement, velocity)`` for a phase portrait / limit cycle.

    Relative sliding velocity against its time integral (relative displacement) with the
    linear trend removed (the mean sliding drift, so a limit cycle closes) when
    ``rel_vel`` is known; else pad velocity against pad displacement, integrating the pad
    acceleration where needed. ``None`` when none of these exist.
    """
    vel = rel_vel_signal(rec, analysis)
    if vel is None:
        vel = role_signal(rec, "pad_vel")
        if vel is None:
            acc = role_signal(rec, "pad_accel")
            if acc is None or not acc.is_uniform:
                return None
            vel = acc.integrate(highpass_hz=DEFAULT_HIGHPASS_HZ)
        disp = role_signal(rec, "pad_disp")
        if disp is not None and disp.n == vel.n:
            return disp, vel
    if not vel.is_uniform:
        vel = vel.resample(vel.rate)
    return vel.integrate().detrend(kind="linear"), vel


def envelope(t: np.ndarray, x: np.ndarray, *, max_points: int = 4000) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    """At most ``max_points`` samples that draw like all of them: the minimum and the
    maximum of each of ``max_points // 2`` equal buckets, in time order.

    Parameters
    ----------
    t, x : ndarray
        Sample times (s) and values.
    max_points : int
        Upper bound on the returned length (a line drawn at a few thousand pixels wide).
    """
    n = x.size
    if n <= max_points:
        return t, x
    buckets = max_points // 2
    edges = np.linspace(0, n, buckets + 1).astype(np.int64)
    bounds = list(itertools.pairwise(edges.tolist()))
    i_lo = np.array([a + np.argmin(x[a:b]) for a, b in bounds])
    i_hi = np.array([a + np.argmax(x[a:b]) for a, b in bounds])
    first = np.minimum(i_lo, i_hi)
    second = np.maximum(i_lo, i_hi)
    idx = np.column_stack((first, second)).reshape(-1)
    return t[idx], x[idx]


def format_value(value: Any, digits: int = 4) -> str:
    """A value for display: numbers to ``digits`` significant digits, ``-`` for None and
    NaN/inf, ``yes``/``no`` for booleans, anything else as ``str``."""
    if value is None:
        return "-"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | float | np.integer | np.floating):
        return f"{value:.{digits}g}" if np.isfinite(value) else "-"
    return str(value)


#: Outcomes of a metric and of a verdict (the CSS classes of the reports).
VERDICTS: tuple[str, ...] = ("pass", "fail", "undecided")


def metric_status(metric: Mapping[str, Any]) -> str:
    """``"pass"``, ``"fail"`` or ``"undecided"`` of a metric row (``status``, else ``pass``)."""
    outcome = metric.get("status")
    if outcome in VERDICTS:
        return outcome
    return "pass" if metric.get("pass") else "fail"


def verdict_line(validation: Mapping[str, Any]) -> str:
    """``"FAIL (9 passed / 2 failed / 1 undecided)"`` for a validation dict."""
    metrics = validation.get("metrics", {}) or {}
    outcomes = [metric_status(m) for m in metrics.values()]
    verdict = str(validation.get("verdict", "")).upper() or "NO VERDICT"
    return (f"{verdict} ({outcomes.count('pass')} passed / {outcomes.count('fail')} failed"
            f" / {outcomes.count('undecided')} undecided)")


_MD_SPECIAL = re.compile(r"([\\`*_{}\[\]()#+\-.!|<>~&])")


def markdown_escape(text: Any) -> str:
    """``text`` safe inside Markdown: special characters backslash-escaped, one line.

    Names read from files (``<script>alert(1)</script>``) then show literally in Rerun's
    Markdown text documents instead of being interpreted.
    """
    one_line = " ".join(str(text).split())
    return _MD_SPECIAL.sub(r"\\\1", one_line)


_UNSAFE_FILE_CHARS = re.compile(r"[^A-Za-z0-9._-]+")


def safe_filename(name: Any, *, default: str = "recording", max_len: int = 100) -> str:
    """A file name derived from ``name`` that cannot leave its folder.

    Path separators, ``..``, control and other unusual characters become ``_``; leading
    dots are dropped (no hidden files, no ``..``); an empty result becomes ``default``.

    Examples
    --------
    >>> safe_filename("../../x")
    'x'
    >>> safe_filename("<script>alert(1)</script>")
    'script_alert_1_script'
    """
    stem = _UNSAFE_FILE_CHARS.sub("_", str(name))
    stem = re.sub(r"\.{2,}", "_", stem).strip("._-")
    return (stem[:max_len].rstrip("._-") or default)
