"""Reading and writing recordings: one module per format, one table of readers by suffix.

Every format module defines

- ``NAME`` (str) and ``SUFFIXES`` (tuple of lower-case suffixes),
- ``sniff(head: bytes) -> bool``: does this content look like the format?
- ``read(path, *, channels=None, t_from=None, t_to=None, strict=False) -> Recording``
  where ``channels`` is a list of recorded channel names to keep (``None``: every
  numeric channel) and ``strict`` turns recoveries (truncated files) into errors,
- optionally ``write(rec, path, **options)``, writing atomically.

:func:`read` picks the module by ``format=``, else by suffix, and checks the content
with ``sniff``: a file whose suffix lies is read by the module whose ``sniff`` matches,
with a warning.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from groanlab.errors import FormatError, GroanlabError, RecoveryWarning
from groanlab.io import csv, hdf5, lvm, mat, mcap, mdf, tdms, uff, wav
from groanlab.io.channels import Channel, apply_mapping, parse_mapping
from groanlab.io.roles import guess_role
from groanlab.io.summary import ChannelSummary, RecordingSummary, summarize
from groanlab.recording import Recording, check_window

#: Format name -> reader module. The one list of formats: docs and --help use it.
FORMATS: dict[str, ModuleType] = {mod.NAME: mod for mod in (csv, mcap, mat, hdf5, tdms, mdf,
                                                            uff, lvm, wav)}

#: Suffix -> reader module.
READERS: dict[str, ModuleType] = {sfx: mod for mod in FORMATS.values() for sfx in mod.SUFFIXES}

SNIFF_BYTES = 4096
#: Formats whose content test is loose (CSV: any text of numbers; MAT: any HDF5, as v7.3
#: is HDF5): a file with their suffix whose content carries another format's signature
#: (an ASCII UFF or an LVM header named .txt, groanlab's HDF5 layout named .mat) is read
#: as that format.
_LOOSE = (csv, mat)


def _check_input(path: Path) -> None:
    if not path.exists():
        raise GroanlabError(f"{path}: no such file")
    if path.is_dir():
        raise GroanlabError(f"{path}: is a directory, not a recording")
    if not os.access(path, os.R_OK):
        raise GroanlabError(f"{path}: permission denied")
    if path.stat().st_size == 0:
        raise FormatError(f"{path}: file is empty")


def detect_format(path: str | os.PathLike, format: str | None = None) -> ModuleType:
    """The reader module for ``path``: by ``format``, else by suffix checked against content.

    Raises
    ------
    FormatError
        When no format matches the file's content.
    """
    path = Path(path)
    if format is not None:
        try:
            return FORMATS[format.lower()]
        except KeyError:
            raise GroanlabError(
                f"unknown format {format!r} (known: {', '.join(FORMATS)})"
            ) from None
    _check_input(path)
    with open(path, "rb") as fh:
        head = fh.read(SNIFF_BYTES)
    by_suffix = READERS.get(path.suffix.lower())
    if by_suffix is None and path.suffix.lower() == ".toml":
        raise FormatError(f"{path}: a TOML file (validation spec or model), not a recording; "
                          "give the recording it names")
    if by_suffix is not None and by_suffix.sniff(head) and not (
            by_suffix in _LOOSE and any(m.sniff(head) for m in FORMATS.values()
                                        if m not in _LOOSE)):
        return by_suffix
    # formats with a signature first: an ASCII UFF is also text of numbers (CSV), the HDF5
    # layout also HDF5 (MAT v7.3)
    for mod in sorted(FORMATS.values(), key=lambda m: m in _LOOSE):
        # a stricter test where the suffix does not vouch for the format (CSV: numbers,
        # not any text)
        if mod is not by_suffix and getattr(mod, "sniff_content", mod.sniff)(head):
            if by_suffix is not None or path.suffix:
                warnings.warn(f"{path}: suffix {path.suffix!r} but the content is "
                              f"{mod.NAME}; reading it as {mod.NAME}", RecoveryWarning,
                              stacklevel=3)
            return mod
    what = f"suffix {path.suffix!r}" if path.suffix else "no suffix"
    raise FormatError(f"{path}: not a recording groanlab can read ({what}; content matches "
                      f"none of {', '.join(FORMATS)})")


def read(path: str | os.PathLike, *, format: str | None = None,
         channels: Sequence[str] | Mapping[str, Any] | None = None,
         t_from: float | None = None, t_to: float | None = None,
         strict: bool = False, fs: float | None = None,
         time_column: str | None = None) -> Recording:
    """Read a recording.

    Parameters
    ----------
    path : path-like
        The file (CSV/TSV, MCAP, MAT ...; see :data:`FORMATS`).
    format : str, optional
        Force a format by name instead of guessing from suffix and content.
    channels : sequence of str or mapping, optional
        Channel names to keep, or a mapping role -> channel name / calibration table /
        :class:`~groanlab.io.channels.Channel`, which returns only the calibrated role
        channels. Default: every numeric channel, with guessed roles.
    t_from, t_to : float, optional
        Time window (s from the recording start). MCAP reads it through the index.
    strict : bool
        Turn recoveries (e.g. a truncated file read up to the damage) into errors.
    fs : float, optional
        Sample rate (Hz) for formats whose time base may be missing or declared (CSV,
        MAT): it overrides the file's, with a warning when they differ.
    time_column : str, optional
        The column or variable holding the time (CSV, MAT), instead of the one found
        by name.

    Returns
    -------
    Recording
    """
    path = Path(path)
    check_window(t_from, t_to)
    mod = detect_format(path, format)
    if format is not None:
        _check_input(path)
    mapping = None
    if isinstance(channels, Mapping):
        mapping = parse_mapping(channels)
        names: list[str] | None = list(dict.fromkeys(
            n for ch in mapping.values() for n in ch.sources))
    else:
        names = None if channels is None else list(channels)
    timing = _timing_options(mod, path, fs=fs, time_column=time_column)
    if strict:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RecoveryWarning)
            try:
                rec = mod.read(path, channels=names, t_from=t_from, t_to=t_to, strict=True,
                               **timing)
            except RecoveryWarning as w:
                text = str(w) if str(w).startswith(str(path)) else f"{path}: {w}"
                raise FormatError(f"{text} (strict)", parameters=("strict",)) from None
    else:
        rec = mod.read(path, channels=names, t_from=t_from, t_to=t_to, strict=False,
                       **timing)
    rec = rec.replace(source=str(path), format=mod.NAME)
    if mapping is not None:
        return apply_mapping(rec, mapping)
    return _with_guessed_roles(rec)


def _timing_options(mod: ModuleType, path: Path, **given: Any) -> dict[str, Any]:
    """The ``fs`` / ``time_column`` options given, checked against what ``mod`` reads."""
    import inspect as _inspect

    options = {k: v for k, v in given.items() if v is not None}
    accepted = _inspect.signature(mod.read).parameters
    for key in options:
        if key not in accepted:
            raise GroanlabError(f"{path}: {mod.NAME} recordings carry their own time "
                                f"stamps; --{key.replace('_', '-')} does not apply")
    return options


def _with_guessed_roles(rec: Recording) -> Recording:
    taken: set[str] = {s.role for s in rec if s.role}
    sigs = []
    for sig in rec:
        role = sig.role
        if role is None:
            guess = guess_role(sig.name, sig.unit)
            if guess is not None and guess not in taken:
                taken.add(guess)
                sig = sig.derive(sig.values, f"role guessed: {guess}",
                                 meta={**sig.meta, "role": guess, "role_guessed": True})
        sigs.append(sig)
    return rec.replace(sigs)


def write(rec: Recording, path: str | os.PathLike, *, format: str | None = None,
          **options: Any) -> Path:
    """Write ``rec`` atomically in the format named by ``format`` or the suffix.

    Returns
    -------
    Path
        The path written.
    """
    path = Path(path)
    mod = FORMATS.get(format.lower()) if format else READERS.get(path.suffix.lower())
    if mod is None or not hasattr(mod, "write"):
        writable = [f"{m.NAME} ({', '.join(m.SUFFIXES)})" for m in FORMATS.values()
                    if hasattr(m, "write")]
        raise GroanlabError(f"{path}: cannot write this format (writable: {', '.join(writable)})")
    mod.write(rec, path, **options)
    return path


def inspect(path: str | os.PathLike, *, format: str | None = None,
            strict: bool = False, fs: float | None = None,
            time_column: str | None = None) -> RecordingSummary:
    """Summary of a recording: format, duration, start time and every numeric channel.

    Returns
    -------
    RecordingSummary
        ``to_dict()`` is ``{"path", "format", "duration_s", "start_ns", "time_source",
        "warnings", "channels": [{"name", "samples", "rate_hz", "uniform", "unit",
        "unit_original", "unit_si", "role", "role_guessed", "t_start_s", "t_end_s"}]}``
        (``unit`` SI after conversion; ``unit_si`` false for a unit groanlab could not
        convert, or none), the JSON of ``groanlab inspect``.
    """
    rec = read(path, format=format, strict=strict, fs=fs, time_column=time_column)
    return summarize(rec)


__all__ = ["FORMATS", "READERS", "Channel", "ChannelSummary", "RecordingSummary",
           "detect_format", "inspect", "read", "summarize", "write"]
