"""Signal and Recording: the one central data object of groanlab.

A :class:`Signal` is one channel: samples in SI units on a time base that is either
uniform (``fs`` and ``t0``) or explicit (``time``, float64 seconds from the start of the
recording). Signals are immutable; every processing method returns a new Signal whose
``history`` has one more line.

A :class:`Recording` is an ordered set of named Signals with recording-level metadata:
the source file, the absolute start time (epoch ns), operating conditions (brake
pressure, speed) and the channel roles (which channel is the pad accelerometer, ...).
"""

from __future__ import annotations

import dataclasses
import mmap
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import pandas as pd

from groanlab._util.limits import check_samples
from groanlab.errors import ChannelError, GroanlabError, ParameterError
from groanlab.signal import filters, spectral

#: Channel roles: what a channel means physically (docs/design.md "Data model").
ROLES: tuple[str, ...] = (
    "pad_accel",
    "disc_accel",
    "pad_vel",
    "disc_vel",
    "pad_disp",
    "disc_disp",
    "rel_vel",
    "friction_force",
    "brake_pressure",
    "wheel_speed",
    "vehicle_speed",
    "microphone",
    "temperature",
    "stick",
)

#: ``"Pad accel X [m/s^2]"``, ``"t (ms)"``: a channel name followed by its unit.
_NAME_WITH_UNIT = re.compile(r"^(?P<name>.*?)\s*[\[(](?P<unit>[^\[\]()]*)[\])]\s*$")

#: Relative tolerance on sample spacing below which a time base counts as uniform.
UNIFORM_RTOL = 1e-6


def _memory_mapped(arr: np.ndarray) -> bool:
    """Whether ``arr`` (or an array it views) maps a file (``np.memmap``, ``mmap``)."""
    base: Any = arr
    while base is not None:
        if isinstance(base, np.memmap | mmap.mmap):
            return True
        base = getattr(base, "base", None)
    return False


def _writable_somewhere(arr: np.ndarray) -> bool:
    """Whether ``arr`` or any array it views can be written to."""
    base: Any = arr
    while isinstance(base, np.ndarray):
        if base.flags.writeable:
            return True
        base = base.base
    return False


def _frozen_array(values: Any, dtype=np.float64) -> np.ndarray:
    """``values`` as a read-only ``dtype`` array nobody else can change.

    An array the caller could still write to (directly or through the array it views) is
    copied; read-only arrays (another Signal's values) and memory-mapped files are
    viewed, not copied.
    """
    arr = np.asarray(values, dtype=dtype)
    if isinstance(values, np.ndarray):  # converted to dtype: a new array of our own
        fresh = not np.may_share_memory(arr, values)
    else:  # a list is copied; a pandas Series or a buffer may hand out its own memory
        fresh = isinstance(values, list | tuple)
    if fresh or (_writable_somewhere(arr) and not _memory_mapped(arr)):
        owned = arr if fresh else arr.copy()
        owned.flags.writeable = False
        return owned
    view = arr.view()
    view.flags.writeable = False
    return view


def uniform_spacing(t: np.ndarray) -> tuple[float, float] | None:
    """The mean interval of ``t`` and the deviation from it (both s) a uniform grid may
    show: :data:`UNIFORM_RTOL` of the interval plus float64 rounding of the absolute
    times; ``None`` for fewer than two samples or a non-increasing span.

    Parameters
    ----------
    t : ndarray
        Sample times in seconds, increasing.
    """
    if t.size < 2:
        return None
    mean = float((t[-1] - t[0]) / (t.size - 1))
    if mean <= 0:
        return None
    tol = UNIFORM_RTOL * mean + 4 * np.finfo(np.float64).eps * max(abs(t[0]), abs(t[-1]))
    return mean, float(tol)


def uniform_rate(t: np.ndarray) -> float | None:
    """Sample rate (Hz) of ``t`` if its spacing is uniform (:func:`uniform_spacing`),
    else ``None``.

    Parameters
    ----------
    t : ndarray
        Sample times in seconds, increasing.
    """
    spacing = uniform_spacing(t)
    if spacing is None:
        return None
    mean, tol = spacing
    return 1.0 / mean if np.max(np.abs(np.diff(t) - mean)) <= tol else None


