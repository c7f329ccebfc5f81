"""Helpers shared by the readers of measurement-software formats (TDMS, MDF, UFF, LVM,
WAV, HDF5): size limits checked before reading, library errors as one line, unique
channel names, and the Recording assembled with its warnings.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import logging
import sys
import traceback
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from groanlab._util.limits import DecodedBudget
from groanlab.errors import FormatError, GroanlabError, RecoveryWarning
from groanlab.io import columns, quality
from groanlab.recording import Recording

#: Most samples one channel may claim (8 GB as float64): larger claims are refused
#: before anything is allocated.
MAX_SAMPLES = 10**9


def check_samples(path: Path, name: str, count: int | float,
                  budget: DecodedBudget | None = None, *, width: int = 1) -> None:
    """Refuse a channel claiming more than :data:`MAX_SAMPLES` samples, or a negative count.

    With ``budget``, its ``count x width`` float64 values (8 bytes each) are spent from
    the read's decoded-bytes budget (:class:`groanlab.limits.DecodedBudget`).
    """
    if not count >= 0:
        raise FormatError(f"{path}: channel {name!r} claims {count} samples (damaged)")
    if count > MAX_SAMPLES:
        raise FormatError(f"{path}: channel {name!r} claims {count:.3g} samples, above the "
                          f"limit of {MAX_SAMPLES:.0e}; refused before reading (damaged?)")
    if budget is not None:
        budget.spend(8.0 * count * width, f"channel {name!r} ({count:.3g} samples)")


def unreadable(path: Path, what: str, exc: BaseException) -> FormatError:
    """A one-line :class:`FormatError` for an exception raised by a format library."""
    text = str(exc).strip().splitlines()
    detail = f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
    return FormatError(f"{path}: unreadable {what} file ({detail[:200]})")


@contextlib.contextmanager
def library_errors(path: Path, what: str) -> Iterator[None]:
    """Turn whatever a format library raises on a damaged file into :func:`unreadable`.

    groanlab's own errors pass through unchanged.
    """
    try:
        yield
    except GroanlabError:
        raise
    except Exception as exc:  # libraries raise ValueError, KeyError, struct.error ... on damage
        # drop the half-built objects the traceback holds now (their __del__ may fail
        # on a damaged file: see quiet_finalizers), not when the error is printed
        traceback.clear_frames(exc.__traceback__)
        raise unreadable(path, what, exc) from None


class _Collector(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


@contextlib.contextmanager
def library_log(prefix: str) -> Iterator[list[str]]:
    """Collect what the loggers named ``prefix*`` report (WARNING and above) instead of
    letting them print; yields the list the messages are appended to."""
    collector = _Collector()
    names = [n for n in logging.Logger.manager.loggerDict if n.split(".")[0] == prefix]
    saved = []
    for name in [prefix, *names]:
        log = logging.getLogger(name)
        saved.append((log, log.handlers[:], log.propagate))
        log.handlers, log.propagate = [collector], False
    try:
        yield collector.messages
    finally:
        for log, handlers, propagate in saved:
            log.handlers, log.propagate = handlers, propagate


@contextlib.contextmanager
def quiet_finalizers() -> Iterator[None]:
    """Silence errors raised in ``__del__`` of objects a library half-built from a damaged
    file (they would print ``Exception ignored in ...`` tracebacks)."""
    hook = sys.unraisablehook
    sys.unraisablehook = lambda _: None
    try:
        yield
    except BaseException:
        import gc

        gc.collect()  # objects in reference cycles die here, silently
        raise
    finally:
        sys.unraisablehook = hook


def unique_name(name: str, taken: set[str], qualifier: str) -> str:
    """``name``, or ``name [qualifier]`` when ``name`` is already taken; records it."""
    out = name if name not in taken else f"{name} [{qualifier}]"
    k = 2
    while out in taken:
        out, k = f"{name} [{qualifier} {k}]", k + 1
    taken.add(out)
    return out


def wanted(path: Path, available: Sequence[str], channels: Sequence[str] | None) -> list[str]:
    """The requested channel names in request order (all when ``None``), checked."""
    return list(columns.select(dict.fromkeys(available), channels, where=str(path)))


def datetime64_ns(value: Any) -> int | None:
    """Epoch nanoseconds of a numpy datetime64 / datetime, ``None`` for unset values."""
    if value is None:
        return None
    if isinstance(value, dt.datetime):
        if value.tzinfo is None:
            value = value.replace(tzinfo=dt.UTC)
        delta = value - dt.datetime(1970, 1, 1, tzinfo=dt.UTC)
        return (delta.days * 86400 + delta.seconds) * 10**9 + delta.microseconds * 1000
    try:
        ns = np.datetime64(value, "ns").astype(np.int64)
    except (ValueError, TypeError, OverflowError):
        return None
    return None if ns == np.iinfo(np.int64).min else int(ns)  # NaT


def finish(path: Path, built: Iterable[columns.Built], meta: dict[str, Any],
           recovered: Sequence[str] = ()) -> Recording:
    """The Recording of the built signals; recoveries and data problems are warned once."""
    signals, problems, notes = [], [], list(recovered)
    for b in built:
        signals += b.signals
        problems += b.problems
        notes += b.recovered
    if not signals:
        raise FormatError(f"{path}: no numeric channel to read")
    meta["warnings"] = (quality.announce(notes, RecoveryWarning, stacklevel=4)
                        + quality.announce(problems, stacklevel=4))
    return Recording(signals, meta)
