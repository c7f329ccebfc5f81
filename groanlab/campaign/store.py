"""The campaign's results store: ``recordings.parquet`` and ``episodes.parquet``.

One row per recording (key ``path``) and one per groan episode (key ``path`` +
``episode_index``); the columns are :data:`RECORDING_COLUMNS` and
:data:`EPISODE_COLUMNS` (docs/campaign.md), then the conditions (named as the user named
them, or SI with the unit in the name, each with ``<condition>_source``). Every row
carries ``schema_version`` and the files' schema metadata too. Written atomically
(:mod:`groanlab._util.atomic`) with pyarrow.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from groanlab._util.atomic import atomic_path
from groanlab.errors import GroanlabError

#: Version of the store's columns and their meaning; bump when they change.
SCHEMA_VERSION = 1
RECORDINGS_FILE = "recordings.parquet"
EPISODES_FILE = "episodes.parquet"

#: Fixed columns of recordings.parquet: name -> (pyarrow type name, meaning, SI unit).
RECORDING_COLUMNS: dict[str, tuple[str, str]] = {
    "schema_version": ("int32", "version of this schema"),
    "path": ("string", "the recording, relative to the campaign root ('/'-separated)"),
    "stop_index": ("int32", "position in the campaign: by start time, then path"),
    "format": ("string", "reader that read it (csv, mcap, mat ...)"),
    "content_hash": ("string", "sha256 of the file's bytes (hex)"),
    "resume_key": ("string", "digest of content hash, settings fingerprint and version"),
    "analysed_at": ("string", "UTC time of the analysis (ISO 8601)"),
    "start_ns": ("int64", "absolute start (ns since 1970, UTC) when the file states it"),
    "duration_s": ("float64", "length of the analysed record (s)"),
    "fs_hz": ("float64", "sample rate of the pad channel (Hz)"),
    "groan": ("bool", "stick-slip found (analysis: groan_confidence >= 0.5)"),
    "groan_confidence": ("float64", "[0, 1], analysis"),
    "groan_frequency_hz": ("float64", "peak of the pad-acceleration PSD in the groan band (Hz)"),
    "stick_slip_frequency_hz": ("float64", "median breakaway rate inside episodes (Hz)"),
    "burst_rate_hz": ("float64", "bursts per second of bursty groan (Hz); null otherwise"),
    "level_rms_m_s2": ("float64", "pad-acceleration RMS in the groan band (m/s^2)"),
    "level_rms_g": ("float64", "the same in g (9.80665 m/s^2)"),
    "stick_fraction": ("float64", "share of samples in stick; null without stick-slip"),
    "n_stick_phases": ("int32", "stick phases found"),
    "n_episodes": ("int32", "groan episodes (rows of episodes.parquet)"),
    "r200": ("float64", "Seemann-Hetzler r200 of the pad displacement"),
    "spectral_centroid_hz": ("float64", "spectral centroid of the pad displacement (Hz)"),
    "spl_db": ("float64", "sound pressure level re 20 uPa (microphone channel), dB"),
    "verdict": ("string", "validation verdict pass/fail/undecided; null without a model"),
    "error": ("string", "null, or the one-line message of why it could not be analysed"),
    "warnings": ("list<string>", "warnings about this recording"),
    "report": ("string", "its HTML report (relative to the store) with --report"),
    "rrd": ("string", "its Rerun .rrd (relative to the store) with --rrd"),
    "file_conditions": ("string", "JSON: conditions the file states (metadata, channels)"),
    "groanlab_version": ("string", "groanlab that analysed it"),
    "python_version": ("string", "Python"),
    "numpy_version": ("string", "numpy"),
    "scipy_version": ("string", "scipy"),
}

#: Columns of episodes.parquet: name -> (pyarrow type name, meaning).
EPISODE_COLUMNS: dict[str, tuple[str, str]] = {
    "schema_version": ("int32", "version of this schema"),
    "path": ("string", "the recording (key into recordings.parquet)"),
    "episode_index": ("int32", "0, 1, ... within the recording"),
    "start_s": ("float64", "start of the episode (s from the record start)"),
    "end_s": ("float64", "end (s)"),
    "n_cycles": ("int32", "breakaways in the episode"),
    "stick_slip_frequency_hz": ("float64", "(n - 1) / (last - first) breakaway (Hz)"),
    "stick_fraction": ("float64", "share of the episode in stick"),
    "rms": ("float64", "RMS of the high-passed pad channel in the episode (its SI unit)"),
}


def _arrow_type(name: str):
    import pyarrow as pa

    if name == "list<string>":
        return pa.list_(pa.string())
    return pa.bool_() if name == "bool" else getattr(pa, name)()


def _condition_type(values: list[Any]):
    import pyarrow as pa

    present = [v for v in values if v is not None]
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.int64(), values
    if present and all(isinstance(v, int | float) and not isinstance(v, bool)
                       for v in present):
        return pa.float64(), [None if v is None else float(v) for v in values]
    return pa.string(), [None if v is None else str(v) for v in values]


def to_table(rows: list[dict[str, Any]], fixed: dict[str, tuple[str, str]]):
    """A pyarrow Table: ``fixed`` columns typed, the others (conditions) inferred."""
    import pyarrow as pa

    extra = sorted({k for r in rows for k in r if k not in fixed})
    fields, arrays = [], []
    for name, (kind, meaning) in fixed.items():
        typ = _arrow_type(kind)
        values = [r.get(name) for r in rows]
        if name == "schema_version":
            values = [SCHEMA_VERSION] * len(rows)
        fields.append(pa.field(name, typ, metadata={"description": meaning}))
        arrays.append(pa.array(values, type=typ))
    for name in extra:
        typ, values = _condition_type([r.get(name) for r in rows])
        fields.append(pa.field(name, typ, metadata={"description": "condition"}))
        arrays.append(pa.array(values, type=typ))
    from groanlab import __version__

    meta = {"schema_version": str(SCHEMA_VERSION), "groanlab": __version__}
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields, metadata=meta))


def write_table(table, path: Path) -> Path:
    """Write ``table`` to ``path`` as Parquet, atomically."""
    import pyarrow.parquet as pq

    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return path


def write_store(out: Path, rows: list[dict[str, Any]],
                episodes: list[dict[str, Any]]) -> dict[str, Path]:
    """Write both files of the store into ``out``; returns their paths."""
    out = Path(out)
    return {"recordings": write_table(to_table(rows, RECORDING_COLUMNS), out / RECORDINGS_FILE),
            "episodes": write_table(to_table(episodes, EPISODE_COLUMNS), out / EPISODES_FILE)}


def is_store(folder: str | Path) -> bool:
    """Whether ``folder`` holds a campaign store."""
    return (Path(folder) / RECORDINGS_FILE).is_file()


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Rows of one store file (empty when absent).

    Raises
    ------
    GroanlabError
        The file is not Parquet, or of another schema version.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not Path(path).is_file():
        return []
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        raise GroanlabError(f"{path}: not a readable results store ({exc}); "
                            "remove it or choose another -o") from None
    version = (table.schema.metadata or {}).get(b"schema_version", b"").decode()
    if version != str(SCHEMA_VERSION):
        raise GroanlabError(f"{path}: store schema version {version or 'unknown'}, this "
                            f"groanlab writes {SCHEMA_VERSION}; analyse into a new folder "
                            "(or remove the store)")
    return table.to_pylist()


def read_store(out: str | Path) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Recording rows and episode rows of the store in ``out`` (empty when none)."""
    out = Path(out)
    return read_rows(out / RECORDINGS_FILE), read_rows(out / EPISODES_FILE)


def file_conditions(row: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """The stored ``file_conditions`` JSON of a row: ``[(source, {column: value})]``."""
    try:
        data = json.loads(row.get("file_conditions") or "[]")
    except ValueError:
        return []
    return [(str(s), dict(v)) for s, v in data if isinstance(v, dict)]