@dataclass(frozen=True, eq=False)
class Signal:
    """One channel of a recording, in SI units.

    Parameters
    ----------
    name : str
        Channel name as in the source (``column``, ``topic:field.path`` or ``variable``).
    values : array_like
        Samples (1-D), in ``unit``.
    unit : str
        SI unit of ``values`` (``m/s^2``, ``m/s``, ``m``, ``N``, ``rad/s`` ...).
    fs : float, optional
        Sample rate in Hz for a uniform time base (then ``time`` is ``None``).
    t0 : float
        Time of the first sample in seconds from the recording start (uniform base).
    time : array_like, optional
        Explicit sample times in seconds from the recording start (non-uniform base).
    meta : mapping
        Free metadata: ``role``, ``source``, ``calibration``, ``raw_unit`` ...
    history : tuple of str
        Processing steps applied so far, oldest first.
    """

    name: str
    values: np.ndarray
    unit: str = ""
    fs: float | None = None
    t0: float = 0.0
    time: np.ndarray | None = None
    meta: Mapping[str, Any] = field(default_factory=dict)
    history: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        values = _frozen_array(self.values)
        if values.ndim != 1:
            raise GroanlabError(f"channel {self.name!r}: values must be 1-D, got {values.shape}")
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))
        object.__setattr__(self, "history", tuple(self.history))
        if (self.fs is None) == (self.time is None):
            raise GroanlabError(f"channel {self.name!r}: give exactly one of fs or time")
        if self.fs is not None:
            if not np.isfinite(self.fs) or self.fs <= 0:
                raise GroanlabError(
                    f"channel {self.name!r}: sample rate must be > 0, got {self.fs}")
            object.__setattr__(self, "fs", float(self.fs))
            object.__setattr__(self, "t0", float(self.t0))
        else:
            time = _frozen_array(self.time)
            if time.shape != values.shape:
                raise GroanlabError(
                    f"channel {self.name!r}: {time.size} times for {values.size} samples"
                )
            object.__setattr__(self, "time", time)
            object.__setattr__(self, "t0", float(time[0]) if time.size else 0.0)

    def __reduce__(self):  # meta is a read-only proxy, which pickle cannot copy
        return (type(self), (self.name, self.values, self.unit, self.fs, self.t0, self.time,
                             dict(self.meta), self.history))

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_times(cls, name: str, t: Any, values: Any, **kwargs: Any) -> Signal:
        """Build a Signal from sample times, choosing a uniform base when ``t`` is uniform.

        Parameters
        ----------
        name : str
            Channel name.
        t : array_like
            Sample times in seconds from the recording start.
        values : array_like
            Samples.
        **kwargs
            ``unit``, ``meta``, ``history`` as for :class:`Signal`.
        """
        t = np.asarray(t, dtype=np.float64)
        fs = uniform_rate(t)
        if fs is not None:
            return cls(name, values, fs=fs, t0=float(t[0]), **kwargs)
        return cls(name, values, time=t, **kwargs)

    def derive(self, values: Any, step: str, **changes: Any) -> Signal:
        """A new Signal with ``values`` and ``step`` appended to the history.

        Parameters
        ----------
        values : array_like
            New samples (same time base unless ``fs``/``t0``/``time`` are changed).
        step : str
            One line describing the processing step, e.g. ``"highpass 5 Hz, order 4"``.
        **changes
            Other fields to replace (``name``, ``unit``, ``fs``, ``t0``, ``time``, ``meta``).
        """
        return dataclasses.replace(
            self, values=values, history=(*self.history, step), **changes
        )

    # ----------------------------------------------------------------- time base
    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.values.size)

    @property
    def is_uniform(self) -> bool:
        """True if the time base is uniform (``fs`` is set)."""
        return self.fs is not None

    @property
    def t(self) -> np.ndarray:
        """Sample times in seconds from the recording start (computed for uniform bases)."""
        if self.time is not None:
            return self.time
        return self.t0 + np.arange(self.n) / self.rate

    @property
    def t_end(self) -> float:
        """Time of the last sample (s)."""
        if self.n == 0:
            return self.t0
        return float(self.time[-1]) if self.time is not None else self.t0 + (self.n - 1) / self.rate

    @property
    def duration(self) -> float:
        """Time from the first to the last sample (s)."""
        return self.t_end - self.t0

    @property
    def rate(self) -> float:
        """Sample rate (Hz): ``fs``, or the mean rate of a non-uniform base."""
        if self.fs is not None:
            return self.fs
        if self.n < 2 or self.duration <= 0:
            return float("nan")
        return (self.n - 1) / self.duration

    @property
    def role(self) -> str | None:
        """Physical role of the channel (one of :data:`ROLES`), if known."""
        return self.meta.get("role")

    def _require_uniform(self, what: str) -> float:
        if self.fs is None:
            raise GroanlabError(
                f"channel {self.name!r}: {what} needs a uniform sample rate; "
                "call .resample(fs) first"
            )
        return self.fs

    # ----------------------------------------------------------------- selection
    def window(self, t_from: float | None = None, t_to: float | None = None) -> Signal:
        """Samples with ``t_from <= t <= t_to`` (seconds; ``None`` = open end)."""
        lo, hi = _window_indices(self, t_from, t_to)
        if lo == 0 and hi == self.n:
            return self
        step = f"window {_fmt_opt(t_from)}..{_fmt_opt(t_to)} s"
        if self.time is not None:
            return self.derive(self.values[lo:hi], step, time=self.time[lo:hi])
        return self.derive(self.values[lo:hi], step, t0=self.t0 + lo / self.rate)

    def resample(self, fs: float | None = None, *, t: np.ndarray | None = None) -> Signal:
        """Linear interpolation onto a uniform rate ``fs`` or onto the times ``t``.

        Parameters
        ----------
        fs : float, optional
            New uniform sample rate (Hz), starting at this signal's first sample.
        t : ndarray, optional
            Explicit target times (s). Exactly one of ``fs`` and ``t`` is given.
        """
        if (fs is None) == (t is None):
            raise GroanlabError("resample: give exactly one of fs or t")
        if fs is not None:
            if not (np.isfinite(fs) and fs > 0):
                raise GroanlabError(f"resample of {self.name!r}: rate {fs} Hz must be a "
                                    "positive finite number")
            n = check_samples(np.floor(self.duration * fs + 1e-9) + 1,
                              f"resample of {self.name!r} ({self.duration:g} s) to {fs:g} Hz")
            target = self.t0 + np.arange(n) / fs
            values = np.interp(target, self.t, self.values)
            return self.derive(values, f"resample linear to {fs:g} Hz", fs=fs, t0=self.t0,
                               time=None)
        target = np.asarray(t, dtype=np.float64)
        values = np.interp(target, self.t, self.values)
        rate = uniform_rate(target)
        if rate is not None:
            return self.derive(values, f"resample linear to {rate:g} Hz", fs=rate,
                               t0=float(target[0]), time=None)
        return self.derive(values, f"resample linear onto {target.size} times", fs=None,
                           time=target)

    # ----------------------------------------------------------------- processing
    def scaled(self, factor: float, *, unit: str | None = None, step: str | None = None) -> Signal:
        """Values multiplied by ``factor`` (e.g. a calibration), optionally a new unit."""
        return self.derive(self.values * factor, step or f"scale x{factor:g}",
                           unit=self.unit if unit is None else unit)

    def highpass(self, cutoff: float, *, order: int = 4) -> Signal:
        """Zero-phase Butterworth high-pass at ``cutoff`` Hz (see :func:`filters.highpass`)."""
        fs = self._require_uniform("highpass")
        return self.derive(filters.highpass(self.values, fs, cutoff, order=order),
                           f"highpass {cutoff:g} Hz, Butterworth order {order}, zero-phase")

    def lowpass(self, cutoff: float, *, order: int = 4) -> Signal:
        """Zero-phase Butterworth low-pass at ``cutoff`` Hz (see :func:`filters.lowpass`)."""
        fs = self._require_uniform("lowpass")
        return self.derive(filters.lowpass(self.values, fs, cutoff, order=order),
                           f"lowpass {cutoff:g} Hz, Butterworth order {order}, zero-phase")

    def bandpass(self, low: float, high: float, *, order: int = 4) -> Signal:
        """Zero-phase Butterworth band-pass ``low``..``high`` Hz."""
        fs = self._require_uniform("bandpass")
        return self.derive(filters.bandpass(self.values, fs, low, high, order=order),
                           f"bandpass {low:g}-{high:g} Hz, Butterworth order {order}, zero-phase")

    def detrend(self, *, kind: str = "linear") -> Signal:
        """Remove the mean (``kind="constant"``) or a least-squares line (``"linear"``)."""
        return self.derive(filters.detrend(self.values, kind=kind), f"detrend {kind}")

    def integrate(self, *, highpass_hz: float | None = None, order: int = 4) -> Signal:
        """Integrate once in time (acceleration -> velocity -> displacement).

        Parameters
        ----------
        highpass_hz : float, optional
            Remove drift with a zero-phase high-pass at this cutoff (Hz) after integrating.
        order : int
            Butterworth order of that high-pass.
        """
        fs = self._require_uniform("integrate")
        values = filters.integrate(self.values, fs, highpass_hz=highpass_hz, order=order)
        step = "integrate (trapezoidal)"
        if highpass_hz:
            step += f", linear detrend, highpass {highpass_hz:g} Hz order {order}"
        return self.derive(values, step, unit=integrated_unit(self.unit))

    def psd(self, *, nperseg: int | None = None, window: str = "hann",
            detrend: str = "constant", noverlap: int | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
        """One-sided Welch power spectral density (:func:`groanlab.signal.spectral.welch_psd`).

        Parameters
        ----------
        nperseg : int, optional
            Segment length (samples); default about 1 Hz bins
            (:func:`groanlab.signal.spectral.default_nperseg`).
        window : str
            Window of each segment (:func:`scipy.signal.get_window` name).
        detrend : {"constant", "linear", "none"}
            Per-segment detrending.
        noverlap : int, optional
            Overlap of the segments (samples); default half a segment.

        Returns
        -------
        f : ndarray
            Frequencies (Hz), 0 to fs/2.
        S : ndarray
            PSD in ``unit``²/Hz.
        """
        fs = self._require_uniform("psd")
        return spectral.welch_psd(self.values, fs, nperseg=nperseg, window=window,
                                  detrend=detrend, noverlap=noverlap)

    # ----------------------------------------------------------------- display
    def summary(self) -> str:
        """One line: name, role, unit, samples, rate, time span, range, processing steps."""
        finite = self.values[np.isfinite(self.values)]
        span = (f"{finite.min():.4g} .. {finite.max():.4g} {self.unit or '-'}" if finite.size
                else "no finite value")
        rate = f"{self.fs:g} Hz" if self.fs is not None else f"~{self.rate:.4g} Hz (non-uniform)"
        return (f"{self.name!r} [{self.role or 'no role'}] {self.n} samples at {rate}, "
                f"{self.t0:.4g} .. {self.t_end:.4g} s, {span}, "
                f"{len(self.history)} processing steps")

    def __repr__(self) -> str:
        lines = [f"Signal {self.summary()}"]
        lines += [f"  {i + 1}. {step}" for i, step in enumerate(self.history[:REPR_LINES])]
        if len(self.history) > REPR_LINES:
            lines.append(f"  ... {len(self.history) - REPR_LINES} more steps")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        return html_table(f"Signal {self.name}", ("field", "value"),
                          [("role", self.role or "-"), ("unit", self.unit or "-"),
                           ("samples", str(self.n)), ("rate (Hz)", f"{self.rate:.6g}"),
                           ("time (s)", f"{self.t0:.6g} .. {self.t_end:.6g}"),
                           *((f"step {i + 1}", h) for i, h in enumerate(self.history))])


#: Rows a ``repr`` lists before "... N more" (so that it fits one screen).
REPR_LINES = 20


def html_table(title: str, header: Sequence[str], rows: Sequence[Sequence[str]], *,
               more: int = 0) -> str:
    """A small escaped HTML table for notebooks (``_repr_html_``), at most
    :data:`REPR_LINES` rows, then a "... N more" line."""
    from html import escape

    shown = list(rows)[:REPR_LINES]
    more += max(len(rows) - REPR_LINES, 0)
    head = "".join(f"<th>{escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{escape(str(c))}</td>" for c in row) + "</tr>"
                   for row in shown)
    tail = f"<p>... {more} more</p>" if more else ""
    return (f"<div><strong>{escape(title)}</strong><table><tr>{head}</tr>{body}</table>"
            f"{tail}</div>")


