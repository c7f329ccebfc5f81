"""Write a made case as a groanlab-readable file with its truth JSON beside it.

Formats: ``csv`` (groanlab CSV, channels ``Pad accel X`` / ``Disc accel X`` with roles),
``catman`` (a catman-style ASCII export: preamble, tab-separated ``Time`` and
``Pad_Accel_X`` columns, a units row, values in g), ``mcap`` (groanlab's batched schema).
The truth is ``<name>.truth.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from groanlab._util.atomic import atomic_open
from groanlab._util.jsonable import to_jsonable
from groanlab._util.parallel import parallel_map
from groanlab.io import write
from groanlab.recording import Recording, Signal
from groanlab.testbench.make import CaseData, make_case
from groanlab.testbench.matrix import GROAN_KINDS, Case

_NAMES = {"pad_accel": "Pad accel X", "disc_accel": "Disc accel X"}
_CATMAN = {"pad_accel": "Pad_Accel_X", "disc_accel": "Disc_Accel_X"}
SUFFIX = {"csv": ".csv", "catman": ".txt", "mcap": ".mcap"}


def recording_of(data: CaseData) -> Recording:
    """The measured channels as a :class:`Recording` (explicit times when stamps are rounded)."""
    sigs = []
    for role, m in data.channels.items():
        unit = "g" if m.unit == "g" else "m/s^2"
        if data.case.chain.time_decimals is None:
            sigs.append(Signal(_NAMES[role], m.values, unit=unit, fs=m.fs, meta={"role": role}))
        else:
            sigs.append(Signal(_NAMES[role], m.values, unit=unit, time=m.t,
                               meta={"role": role}))
    return Recording(sigs, {"synthetic": True, "made_by": "groanlab.testbench",
                            "case": data.case.name})


def _write_catman(data: CaseData, path: Path) -> Path:
    roles = list(data.channels)
    first = data.channels[roles[0]]
    digits = data.case.chain.time_decimals or 7
    lines = ["catman-style ASCII export (groanlab test bench)",
             f"File:\t{data.case.name}.bin", f"Comment:\t{data.case.kind} test-bench recording",
             "\t".join(["Time"] + [_CATMAN[r] for r in roles]),
             "\t".join(["s"] + [data.channels[r].unit for r in roles])]
    columns = [np.char.mod(f"%.{digits}f", first.t)] + [
        np.char.mod("%.9g", data.channels[r].values) for r in roles]
    body = ["\t".join(row) for row in zip(*columns, strict=True)]
    with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write("\n".join(lines + body) + "\n")
    return path


def write_case(case: Case | CaseData, folder: str | Path) -> list[Path]:
    """Make ``case`` (unless made) and write its recording and truth JSON into ``folder``.

    Returns
    -------
    list of Path
        The recording and the truth JSON.
    """
    data = case if isinstance(case, CaseData) else make_case(case)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fmt = data.case.file_format
    path = folder / f"{data.case.name}{SUFFIX[fmt]}"
    if fmt == "catman":
        _write_catman(data, path)
    elif fmt == "mcap":
        write(recording_of(data), path, schema="batched")
    else:
        write(recording_of(data), path)
    truth = {**data.truth, "file": path.name,
             "channels": {r: (_CATMAN if fmt == "catman" else _NAMES)[r] for r in data.channels},
             "unit": data.case.chain.unit}
    truth_path = folder / f"{data.case.name}.truth.json"
    with atomic_open(truth_path, "w", encoding="utf-8") as fh:
        json.dump(to_jsonable(truth), fh, indent=1, allow_nan=False)
    return [path, truth_path]


def _write_one(item: tuple[Case, str]) -> list[str]:
    case, folder = item
    return [p.name for p in write_case(case, folder)]


def write_matrix(folder: str | Path, cases: list[Case], *, workers: int | None = None,
                 progress: str | None = "test matrix") -> Path:
    """Write every case and an index ``matrix.json`` (case descriptions and file names).

    Runs the cases on a process pool (:func:`groanlab._util.parallel.parallel_map`, one case per
    task). Returns the index's path.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    names = parallel_map(_write_one, [(c, str(folder)) for c in cases], workers=workers,
                         progress=progress, chunksize=1)
    index = {"made_by": "groanlab.testbench.matrix", "n_cases": len(cases),
             "n_groan": sum(c.kind in GROAN_KINDS for c in cases),
             "cases": [{"name": c.name, "kind": c.kind, "recording": n[0], "truth": n[1]}
                       for c, n in zip(cases, names, strict=True)]}
    path = folder / "matrix.json"
    with atomic_open(path, "w", encoding="utf-8") as fh:
        json.dump(to_jsonable(index), fh, indent=1, allow_nan=False)
    return path
