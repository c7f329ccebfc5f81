"""MATLAB .mat recordings: v5/v7 through :func:`scipy.io.loadmat`, v7.3 (HDF5) through h5py.

How variables become channels:

- a **time vector** is the variable named ``t``, ``time``, ``times``, ``timestamp`` or
  ``zeit`` (any case; top level first, then inside structs, e.g. ``data.t``), in
  seconds, or in epoch seconds/ms/us/ns (told apart by size; then ``meta["start_ns"]``).
  Relative times are shifted to start at 0 and the shift is kept in
  ``meta["time_offset_s"]``;
- without a time vector, a **declared rate**: a scalar ``fs``, ``Fs``, ``sample_rate``,
  ``sampling_rate``, ``samplerate`` or ``srate`` (Hz);
- ``read(path, time_column="t_NI")`` names the time vector (any name, ``struct.field``
  too); ``read(path, fs=...)`` puts the samples on a uniform base at that rate;
- every real numeric vector with as many samples as the time vector (or, with a rate,
  as the longest vectors) is a channel named after its variable; a struct's fields are
  flattened as ``struct.field`` (nested: ``a.b.c``); an N x k matrix whose N matches
  becomes channels ``name(1)`` ... ``name(k)``. Other variables (strings, cells,
  vectors of another length) are listed in ``meta["skipped_variables"]``.

MAT files carry no units: channels have the unit ``""``. MATLAB v4 files are not read.
Order, gaps, duplicates and value problems are checked as for CSV
(:mod:`groanlab.io.quality`).
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from groanlab._util.limits import DecodedBudget
from groanlab.errors import FormatError, GroanlabError, RecoveryWarning
from groanlab.io import columns, quality
from groanlab.io.mat import check
from groanlab.recording import Recording

NAME = "mat"
SUFFIXES = (".mat",)

_HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"
#: Most values one variable may hold (8 GB as float64): larger claims are refused.
MAX_VALUES = 10**9
#: Most HDF5 objects (groups, datasets, links) one v7.3 file may make the reader visit.
MAX_NODES = 100_000
#: Deepest nesting of HDF5 groups followed in a v7.3 file.
MAX_DEPTH = 64
_TIME_NAMES = ("t", "time", "times", "timestamp", "zeit")
_RATE_NAMES = ("fs", "sample_rate", "sampling_rate", "samplerate", "srate")


def sniff(head: bytes) -> bool:
    """True for a MATLAB v5/v7 header or an HDF5 file (v7.3 has its signature at 512)."""
    if head.startswith(b"MATLAB ") and b"MAT-file" in head[:128]:
        return True
    return head.startswith(_HDF5_MAGIC) or head[512:520] == _HDF5_MAGIC


def _is_hdf5(path: Path) -> bool:
    with open(path, "rb") as fh:
        head = fh.read(520)
    return head.startswith(_HDF5_MAGIC) or head[512:520] == _HDF5_MAGIC


def _check_size(path: Path, name: str, shape: Sequence[int], budget: DecodedBudget) -> None:
    """Refuse a variable claiming more than :data:`MAX_VALUES` values, or more float64
    bytes than the read's decoded-bytes budget has left, before reading it."""
    size = float(np.prod(np.asarray(shape, dtype=np.float64)))
    if size > MAX_VALUES:
        raise FormatError(f"{path}: variable {name!r} claims {size:.3g} values (shape "
                          f"{tuple(shape)}), above the limit of {MAX_VALUES:.0e}; refused "
                          "before reading (damaged or a decompression bomb)")
    budget.spend(8.0 * size, f"variable {name!r} ({size:.3g} values)")


def _flatten_v5(name: str, value: Any) -> Iterator[tuple[str, Any]]:
    """``struct.field`` names for the fields of 1x1 structs (nested too); others as they are."""
    if isinstance(value, np.ndarray) and value.dtype.names:
        if value.size != 1:
            yield name, None  # a struct array is not one signal
            return
        record = value.reshape(-1)[0]
        for key in value.dtype.names:
            yield from _flatten_v5(f"{name}.{key}", record[key])
    elif isinstance(value, np.ndarray) and value.dtype == object and value.size == 1:
        yield from _flatten_v5(name, value.reshape(-1)[0])  # a struct field's wrapper
    else:
        yield name, value