def integrated_unit(unit: str) -> str:
    """Unit after one time integration: ``m/s^2`` -> ``m/s`` -> ``m``."""
    table = {"m/s^2": "m/s", "m/s": "m", "rad/s^2": "rad/s", "rad/s": "rad"}
    return table.get(unit, f"({unit}) s" if unit else "s")


def _fmt_opt(x: float | None) -> str:
    return "" if x is None else f"{x:g}"


def check_window(t_from: float | None, t_to: float | None) -> None:
    """Raise :class:`~groanlab.errors.ParameterError` unless ``t_from <= t_to`` (s).

    Parameters
    ----------
    t_from, t_to : float or None
        Start and end of a time window in seconds; ``None`` leaves that side open.
    """
    if t_from is not None and t_to is not None and t_to < t_from:
        raise ParameterError(f"time window t_from {t_from:g} s is after t_to {t_to:g} s",
                             parameters=("t_from", "t_to"))


def _window_indices(sig: Signal, t_from: float | None, t_to: float | None) -> tuple[int, int]:
    check_window(t_from, t_to)
    if sig.time is not None:
        lo = 0 if t_from is None else int(np.searchsorted(sig.time, t_from, side="left"))
        hi = sig.n if t_to is None else int(np.searchsorted(sig.time, t_to, side="right"))
        return lo, hi
    eps = 1e-9
    fs = sig.rate
    lo = 0 if t_from is None else max(0, int(np.ceil((t_from - sig.t0) * fs - eps)))
    hi = sig.n if t_to is None else min(sig.n, int(np.floor((t_to - sig.t0) * fs + eps)) + 1)
    return min(lo, sig.n), max(hi, min(lo, sig.n))


