"""HDF5 recordings in groanlab's layout (/channels/NAME with unit, rate_hz), through h5py.

The layout (what :func:`write` writes and :func:`read` reads)::

    /                 attribute t0_ns (int64, optional): absolute start, ns since the epoch
    /channels/<name>  1-D numeric dataset, one per channel, with attributes
                        unit     (str)   the values' unit ("" when dimensionless)
                        rate_hz  (float) sample rate, > 0
                        t0_s     (float, optional) first sample, s from the start
                        role     (str, optional) e.g. "pad_accel"

Units are converted to SI where known (the text as written stays in
``meta["raw_unit"]``). MATLAB v7.3 files are HDF5 too: they are told apart by the
``MATLAB 7.3 MAT-file`` user block MATLAB writes before the HDF5 signature (the layout's
files start with the signature) and read by :mod:`groanlab.io.mat`.

Safety: external links, soft links leaving the file's ``/channels`` members in a cycle,
datasets whose storage is in another file (external storage, virtual datasets) are
refused; at most :data:`MAX_LINKS` links are visited and every dataset's size is
checked before it is read.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from groanlab._util.atomic import atomic_path
from groanlab.errors import FormatError, GroanlabError
from groanlab.io import columns, daq
from groanlab.recording import Recording

NAME = "hdf5"
SUFFIXES = (".h5", ".hdf5", ".hdf")

_MAGIC = b"\x89HDF\r\n\x1a\n"
#: Most links (channel entries and soft-link hops) one read visits.
MAX_LINKS = 10_000
#: Longest chain of soft links followed for one channel.
MAX_HOPS = 16


def sniff(head: bytes) -> bool:
    """True for an HDF5 signature at the start of the file.

    MATLAB v7.3 puts its text header there and the signature at byte 512 (a user
    block): such files are MAT's.
    """
    return head[:8] == _MAGIC


def _text(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray) and value.size == 1:
        return _text(value.reshape(-1)[0])
    return "" if value is None else str(value)


def _resolve(path: Path, fh: Any, name: str, budget: list[int]) -> Any:
    """The dataset ``/channels/<name>`` after soft links; refuses external and cyclic links."""
    import h5py

    where, seen = f"/channels/{name}", set()
    for _ in range(MAX_HOPS + 1):
        budget[0] -= 1
        if budget[0] < 0:
            raise FormatError(f"{path}: more than {MAX_LINKS} links to follow; refused")
        parent, _, leaf = where.rpartition("/")
        link = fh[parent or "/"].get(leaf, getlink=True)
        if link is None:
            raise FormatError(f"{path}: channel {name!r}: dangling link to {where}")
        if isinstance(link, h5py.ExternalLink):
            raise FormatError(f"{path}: channel {name!r} is an external link to "
                              f"{link.filename}:{link.path}; refused (reads another file)")
        if isinstance(link, h5py.SoftLink):
            if where in seen:
                raise FormatError(f"{path}: channel {name!r}: soft links form a cycle")
            seen.add(where)
            target = link.path
            where = target if target.startswith("/") else f"{parent}/{target}"
            continue
        return fh[where]
    raise FormatError(f"{path}: channel {name!r}: more than {MAX_HOPS} soft links in a row")


def _channel(path: Path, name: str, dset: Any) -> tuple[np.ndarray, str, dict, float, float]:
    import h5py

    if not isinstance(dset, h5py.Dataset):
        raise FormatError(f"{path}: /channels/{name} is a group, not a dataset")
    if dset.is_virtual or dset.external:
        raise FormatError(f"{path}: /channels/{name} stores its data in another file; refused")
    if dset.ndim != 1 or dset.dtype.kind not in "fiub":
        raise FormatError(f"{path}: /channels/{name} must be a 1-D numeric dataset "
                          f"(shape {dset.shape}, type {dset.dtype})")
    daq.check_samples(path, name, dset.shape[0])
    attrs = dset.attrs
    if "rate_hz" not in attrs:
        raise FormatError(f"{path}: /channels/{name} has no rate_hz attribute")
    try:
        rate = float(np.asarray(attrs["rate_hz"]).reshape(-1)[0])
        t0 = float(np.asarray(attrs.get("t0_s", 0.0)).reshape(-1)[0])
    except (TypeError, ValueError, IndexError):
        raise FormatError(f"{path}: /channels/{name}: rate_hz and t0_s must be numbers") \
            from None
    unit = _text(attrs.get("unit", ""))
    meta: dict[str, Any] = {"raw_unit": unit}
    if _text(attrs.get("role", "")):
        meta["role"] = _text(attrs["role"])
    return dset[()], unit, meta, rate, t0


def _load(path: Path, channels: Sequence[str] | None) -> tuple[list[tuple], int | None]:
    import h5py

    with h5py.File(path, "r") as fh:
        group = fh.get("/channels", getlink=True)
        if group is None or not isinstance(fh.get("/channels"), h5py.Group) \
                or not isinstance(group, h5py.HardLink):
            top = ", ".join(list(fh.keys())[:8]) or "nothing"
            raise FormatError(f"{path}: HDF5 file without groanlab's /channels group "
                              f"(top level: {top}); see docs/formats.md for the layout")
        count = len(fh["/channels"])
        if count > MAX_LINKS:
            raise FormatError(f"{path}: /channels holds {count} entries, above the limit of "
                              f"{MAX_LINKS}; refused")
        names = daq.wanted(path, list(fh["/channels"].keys()), channels)
        budget = [MAX_LINKS]
        out = [(name, *_channel(path, name, _resolve(path, fh, name, budget)))
               for name in names]
        start = fh.attrs.get("t0_ns")
    try:
        start_ns = None if start is None else int(np.asarray(start).reshape(-1)[0])
    except (TypeError, ValueError, IndexError):
        raise FormatError(f"{path}: file attribute t0_ns must be an integer (ns)") from None
    return out, start_ns


def read(path: str | os.PathLike, *, channels: Sequence[str] | None = None,
         t_from: float | None = None, t_to: float | None = None,
         strict: bool = False) -> Recording:
    """Read an HDF5 file in groanlab's layout (see the module docstring).

    Parameters
    ----------
    path : path-like
        A ``.h5`` / ``.hdf5`` file.
    channels : sequence of str, optional
        Dataset names under ``/channels`` to keep.
    t_from, t_to : float, optional
        Time window (s).
    strict : bool
        Unused: the layout has no recoveries.

    Returns
    -------
    Recording
    """
    path = Path(path)
    with daq.library_errors(path, "HDF5"):
        loaded, start_ns = _load(path, channels)
    built = [columns.build_uniform({name: (values, unit, meta)}, where=str(path), fs=rate,
                                   t0=t0, t_from=t_from, t_to=t_to)
             for name, values, unit, meta, rate, t0 in loaded]
    return daq.finish(path, built, {"start_ns": start_ns, "time_source": "rate_hz"})


def _fixed_text(dset: Any, name: str, text: str) -> None:
    """A fixed-length UTF-8 string attribute: variable-length strings live in the global
    heap, whose damage can crash the HDF5 library when they are read."""
    import h5py

    raw = text.encode("utf-8")
    dset.attrs.create(name, np.array(raw, dtype=f"S{max(1, len(raw))}"),
                      dtype=h5py.string_dtype("utf-8", max(1, len(raw))))


def write(rec: Recording, path: str | os.PathLike, *, compression: str | None = None) -> Path:
    """Write ``rec`` atomically in the layout above (values as float64, units as in ``rec``).

    Parameters
    ----------
    rec : Recording
        Uniformly sampled channels (each its own rate, start and length).
    path : path-like
        Output file.
    compression : str, optional
        h5py compression filter, e.g. ``"gzip"`` (default: none).

    Raises
    ------
    GroanlabError
        For a channel with explicit (non-uniform) times, or a name with ``/``.
    """
    import h5py

    path = Path(path)
    sigs = list(rec)
    if not sigs:
        raise GroanlabError(f"{path}: the recording has no channels to write")
    for sig in sigs:
        if sig.fs is None:
            raise GroanlabError(f"{path}: channel {sig.name!r} is not uniformly sampled; the "
                                "HDF5 layout stores a rate: resample first (rec.resample(fs))")
        if "/" in sig.name or sig.name in ("", ".", ".."):
            raise GroanlabError(f"{path}: channel name {sig.name!r} cannot be an HDF5 "
                                "dataset name")
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as fh:
        if rec.start_ns is not None:
            fh.attrs["t0_ns"] = np.int64(rec.start_ns)
        group = fh.create_group("channels", track_order=True)  # keeps the channel order
        for sig in sigs:
            dset = group.create_dataset(sig.name, data=np.asarray(sig.values, np.float64),
                                        compression=compression)
            _fixed_text(dset, "unit", sig.unit)
            dset.attrs["rate_hz"] = float(sig.fs)
            if sig.t0:
                dset.attrs["t0_s"] = float(sig.t0)
            if sig.role:
                _fixed_text(dset, "role", sig.role)
    return path
