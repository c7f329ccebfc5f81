"""Read .rrd files back with rerun-sdk's own reader, for the viz tests."""

from __future__ import annotations

import os
import shutil
import subprocess
from collections import Counter
from pathlib import Path

import numpy as np
import pyarrow as pa


def temporal_row_counts(path: Path) -> Counter:
    """Entity path (without the leading ``/``) -> rows on the ``time`` timeline, summed
    over every chunk (table views would collapse repeated timestamps; chunks do not)."""
    import rerun.chunk as rrc

    counts: Counter = Counter()
    for chunk in rrc.RrdReader(path).stream():
        if not chunk.is_static and "time" in chunk.timeline_names:
            counts[chunk.entity_path.lstrip("/")] += chunk.num_rows
    return counts


def static_entities(path: Path) -> set[str]:
    """Entity paths with static data (styling, text documents, PSD bar charts)."""
    import rerun.chunk as rrc

    return {c.entity_path.lstrip("/") for c in rrc.RrdReader(path).stream() if c.is_static}


def column(path: Path, entity: str, name: str) -> np.ndarray:
    """All values of one column (timeline or component) of ``entity``, chunk after chunk,
    flattening list columns (one component batch per row)."""
    import rerun.chunk as rrc

    parts = []
    for chunk in rrc.RrdReader(path).stream():
        if chunk.entity_path.lstrip("/") != entity:
            continue
        batch = chunk.to_record_batch()
        if name not in batch.schema.names:
            continue
        col = batch.column(name)
        if pa.types.is_list(col.type) or pa.types.is_large_list(col.type):
            col = col.flatten()
        if pa.types.is_timestamp(col.type) or pa.types.is_duration(col.type):
            col = col.cast(pa.int64())
        parts.append(col.to_numpy(zero_copy_only=False))
    return np.concatenate(parts) if parts else np.array([])


def text_document(path: Path, entity: str) -> str:
    """The text of the TextDocument logged at ``entity``."""
    values = column(path, entity, "TextDocument:text")
    assert values.size == 1, f"{entity}: expected one text document, got {values.size}"
    return str(values[0])


def rerun_env(home: Path) -> dict[str, str]:
    """Environment for the ``rerun`` CLI with its config (and analytics) under ``home``."""
    env = dict(os.environ, HOME=str(home), XDG_CONFIG_HOME=str(home / ".config"),
               XDG_DATA_HOME=str(home / ".local"), XDG_RUNTIME_DIR=str(home / "run"))
    (home / "run").mkdir(parents=True, exist_ok=True, mode=0o700)
    return env


def rerun_cli(*args: str, home: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run the ``rerun`` CLI installed with rerun-sdk (analytics switched off first)."""
    exe = shutil.which("rerun")
    assert exe, "the rerun CLI (from rerun-sdk) is not on PATH"
    env = rerun_env(home)
    subprocess.run([exe, "analytics", "disable"], env=env, capture_output=True, timeout=60,
                   check=False)
    return subprocess.run([exe, *args], env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)
