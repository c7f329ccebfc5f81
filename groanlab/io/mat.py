"""MATLAB .mat recordings (first version; refined below)."""

from __future__ import annotations

import os

import numpy as np
import scipy.io

from groanlab.errors import ChannelError, FormatError
from groanlab.recording import Recording, Signal

NAME = "mat"
SUFFIXES = (".mat",)


def sniff(head: bytes) -> bool:
    """True for MATLAB v5 or v7.3 headers."""
    return head.startswith(b"MATLAB 5.0 MAT-file") or head[:8] == b"\x89HDF\r\n\x1a\n"


def read(path: str | os.PathLike, *, channels=None, t_from=None, t_to=None,
         strict: bool = False) -> Recording:
    """Read a v5 .mat file with a time vector ``t``."""
    try:
        data = scipy.io.loadmat(path, squeeze_me=True)
    except Exception as exc:
        raise FormatError(f"{path}: {exc}") from None
    t = np.asarray(data["t"], dtype=float)
    sigs = [Signal.from_times(k, t, np.asarray(v, dtype=float)) for k, v in data.items()
            if not k.startswith("__") and k != "t" and np.size(v) == t.size]
    rec = Recording(sigs)
    if channels is not None:
        for c in channels:
            if c not in rec:
                raise ChannelError(f"{path}: no channel {c!r}")
        rec = rec.select(channels)
    return rec.window(t_from, t_to)
