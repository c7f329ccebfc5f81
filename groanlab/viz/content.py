"""What the viewers show: pure extraction of traces, stick phases and spectra.

Rerun logging (:mod:`groanlab.viz.rerun_log`), the matplotlib figures
(:mod:`groanlab.viz.plots`) and the HTML report (:mod:`groanlab.viz.report`) all show the
same things; this module picks them out of a :class:`~groanlab.recording.Recording`, its
:class:`~groanlab.analysis.Analysis` and a validation result dict, so that every view
agrees. It also holds the escaping of untrusted names (Markdown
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
from groanlab.analysis import Analysis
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
#: Second colour of a kind: the raw copy of a high-passed trace and the other channels.
SECOND_COLORS: dict[str, tuple[int, int, int]] = {
    "measured": (23, 190, 207),
    "simulated": (255, 127, 14),
}


@dataclass(frozen=True)
class StickIntervals:
    """Stick intervals and breakaway instants of one recording.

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


def typed_analyses(analyses: Mapping[str, Any] | None) -> dict[str, Analysis]:
    """``{"measured": Analysis, "simulated": Analysis}`` checked: each value must be an
    :class:`~groanlab.analysis.Analysis` (a dict cannot say what it is)."""
    found = dict(analyses or {})
    for kind, value in found.items():
        if kind not in KIND_COLORS:
            raise GroanlabError(f"analyses: unknown kind {kind!r} (measured, simulated)")
        if not isinstance(value, Analysis):
            raise GroanlabError(f"analyses[{kind!r}]: expected an Analysis from "
                                f"groanlab.analyze, got {type(value).__name__}")
    return found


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
    if sig.fs is None or sig.n < 32 or highpass_hz >= sig.fs / 2:
        return None
    try:
        return sig.highpass(highpass_hz)
    except GroanlabError:
        return None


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


def stick_intervals(rec: Recording, analysis: Analysis | None = None) -> StickIntervals | None:
    """Stick intervals from the analysis if it found stick phases, else from a ``stick``
    channel.

    Parameters
    ----------
    rec : Recording
        The recording (a simulated one carries a 0/1 ``stick`` channel).
    analysis : Analysis, optional
        Result of :func:`groanlab.analysis.analyze` for ``rec``.

    Returns
    -------
    StickIntervals or None
        ``None`` when neither source knows the stick phases.
    """
    if analysis is not None and analysis.stick is not None:
        return StickIntervals(np.asarray(analysis.stick_intervals, dtype=np.float64).reshape(-1, 2),
                              np.asarray(analysis.breakaways, dtype=np.float64).reshape(-1),
                              "analysis")
    flag = role_signal(rec, "stick")
    if flag is None:
        return None
    intervals = intervals_from_flag(flag.t, flag.values)
    # A stick run that lasts to the end of the recording has no breakaway.
    ends = intervals[:, 1]
    breakaways = ends[ends < flag.t_end] if flag.n else ends
    return StickIntervals(intervals, breakaways, flag.name)


def stick_flag(phases: StickIntervals, t: np.ndarray) -> np.ndarray:
    """0/1 stick state at the times ``t`` from the stick intervals."""
    if phases.n == 0:
        return np.zeros(t.shape, dtype=np.float64)
    order = np.argsort(phases.intervals[:, 0])
    starts, ends = phases.intervals[order, 0], phases.intervals[order, 1]
    idx = np.searchsorted(starts, t, side="right") - 1
    inside = (idx >= 0) & (t <= ends[np.clip(idx, 0, None)])
    return inside.astype(np.float64)


def stick_state(rec: Recording, analysis: Analysis | None, phases: StickIntervals | None, *,
                base: Signal | None = None) -> Signal | None:
    """The 0/1 stick state as a Signal: the analysis's ``stick_signal``, else the stick
    intervals of the analysis sampled on ``base`` (or the first trace channel), else the
    recording's ``stick`` channel. ``None`` when there is none of these."""
    if analysis is not None and analysis.stick_signal is not None:
        return analysis.stick_signal
    if phases is not None and phases.source == "analysis":
        if base is None:
            base = next((s for s in rec if s.role in TRACE_ROLES), None)
        if base is None:
            return None
        return base.derive(stick_flag(phases, base.t), "stick state from the stick intervals",
                           name="stick (analysis)", unit="1", meta={"role": "stick"})
    return role_signal(rec, "stick")


def spectrum(rec: Recording, role: str, analysis: Analysis | None = None, *,
             channel: str | None = None) -> tuple[np.ndarray, np.ndarray, str] | None:
    """PSD ``(f [Hz], S [unit²/Hz], unit)`` of the ``role`` channel.

    The analysis's own (``Analysis.psds[role]``) when it has one, else Welch
    (:meth:`Signal.psd`, about 1 Hz bins). ``None`` when the channel is missing or not
    uniformly sampled.
    """
    sig = role_signal(rec, role, channel=channel)
    unit = sig.unit if sig is not None else ""
    if analysis is not None and role in analysis.psds:
        f, s = analysis.psds[role]
        return np.asarray(f, dtype=float), np.asarray(s, dtype=float), unit
    if sig is None or not sig.is_uniform or sig.n < 16:
        return None
    f, s = sig.psd()
    return f, s, unit


