"""CSV/TSV recordings (first version; refined below)."""

from __future__ import annotations

import os

import numpy as np
import pandas as pd

from groanlab.errors import ChannelError, FormatError
from groanlab.recording import Recording, Signal

NAME = "csv"
SUFFIXES = (".csv", ".tsv", ".txt")


def sniff(head: bytes) -> bool:
    """True if ``head`` looks like delimited text."""
    if b"\x00" in head:
        return False
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return any(d in text for d in (",", ";", "\t", " "))


def read(path: str | os.PathLike, *, channels=None, t_from=None, t_to=None,
         strict: bool = False) -> Recording:
    """Read a CSV file whose first column is time in seconds."""
    try:
        df = pd.read_csv(path, sep=None, engine="python")
    except Exception as exc:
        raise FormatError(f"{path}: {exc}") from None
    t = np.asarray(df.iloc[:, 0], dtype=float)
    sigs = [Signal.from_times(str(c), t, np.asarray(df[c], dtype=float)) for c in df.columns[1:]]
    rec = Recording(sigs)
    if channels is not None:
        for c in channels:
            if c not in rec:
                raise ChannelError(f"{path}: no channel {c!r}")
        rec = rec.select(channels)
    return rec.window(t_from, t_to)