def _load_v5(path: Path) -> dict[str, Any]:
    import scipy.io

    budget = DecodedBudget(path)
    try:
        check.check_v5(path, budget=budget)  # before scipy
        for name, shape, _ in scipy.io.whosmat(path):  # headers only: refuse bombs first
            _check_size(path, name, shape, budget)
        # struct_as_record=True: scipy 1.17's mat_struct path (struct_as_record=False, as
        # implied by simplify_cells) crashed the interpreter on damaged files
        data = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=True)
    except GroanlabError:
        raise
    except Exception as exc:  # a damaged file makes scipy's parser raise almost anything
        raise FormatError(f"{path}: unreadable MATLAB file ({type(exc).__name__}: "
                          f"{str(exc).splitlines()[0] if str(exc) else 'damaged'})") from None
    out: dict[str, Any] = {}
    for key, value in data.items():
        if not key.startswith("__"):
            out.update(_flatten_v5(key, value))
    return out


def _load_v73(path: Path) -> dict[str, Any]:
    """The variables of a v7.3 file. HDF5 external links are refused (a recording does
    not pull data from other files), soft links skipped; a group reached twice (hard
    links, cycles) is visited once; at most :data:`MAX_NODES` objects and
    :data:`MAX_DEPTH` levels."""
    import h5py

    out: dict[str, Any] = {}
    seen: set[Any] = set()
    budget, decoded = [MAX_NODES], DecodedBudget(path)

    def visit(group: Any, prefix: str, depth: int) -> None:
        if depth > MAX_DEPTH:
            raise FormatError(f"{path}: HDF5 groups nested deeper than {MAX_DEPTH} levels "
                              f"at {prefix.rstrip('.')!r}; refused")
        for key in group:
            budget[0] -= 1
            if budget[0] < 0:
                raise FormatError(f"{path}: more than {MAX_NODES:,} HDF5 objects; refused "
                                  "(damaged, or groups linked in a loop)")
            if key.startswith("#"):  # '#refs#', '#subsystem#': MATLAB internals
                continue
            name = f"{prefix}{key}"
            link = group.get(key, getlink=True)
            if isinstance(link, h5py.ExternalLink):
                raise FormatError(f"{path}: {name!r} is an HDF5 external link to "
                                  f"{link.filename}:{link.path}; refused (a recording "
                                  "reads no other file)")
            if isinstance(link, h5py.SoftLink):
                out[name] = None
                continue
            item = group[key]
            if "MATLAB_sparse" in item.attrs or "MATLAB_empty" in item.attrs:
                out[name] = None  # sparse matrices and empty arrays are not signals
                continue
            if isinstance(item, h5py.Group):
                if item.id in seen:
                    continue  # a hard link back to a group already read
                seen.add(item.id)
                visit(item, f"{name}.", depth + 1)
                continue
            cls = item.attrs.get("MATLAB_class", b"double")
            cls = cls.decode() if isinstance(cls, bytes) else str(cls)
            if cls in ("char", "cell", "struct", "function_handle") or \
                    item.dtype.kind not in "fiub":
                out[name] = None
                continue
            _check_size(path, name, item.shape, decoded)
            out[name] = np.asarray(item[()]).T  # MATLAB is column-major: undo h5py's view

    try:
        with h5py.File(path, "r") as fh:
            seen.add(fh["/"].id)
            visit(fh, "", 0)
    except (OSError, ValueError, KeyError, TypeError, RuntimeError) as exc:
        raise FormatError(f"{path}: unreadable MATLAB v7.3 (HDF5) file ({exc})") from None
    return out


def _vectors(raw: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, float], list[str]]:
    """Real numeric vectors (matrices split into columns), scalars, and skipped names."""
    vectors: dict[str, np.ndarray] = {}
    scalars: dict[str, float] = {}
    skipped: list[str] = []
    for name, value in raw.items():
        arr = np.asarray(value) if value is not None else None
        if arr is None or arr.dtype.kind not in "fiub" or arr.size == 0:
            skipped.append(name)
            continue
        arr = np.squeeze(arr)
        if arr.ndim == 0:
            scalars[name] = float(arr)
        elif arr.ndim == 1:
            vectors[name] = arr
        elif arr.ndim == 2:
            if arr.shape[0] < arr.shape[1]:
                arr = arr.T  # channels in columns, samples along the longer side
            for j in range(arr.shape[1]):
                vectors[f"{name}({j + 1})"] = arr[:, j]
        else:
            skipped.append(name)
    return vectors, scalars, skipped


def _find(names: Sequence[str], wanted: Sequence[str]) -> str | None:
    """The first name whose last part (after ``.``) is one of ``wanted``; top level first."""
    ranked = sorted(names, key=lambda n: n.count("."))
    for name in ranked:
        if name.rsplit(".", 1)[-1].lower() in wanted:
            return name
    return None


