"""What is in a recording: format, time base and channels (the result of ``inspect``).

:func:`summarize` describes an already read :class:`~groanlab.recording.Recording` as a
:class:`RecordingSummary` of :class:`ChannelSummary` rows; ``to_dict()`` is the JSON of
``groanlab inspect`` (docs/csv-mat-inspect.md).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from groanlab._util.units import is_si
from groanlab.recording import Recording


@dataclass(frozen=True)
class ChannelSummary:
    """One channel of a recording.

    Attributes
    ----------
    name : str
    samples : int
    rate_hz : float
        Sample rate (Hz; the mean rate when not uniform).
    uniform : bool
        Uniformly sampled.
    unit : str
        Unit after conversion (SI when groanlab could convert it).
    unit_original : str
        Unit as written in the file.
    unit_si : bool
        False for a unit groanlab could not convert, or none.
    role : str or None
    role_guessed : bool
        The role was guessed from the channel's name and unit.
    t_start_s, t_end_s : float
        First and last sample time (s from the recording start).
    """

    name: str
    samples: int
    rate_hz: float
    uniform: bool
    unit: str
    unit_original: str
    unit_si: bool
    role: str | None
    role_guessed: bool
    t_start_s: float
    t_end_s: float

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the attributes by name."""
        return asdict(self)


@dataclass(frozen=True)
class RecordingSummary:
    """A recording's format, duration, start time and channels.

    Attributes
    ----------
    path : str or None
        Source file.
    format : str or None
        Reader that read it.
    duration_s : float
        Duration (s).
    start_ns : int or None
        Absolute start (ns since the Unix epoch), when the file states it.
    time_source : str or None
        Where the time base came from.
    warnings : tuple of str
        The reader's warnings.
    channels : tuple of ChannelSummary
    """

    path: str | None
    format: str | None
    duration_s: float
    start_ns: int | None
    time_source: str | None
    warnings: tuple[str, ...]
    channels: tuple[ChannelSummary, ...]

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``groanlab inspect``."""
        return {"path": self.path, "format": self.format, "duration_s": self.duration_s,
                "start_ns": self.start_ns, "time_source": self.time_source,
                "warnings": list(self.warnings),
                "channels": [c.to_dict() for c in self.channels]}


def summarize(rec: Recording) -> RecordingSummary:
    """The :func:`groanlab.io.inspect` summary of an already read Recording."""
    channels = tuple(
        ChannelSummary(name=s.name, samples=s.n, rate_hz=s.rate, uniform=s.is_uniform,
                       unit=s.unit,
                       unit_original=s.meta.get("unit_original", s.meta.get("raw_unit",
                                                                           s.unit)),
                       unit_si=is_si(s.unit), role=s.role,
                       role_guessed=bool(s.meta.get("role_guessed", False)),
                       t_start_s=s.t0, t_end_s=s.t_end)
        for s in rec)
    return RecordingSummary(path=rec.meta.get("source"), format=rec.meta.get("format"),
                            duration_s=rec.duration, start_ns=rec.start_ns,
                            time_source=rec.meta.get("time_source"),
                            warnings=tuple(rec.meta.get("warnings", [])), channels=channels)