# ===================================================================== Recording
@dataclass(frozen=True, eq=False)
class Recording:
    """Ordered, named Signals plus recording-level metadata.

    Parameters
    ----------
    signals : iterable of Signal
        The channels, in order. Names must be unique.
    meta : mapping
        Recording metadata. Known keys: ``source`` (path), ``format``, ``start_ns``
        (absolute start, ns since the Unix epoch, or ``None``), ``conditions``
        (operating conditions in SI, e.g. ``{"brake_pressure": 2e5, "speed": 0.01}``),
        ``time_source`` (where the times came from, e.g. ``"header.stamp"``).
    """

    signals: Mapping[str, Signal]
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __init__(self, signals: Iterable[Signal] | Mapping[str, Signal] = (),
                 meta: Mapping[str, Any] | None = None) -> None:
        if isinstance(signals, Mapping):
            signals = signals.values()
        ordered: dict[str, Signal] = {}
        for sig in signals:
            if sig.name in ordered:
                raise GroanlabError(f"duplicate channel name {sig.name!r}")
            ordered[sig.name] = sig
        object.__setattr__(self, "signals", MappingProxyType(ordered))
        object.__setattr__(self, "meta", MappingProxyType(dict(meta or {})))

    def __reduce__(self):  # so recordings travel to worker processes (pickle)
        return (type(self), (list(self.signals.values()), dict(self.meta)))

    # ----------------------------------------------------------------- display
    def _title(self) -> str:
        source = self.meta.get("source") or "recording"
        kind = "simulated" if self.meta.get("synthetic") else str(self.meta.get("format") or "-")
        duration = f"{self.duration:.4g} s" if len(self) else "empty"
        return f"Recording {source} ({kind}), {duration}, {len(self)} channels"

    def __repr__(self) -> str:
        lines = [self._title()]
        conditions = self.meta.get("conditions") or {}
        if conditions:
            lines.append("  conditions: " + ", ".join(f"{k} = {v:.4g}" if isinstance(
                v, int | float) else f"{k} = {v}" for k, v in conditions.items()))
        sigs = list(self)
        lines += [f"  {sig.summary()}" for sig in sigs[:REPR_LINES]]
        if len(sigs) > REPR_LINES:
            lines.append(f"  ... {len(sigs) - REPR_LINES} more channels")
        warnings = list(self.meta.get("warnings") or [])
        if warnings:
            lines.append(f"  {len(warnings)} warnings, first: {warnings[0][:120]}")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        rows = [(s.name, s.role or "-", s.unit or "-", str(s.n), f"{s.rate:.6g}",
                 str(len(s.history))) for s in self]
        return html_table(self._title(), ("channel", "role", "unit", "samples", "rate (Hz)",
                                          "steps"), rows)

    # ----------------------------------------------------------------- access
    def __getitem__(self, name: str) -> Signal:
        try:
            return self.signals[name]
        except KeyError:
            pass
        for sig in self:  # the name as the file's header writes it, unit and all
            if sig.meta.get("header") == name:
                return sig
        m = _NAME_WITH_UNIT.match(name)
        named = self.signals.get(m.group("name")) if m else None
        if m and named is not None and m.group("unit").strip() in (
                named.unit, named.meta.get("raw_unit"), named.meta.get("unit_original")):
            return named
        raise ChannelError(self._missing(name))

    def _missing(self, name: str) -> str:
        known = ", ".join(self.signals) or "none"
        src = self.meta.get("source")
        where = f" in {src}" if src else ""
        return f"no channel {name!r}{where} (channels: {known})"

    def __contains__(self, name: object) -> bool:
        return name in self.signals

    def __iter__(self) -> Iterator[Signal]:
        return iter(self.signals.values())

    def __len__(self) -> int:
        return len(self.signals)

    @property
    def names(self) -> list[str]:
        """Channel names in order."""
        return list(self.signals)

    @property
    def start_ns(self) -> int | None:
        """Absolute start time (ns since the Unix epoch), if known."""
        return self.meta.get("start_ns")

    @property
    def t_start(self) -> float:
        """Earliest sample time over all channels (s)."""
        return min((s.t0 for s in self if s.n), default=0.0)

    @property
    def t_end(self) -> float:
        """Latest sample time over all channels (s)."""
        return max((s.t_end for s in self if s.n), default=0.0)

    @property
    def duration(self) -> float:
        """Time from the earliest to the latest sample (s)."""
        return self.t_end - self.t_start

    @property
    def roles(self) -> dict[str, str]:
        """Role -> channel name, for every channel whose role is known."""
        return {s.role: s.name for s in self if s.role}

    def by_role(self, role: str) -> Signal:
        """The channel with ``role`` (one of :data:`ROLES`)."""
        for sig in self:
            if sig.role == role:
                return sig
        src = self.meta.get("source")
        where = f" in {src}" if src else ""
        have = ", ".join(f"{r}={n}" for r, n in self.roles.items()) or "none"
        raise ChannelError(f"no channel with role {role!r}{where} (roles: {have})")

    # ----------------------------------------------------------------- new recordings
    def replace(self, signals: Iterable[Signal] | None = None, **meta: Any) -> Recording:
        """A new Recording with other signals and/or metadata keys updated."""
        return Recording(self.signals.values() if signals is None else signals,
                         {**self.meta, **meta})

    def with_signal(self, sig: Signal) -> Recording:
        """A new Recording with ``sig`` added, or replacing the channel of the same name."""
        sigs = dict(self.signals)
        sigs[sig.name] = sig
        return self.replace(sigs.values())

    def select(self, names: Iterable[str]) -> Recording:
        """A new Recording with only the channels ``names``, in that order."""
        return self.replace([self[n] for n in names])

    def window(self, t_from: float | None = None, t_to: float | None = None) -> Recording:
        """Every channel restricted to ``t_from <= t <= t_to`` (seconds)."""
        return self.replace([s.window(t_from, t_to) for s in self])

    def resample(self, fs: float | None = None) -> Recording:
        """All channels on one uniform time base over their common time span.

        Parameters
        ----------
        fs : float, optional
            Target rate (Hz). Default: the highest channel rate.
        """
        if not len(self):
            return self
        if fs is None:
            fs = max(s.rate for s in self)
        lo = max(s.t0 for s in self)
        hi = min(s.t_end for s in self)
        if hi < lo:
            raise GroanlabError("channels do not overlap in time; nothing to resample onto")
        n = int(np.floor((hi - lo) * fs + 1e-9)) + 1
        target = lo + np.arange(n) / fs
        return self.replace([s.resample(t=target) for s in self])

    def merge(self, other: Recording) -> Recording:
        """Channels of both recordings on one time axis aligned by absolute start time.

        Both recordings must know ``start_ns`` (or neither, then times are taken as
        they are). The result starts at the earlier of the two starts.
        """
        a, b = self.start_ns, other.start_ns
        if (a is None) != (b is None):
            raise GroanlabError("merge: one recording has an absolute start time, the other not")
        start = None if a is None or b is None else min(a, b)
        shift_a = 0.0 if a is None or start is None else (a - start) * 1e-9
        shift_b = 0.0 if b is None or start is None else (b - start) * 1e-9
        clash = set(self.signals) & set(other.signals)
        if clash:
            raise GroanlabError(f"merge: both recordings have channel(s) {sorted(clash)}")
        sigs = [_shift(s, shift_a) for s in self] + [_shift(s, shift_b) for s in other]
        sources = [x for x in (self.meta.get("source"), other.meta.get("source")) if x]
        return Recording(sigs, {**other.meta, **self.meta, "start_ns": start,
                                "source": " + ".join(map(str, sources)) or None})

    # ----------------------------------------------------------------- pandas
    def to_dataframe(self) -> pd.DataFrame:
        """A DataFrame indexed by time ``t`` (s), one column per channel.

        Channels on different time bases are outer-joined on time (NaN where a channel
        has no sample). Units, roles and recording metadata go to ``df.attrs``.
        """
        if not len(self):
            return pd.DataFrame(index=pd.Index([], name="t", dtype=float))
        first = next(iter(self))
        same = all(s.n == first.n and np.array_equal(s.t, first.t) for s in self)
        if same:
            df = pd.DataFrame({s.name: s.values for s in self},
                              index=pd.Index(first.t, name="t"))
        else:
            series = [pd.Series(s.values, index=pd.Index(s.t, name="t"), name=s.name)
                      for s in self]
            df = pd.concat(series, axis=1, join="outer").sort_index()
        df.attrs["units"] = {s.name: s.unit for s in self}
        df.attrs["roles"] = {s.name: s.role for s in self if s.role}
        df.attrs["meta"] = dict(self.meta)
        return df

    @classmethod
    def from_dataframe(cls, df: pd.DataFrame, *, units: Mapping[str, str] | None = None,
                       roles: Mapping[str, str] | None = None,
                       meta: Mapping[str, Any] | None = None) -> Recording:
        """Build a Recording from a DataFrame indexed by time in seconds.

        Units, roles and metadata default to ``df.attrs`` (as written by
        :meth:`to_dataframe`); NaN rows of each column are dropped for that channel.
        """
        units = dict(df.attrs.get("units", {}), **(units or {}))
        roles = dict(df.attrs.get("roles", {}), **(roles or {}))
        meta = dict(df.attrs.get("meta", {}), **(meta or {}))
        t = np.asarray(df.index, dtype=np.float64)
        sigs = []
        for col in df.columns:
            v = np.asarray(df[col], dtype=np.float64)
            keep = ~np.isnan(v)
            sig_meta = {"role": roles[col]} if roles.get(col) else {}
            sigs.append(Signal.from_times(str(col), t[keep], v[keep],
                                          unit=units.get(col, ""), meta=sig_meta))
        return cls(sigs, meta)


def _shift(sig: Signal, dt: float) -> Signal:
    if dt == 0.0:
        return sig
    step = f"shift {dt:+.9g} s (merge on absolute time)"
    if sig.time is not None:
        return sig.derive(sig.values, step, time=sig.time + dt)
    return sig.derive(sig.values, step, t0=sig.t0 + dt)
