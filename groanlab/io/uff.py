"""Universal File Format (UFF/UNV) time histories, datasets 58 and 58b, through pyuff.

Simcenter Testlab (LMS), HBM catman, ME'scope, Pulse and others write them, ASCII (58)
or binary (58b).

How a UFF file becomes channels:

- every dataset 58 whose function type is 1 (time response), or 0 (general) on a time
  abscissa, is a channel named after its response entity (``rsp_ent_name``; else the
  ordinate label, else ``id1``); a name met before gets `` [node N dir D]``;
- its rate is ``1 / abscissa_inc`` (even spacing; uneven spacing uses the stored
  abscissa values), its first sample ``abscissa_min``;
- its unit is the ordinate's unit label (``ordinate_axis_units_lab``), converted to SI
  where known (the label as written stays in ``meta["raw_unit"]``).

Other datasets (geometry 15/2411, trace lines 82, header 151, units 164, ...) are
listed in ``meta["skipped_datasets"]``; a file without time histories is refused
naming what it holds, e.g. ``UFF dataset 15 (geometry): no time history``, as is a
spectrum, e.g. ``UFF 58 function type 9 (PSD): not a time history``.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from groanlab._util.units import si_unit
from groanlab.errors import FormatError
from groanlab.io import columns, daq
from groanlab.recording import Recording

NAME = "uff"
SUFFIXES = (".uff", ".unv")

#: Dataset types, by number (names as in the UFF specification).
DATASET_NAMES = {15: "geometry", 18: "coordinate systems", 55: "data at nodes",
                 58: "function", 82: "trace lines", 151: "header", 164: "units",
                 2400: "model header", 2411: "geometry", 2412: "elements",
                 2414: "analysis data", 2420: "coordinate systems", 2429: "groups",
                 2467: "groups"}
#: Dataset 58 function types (record 6, field 1).
FUNCTION_NAMES = {0: "general", 1: "time response", 2: "auto spectrum", 3: "cross spectrum",
                  4: "FRF", 5: "transmissibility", 6: "coherence", 7: "auto correlation",
                  8: "cross correlation", 9: "PSD", 10: "ESD",
                  11: "probability density function", 12: "spectrum",
                  13: "cumulative frequency distribution", 14: "peaks valley",
                  15: "stress/cycles", 16: "strain/cycles", 17: "orbit",
                  18: "mode indicator function", 19: "force pattern", 20: "partial power",
                  21: "partial coherence", 22: "eigenvalue", 23: "eigenvector",
                  24: "shock response spectrum", 25: "finite impulse response filter",
                  26: "multiple coherence", 27: "order function"}
#: Abscissa specific data type 17: time.
_TIME_ABSCISSA = 17
_START = re.compile(rb"\A\s*-1[ \t]*\r?\n[ \t]*(\d{1,6})(b?)[ \t\r\n]")


def sniff(head: bytes) -> bool:
    """True when the file starts with a UFF dataset delimiter (``-1``) and a dataset number."""
    return _START.match(head) is not None


def _named(types: Sequence[int]) -> str:
    uniq = list(dict.fromkeys(int(t) for t in types))
    parts = [f"{t} ({DATASET_NAMES.get(t, 'unknown')})" for t in uniq]
    return ("UFF dataset " if len(uniq) == 1 else "UFF datasets ") + ", ".join(parts)


def _is_time_history(ds: dict[str, Any]) -> bool:
    func = int(ds.get("func_type", -1))
    return func == 1 or (func == 0 and int(ds.get("abscissa_spec_data_type", 0))
                         == _TIME_ABSCISSA)


def _label(value: Any) -> str:
    text = str(value or "").strip()
    return "" if text.upper() == "NONE" else text


def _channel_name(ds: dict[str, Any], taken: set[str], index: int) -> str:
    base = (_label(ds.get("rsp_ent_name")) or _label(ds.get("ordinate_axis_lab"))
            or _label(ds.get("id1")) or f"dataset {index}")
    return daq.unique_name(base, taken, f"node {ds.get('rsp_node', 0)} dir "
                                        f"{ds.get('rsp_dir', 0)}")


def _load(path: Path) -> tuple[list[int], list[dict[str, Any]]]:
    """The dataset types and the dataset-58 time histories (read by pyuff)."""
    import pyuff

    sink = io.StringIO()
    with warnings.catch_warnings(), contextlib.redirect_stdout(sink):
        warnings.simplefilter("ignore")
        uff = pyuff.UFF(str(path))
        types = [int(t) for t in uff.get_set_types()]
        if not types:
            raise FormatError(f"{path}: no complete UFF dataset (a -1 line, a dataset "
                              "number ... a closing -1): cut short or not UFF")
        sets = [i for i, t in enumerate(types) if t == 58]
        if not sets:
            raise FormatError(f"{path}: {_named(types)}: no time history")
        found = uff.read_sets(sets)
    found = [found] if isinstance(found, dict) else list(found)
    return types, found


def _time_base(path: Path, name: str, ds: dict[str, Any]) -> tuple[float | None, float,
                                                                    np.ndarray | None]:
    """(rate in Hz or None, first sample in s, times in s for uneven spacing)."""
    scale = 1.0
    known = si_unit(_label(ds.get("abscissa_axis_units_lab")))
    if known is not None and known[0] == "s":
        scale = known[1]
    if int(ds.get("abscissa_spacing", 1)) == 1:
        inc = float(ds.get("abscissa_inc", 0.0)) * scale
        if not (np.isfinite(inc) and inc > 0):
            raise FormatError(f"{path}: channel {name!r}: abscissa increment {inc:g} s must "
                              "be > 0")
        return 1.0 / inc, float(ds.get("abscissa_min", 0.0)) * scale, None
    t = np.asarray(ds["x"], dtype=np.float64) * scale
    return None, float(t[0]) if t.size else 0.0, t


def read(path: str | os.PathLike, *, channels: Sequence[str] | None = None,
         t_from: float | None = None, t_to: float | None = None,
         strict: bool = False) -> Recording:
    """Read the dataset-58 time histories of a UFF file (see the module docstring).

    Parameters
    ----------
    path : path-like
        A ``.uff`` / ``.unv`` file, ASCII or binary (58b).
    channels : sequence of str, optional
        Channel names to keep (default: every time history).
    t_from, t_to : float, optional
        Time window (s).
    strict : bool
        A last dataset cut short (a recovery) raises instead of warning, via
        :func:`groanlab.io.read`.

    Returns
    -------
    Recording
    """
    path = Path(path)
    with daq.library_errors(path, "UFF"):
        types, sets = _load(path)
    histories, spectra, taken = {}, [], set()
    for i, ds in enumerate(sets):
        if _is_time_history(ds):
            histories[_channel_name(ds, taken, i)] = ds
        else:
            spectra.append(int(ds.get("func_type", -1)))
    if not histories:
        if spectra:
            func = spectra[0]
            raise FormatError(f"{path}: UFF 58 function type {func} "
                              f"({FUNCTION_NAMES.get(func, 'unknown')}): not a time history")
        raise FormatError(f"{path}: {_named(types)}: no time history")
    built = []
    for name in daq.wanted(path, list(histories), channels):
        ds = histories[name]
        values = np.asarray(ds["data"])
        daq.check_samples(path, name, values.size)
        if values.dtype.kind == "c":
            raise FormatError(f"{path}: channel {name!r}: complex time history")
        unit = _label(ds.get("ordinate_axis_units_lab"))
        meta = {"raw_unit": unit, "node": ds.get("rsp_node"), "direction": ds.get("rsp_dir"),
                "id1": _label(ds.get("id1"))}
        fs, t0, t = _time_base(path, name, ds)
        table = {name: (values, unit, meta)}
        if fs is not None:
            built.append(columns.build_uniform(table, where=str(path), fs=fs, t0=t0,
                                               t_from=t_from, t_to=t_to))
        else:
            built.append(columns.build_signals(t, table, where=str(path), t_from=t_from,
                                               t_to=t_to))
    meta: dict[str, Any] = {"start_ns": None, "time_source": "dataset 58 abscissa"}
    recovered = []
    with open(path, "rb") as fh:
        fh.seek(max(0, path.stat().st_size - 256))  # lines may be padded to 80 columns
        if not fh.read().rstrip().endswith(b"-1"):
            recovered.append(f"{path}: the last dataset has no closing -1 (file cut short); "
                             f"read the {len(types)} complete dataset(s) before it")
    others = [t for t in types if t != 58]
    if others or spectra:
        meta["skipped_datasets"] = [_named([t]) for t in dict.fromkeys(others)] + [
            f"UFF 58 function type {f} ({FUNCTION_NAMES.get(f, 'unknown')})"
            for f in dict.fromkeys(spectra)]
    return daq.finish(path, built, meta, recovered=recovered)