def rel_vel_signal(rec: Recording, analysis: Analysis | None = None) -> Signal | None:
    """The relative sliding velocity: the analysis's ``rel_vel`` Signal, else the channel."""
    if analysis is not None and analysis.rel_vel is not None:
        return analysis.rel_vel
    return role_signal(rec, "rel_vel")


def phase_portrait(rec: Recording, analysis: Analysis | None = None
                   ) -> tuple[Signal, Signal] | None:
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


#: Reference values of dB levels (ISO 1683): acceleration 1 µm/s², sound pressure 20 µPa.
LEVEL_REFERENCES: dict[str, tuple[float, str]] = {"m/s^2": (1e-6, "1 µm/s²"),
                                                  "Pa": (2e-5, "20 µPa")}
#: Dynamic range of the spectrogram colour scale (dB below its maximum).
SPECTROGRAM_RANGE_DB = 60.0
#: Short-time window of the spectrogram (s): resolves bursts at up to about 10 Hz.
SPECTROGRAM_WINDOW_S = 0.04


def level_reference(unit: str) -> tuple[float, str]:
    """Reference power of a dB level and its label: ``(1e-12, "(1 µm/s²)²")`` for m/s²,
    (20 µPa)² for Pa (ISO 1683), else 1 unit²."""
    value, label = LEVEL_REFERENCES.get(unit, (1.0, f"1 {unit or '-'}"))
    return value ** 2, f"({label})²"


def to_db(power: np.ndarray, reference: float) -> np.ndarray:
    """``10 log10(power / reference)`` (dB); -inf where the power is 0."""
    with np.errstate(divide="ignore"):
        return 10.0 * np.log10(np.asarray(power, dtype=float) / reference)


def short_time_spectrum(sig: Signal, *, window_s: float = SPECTROGRAM_WINDOW_S
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t [s], f [Hz], S [unit²/Hz])`` of ``sig``: Hann windows of about ``window_s``
    (a power of two in samples), 75 % overlap, mean removed; ``S`` has shape (f, t) and
    ``t`` is the centre of each window (s from the recording start)."""
    from scipy import signal as sps

    fs = sig.fs
    if fs is None:
        raise GroanlabError(f"{sig.name}: a spectrogram needs a uniformly sampled signal")
    nperseg = int(2 ** round(np.log2(max(fs * window_s, 16))))
    nperseg = min(nperseg, max(16, sig.n // 4))
    f, t, S = sps.spectrogram(sig.values - np.mean(sig.values), fs=fs, window="hann",
                              nperseg=nperseg, noverlap=3 * nperseg // 4, scaling="density")
    return t + sig.t0, f, S


def _bucket_extremes(x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Indices of the minimum and the maximum of ``x`` in each non-empty bucket
    ``[edges[k], edges[k + 1])``, as pairs in index order (shape (buckets, 2))."""
    bounds = [(a, b) for a, b in itertools.pairwise(edges.tolist()) if b > a]
    i_lo = np.array([a + np.argmin(x[a:b]) for a, b in bounds], dtype=np.int64)
    i_hi = np.array([a + np.argmax(x[a:b]) for a, b in bounds], dtype=np.int64)
    return np.column_stack((np.minimum(i_lo, i_hi), np.maximum(i_lo, i_hi)))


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
    edges = np.linspace(0, n, max_points // 2 + 1).astype(np.int64)
    idx = _bucket_extremes(x, edges).reshape(-1)
    return t[idx], x[idx]


#: Points of a spectrum drawn on a log-frequency axis: a min/max pair per bucket of
#: 1/1200 of the axis, about two per pixel column of a report figure (680 px).
LOG_ENVELOPE_POINTS = 2400


def log_envelope(f: np.ndarray, y: np.ndarray, *, max_points: int = LOG_ENVELOPE_POINTS
                 ) -> tuple[np.ndarray, np.ndarray]:
    """A spectrum as it draws on a log-frequency axis: the minimum and the maximum of each
    of ``max_points // 2`` buckets of equal width in ``log f``, in frequency order; where
    a bucket holds one or two bins (low frequencies), those bins as they are. Every peak
    and trough a screen can show stays at its frequency and level.

    Parameters
    ----------
    f : ndarray
        Frequencies (Hz), increasing, positive.
    y : ndarray
        Values at ``f`` (e.g. PSD in unit²/Hz or dB).
    max_points : int
        Upper bound on the returned length.
    """
    f, y = np.asarray(f, dtype=float), np.asarray(y, dtype=float)
    if f.size <= max_points:
        return f, y
    log_edges = np.linspace(np.log(f[0]), np.log(f[-1]), max_points // 2 + 1)
    edges = np.searchsorted(np.log(f), log_edges[1:-1], side="left")
    edges = np.concatenate(([0], edges, [f.size]))
    idx = np.unique(_bucket_extremes(y, edges))
    return f[idx], y[idx]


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