def read(path: str | os.PathLike, *, channels: Sequence[str] | None = None,
         t_from: float | None = None, t_to: float | None = None,
         strict: bool = False, fs: float | None = None,
         time_column: str | None = None) -> Recording:
    """Read a MATLAB .mat recording (see the module docstring for the variables used).

    Parameters
    ----------
    path : path-like
        A v5/v7 or v7.3 .mat file.
    channels : sequence of str, optional
        Variable names (``struct.field`` for struct fields) to keep.
    t_from, t_to : float, optional
        Time window (s from the first sample).
    strict : bool
        Sorted times (a recovery) raise instead of warning, via :func:`groanlab.io.read`.
    fs : float, optional
        Sample rate (Hz): the samples are on a uniform base at this rate, whatever a
        scalar rate or the time vector says (a warning when they differ).
    time_column : str, optional
        The variable holding the time (e.g. ``t_NI`` or ``data.time``), instead of the
        one found by name.

    Returns
    -------
    Recording
    """
    path = Path(path)
    hdf5 = _is_hdf5(path)
    vectors, scalars, skipped = _vectors(_load_v73(path) if hdf5 else _load_v5(path))
    if fs is not None and not (np.isfinite(fs) and fs > 0):
        raise FormatError(f"{path}: sample rate fs = {fs!r} must be a number > 0 (Hz)")
    time_name = _find(list(vectors), _TIME_NAMES) if time_column is None else time_column
    if time_name is not None and time_name not in vectors:
        raise FormatError(f"{path}: no vector {time_name!r} to take the time from "
                          f"(vectors: {', '.join(sorted(vectors)) or 'none'})")
    rate_name = _find(list(scalars), _RATE_NAMES) if time_name is None else None
    if time_name is None and rate_name is None and fs is not None:
        rate_name = "fs"
        scalars = {**scalars, rate_name: fs}
    meta: dict[str, Any] = {"start_ns": None, "mat_version": "7.3" if hdf5 else "5"}
    if time_name is not None:
        n = vectors[time_name].size
        raw_t = vectors.pop(time_name)
    elif rate_name is not None:
        n = max((v.size for v in vectors.values()), default=0)
        raw_t = None
    else:
        raise FormatError(f"{path}: no time vector (a variable named t or time) and no "
                          "sample rate (a scalar fs)")
    same_length = {k: v for k, v in vectors.items() if v.size == n}
    skipped += [k for k in vectors if k not in same_length]
    wanted = columns.select(same_length, channels, where=str(path))
    recovered: list[str] = []
    t = None
    if raw_t is not None:
        raw_t = raw_t.astype(np.float64, copy=False) if raw_t.dtype.kind == "f" else raw_t
        keep = np.isfinite(raw_t) if raw_t.dtype.kind == "f" else np.ones(n, bool)
        if not keep.all():
            recovered.append(f"{path}: skipped {int((~keep).sum())} sample(s) whose time "
                             f"{time_name!r} is NaN or inf")
            raw_t = raw_t[keep]
            wanted = {k: v[keep] for k, v in wanted.items()}
        if raw_t.size == 0:
            raise FormatError(f"{path}: time vector {time_name!r} has no finite values")
        # the variables are the reader's own (scipy's or h5py's arrays, held nowhere else)
        t, meta["start_ns"], offset = columns.seconds_from_start(raw_t, None, overwrite=True)
        kind = "epoch" if meta["start_ns"] is not None else "relative, s"
        meta["time_source"] = f"variable {time_name!r} ({kind})"
        if offset:
            meta["time_offset_s"] = offset
    else:
        meta["time_source"] = f"declared sample rate {rate_name!r}"
    rate = None
    if rate_name is not None:
        rate = scalars[rate_name]
        if not np.isfinite(rate) or rate <= 0:
            raise FormatError(f"{path}: sample rate {rate_name!r} = {rate:g} must be > 0")
    notes = []
    if fs is not None:
        found = rate if t is None else (t.size - 1) / float(t.max() - t.min() or np.inf)
        where = f"variable {rate_name!r}" if t is None else f"time vector {time_name!r}"
        if found is not None and abs(found - fs) > 1e-6 * fs:
            notes.append(f"{path}: the given rate fs = {fs:g} Hz overrides {found:.9g} Hz "
                         f"of the {where}")
        meta["time_source"] = f"given sample rate ({fs:g} Hz)"
        rate, t0 = fs, (0.0 if t is None else float(t.min()))
        t = None
    else:
        t0 = 0.0
    table = {k: (v, "", {"variable": k}) for k, v in wanted.items()}
    built = columns.build_signals(t, table, where=str(path), fs=rate, t0=t0, t_from=t_from,
                                  t_to=t_to, owned=True)
    meta["warnings"] = (quality.announce(recovered + built.recovered, RecoveryWarning)
                        + quality.announce(notes + built.problems))
    if skipped:
        meta["skipped_variables"] = sorted(skipped)
    return Recording(built.signals, meta)

