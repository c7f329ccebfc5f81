"""WAV recordings (sound cards, portable recorders, acoustic cameras) through soundfile.

How a WAV file becomes channels:

- samples are decoded by libsndfile: integer formats (8/16/24/32-bit PCM) are scaled
  to ±1 full scale, float formats kept as stored; the rate is the header's;
- channels are named ``ch1`` ... ``chN`` with the unit ``""`` (fractions of full scale),
  unless the file carries groanlab's ``gLab`` chunk (written by :func:`write`), which
  holds names, units, roles and the absolute start;
- a calibration to Pa or g goes through the channel mapping
  (:mod:`groanlab.io.channels`), e.g. ``{"pad_accel": {"source": "ch1", "factor": 49.03}}``
  (m/s² per full scale) or ``{"source": "ch2", "unit": "g"}`` (full scale is 1 g).

A data chunk cut short (a recorder switched off) is read up to the cut with a
warning (an error with ``strict``).
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from groanlab._util.atomic import atomic_path
from groanlab.errors import FormatError, GroanlabError
from groanlab.io import columns, daq
from groanlab.recording import Recording

NAME = "wav"
SUFFIXES = (".wav",)

#: groanlab's metadata chunk (names, units, roles, start): unknown to other readers,
#: who skip it as the RIFF rules say.
META_CHUNK = b"gLab"
_MAX_META_BYTES = 1 << 20
#: soundfile subtypes by the ``sample_format`` option of :func:`write`.
SAMPLE_FORMATS = {"float64": "DOUBLE", "float32": "FLOAT", "int16": "PCM_16",
                  "int24": "PCM_24", "int32": "PCM_32"}


def sniff(head: bytes) -> bool:
    """True for a RIFF/RIFX/RF64 container of type ``WAVE``."""
    return head[:4] in (b"RIFF", b"RIFX", b"RF64") and head[8:12] == b"WAVE"


def _chunks(path: Path) -> tuple[dict[str, Any], list[str]]:
    """The ``gLab`` metadata (if any) and recoveries, from a walk over the RIFF chunks."""
    size = path.stat().st_size
    info: dict[str, Any] = {}
    notes: list[str] = []
    with open(path, "rb") as fh:
        head = fh.read(12)
        if not sniff(head):
            raise FormatError(f"{path}: not a WAV file (no RIFF/WAVE header)")
        fmt = ">I" if head[:4] == b"RIFX" else "<I"
        pos = 12
        while pos + 8 <= size:
            fh.seek(pos)
            cid, raw = fh.read(4), fh.read(4)
            length = struct.unpack(fmt, raw)[0]
            if cid == b"data" and pos + 8 + length > size and head[:4] != b"RF64":
                notes.append(f"{path}: data chunk claims {length} bytes, the file holds "
                             f"{size - pos - 8}: truncated, read up to the cut")
            if cid == META_CHUNK and length <= _MAX_META_BYTES:
                try:
                    info = json.loads(fh.read(length).decode("utf-8"))
                except (UnicodeDecodeError, ValueError):
                    notes.append(f"{path}: unreadable gLab chunk ignored (names ch1 ...)")
                    info = {}
            pos += 8 + length + (length & 1)
    return (info if isinstance(info, dict) else {}), notes


def read(path: str | os.PathLike, *, channels: Sequence[str] | None = None,
         t_from: float | None = None, t_to: float | None = None,
         strict: bool = False) -> Recording:
    """Read a WAV file (see the module docstring for scaling, names and calibration).

    Parameters
    ----------
    path : path-like
        A ``.wav`` file (PCM 8/16/24/32-bit, float 32/64-bit; RIFF or RF64).
    channels : sequence of str, optional
        Channel names to keep (``ch1`` ..., or the names stored by :func:`write`).
    t_from, t_to : float, optional
        Time window (s).
    strict : bool
        A truncated data chunk raises instead of warning, via :func:`groanlab.io.read`.

    Returns
    -------
    Recording
    """
    import soundfile

    path = Path(path)
    info, notes = _chunks(path)
    with daq.library_errors(path, "WAV"):
        sf_info = soundfile.info(str(path))
        daq.check_samples(path, "ch1", sf_info.frames)
        data, fs = soundfile.read(str(path), dtype="float64", always_2d=True)
    n_ch = data.shape[1]
    names = [str(n) for n in info.get("names", [])]
    units = [str(u) for u in info.get("units", [])]
    if len(names) != n_ch or len(set(names)) != n_ch:
        names = [f"ch{k + 1}" for k in range(n_ch)]
    if len(units) != n_ch:
        units = [""] * n_ch
    roles = info.get("roles", {}) if isinstance(info.get("roles"), dict) else {}
    index = {name: k for k, name in enumerate(names)}
    table = {}
    for name in daq.wanted(path, names, channels):
        k = index[name]
        meta = {"raw_unit": units[k], "wav_subtype": sf_info.subtype}
        if roles.get(name):
            meta["role"] = str(roles[name])
        table[name] = (np.ascontiguousarray(data[:, k]), units[k], meta)
    exact = info.get("rate_hz")
    rate = float(exact) if isinstance(exact, int | float) and round(exact) == fs else float(fs)
    t0 = info.get("t0_s", 0.0)
    built = columns.build_uniform(table, where=str(path), fs=rate,
                                  t0=float(t0) if isinstance(t0, int | float) else 0.0,
                                  t_from=t_from, t_to=t_to)
    start = info.get("start_ns")
    meta = {"start_ns": int(start) if isinstance(start, int) else None,
            "time_source": "WAV sample rate", "wav_subtype": sf_info.subtype}
    return daq.finish(path, [built], meta, recovered=notes)


def write(rec: Recording, path: str | os.PathLike, *, sample_format: str = "float64") -> Path:
    """Write ``rec`` as WAV atomically, names, units and roles in a ``gLab`` chunk.

    Parameters
    ----------
    rec : Recording
        Uniformly sampled channels of one rate and length.
    path : path-like
        Output file.
    sample_format : str
        One of :data:`SAMPLE_FORMATS`: ``float64`` (default; values exact), ``float32``,
        or integer PCM (values must lie within ±1 full scale).

    Raises
    ------
    GroanlabError
        When channels differ in rate, start or length, or a PCM value exceeds ±1.
    """
    import soundfile

    path = Path(path)
    sigs = list(rec)
    if not sigs:
        raise GroanlabError(f"{path}: the recording has no channels to write")
    if sample_format not in SAMPLE_FORMATS:
        raise GroanlabError(f"{path}: unknown sample_format {sample_format!r} "
                            f"(known: {', '.join(SAMPLE_FORMATS)})")
    first = sigs[0]
    for sig in sigs:
        if sig.fs is None or sig.fs != first.fs or sig.n != first.n or sig.t0 != first.t0:
            raise GroanlabError(f"{path}: WAV holds channels of one uniform rate, start "
                                f"and length; {sig.name!r} differs from {first.name!r}")
    data = np.column_stack([s.values for s in sigs])
    if sample_format.startswith("int") and np.nanmax(np.abs(data), initial=0.0) > 1.0:
        raise GroanlabError(f"{path}: values beyond ±1 full scale cannot be written as "
                            f"{sample_format} PCM (use float64 or float32)")
    meta = {"names": [s.name for s in sigs], "units": [s.unit for s in sigs],
            "roles": {s.name: s.role for s in sigs if s.role}, "rate_hz": first.fs,
            "t0_s": first.t0, "start_ns": rec.start_ns}
    blob = json.dumps(meta, allow_nan=False).encode("utf-8")
    with atomic_path(path) as tmp:
        soundfile.write(str(tmp), data, round(first.fs), subtype=SAMPLE_FORMATS[sample_format],
                        format="WAV")
        with open(tmp, "r+b") as fh:
            fh.seek(0, os.SEEK_END)
            fh.write(META_CHUNK + struct.pack("<I", len(blob)) + blob
                     + (b"\0" if len(blob) & 1 else b""))
            riff_size = fh.tell() - 8
            fh.seek(4)
            fh.write(struct.pack("<I", riff_size))
    return path
