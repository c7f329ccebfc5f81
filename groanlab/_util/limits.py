"""Resource budgets: what one read or one computation may cost, checked before allocating.

- **Decoded bytes per read**: what a reader may decompress or materialise from one file
  is at most ``EXPANSION_RATIO`` times its size on disk, but never less than
  ``FLOOR_BYTES`` nor more than ``CAP_BYTES``; the environment variable
  ``GROANLAB_MAX_DECODED_BYTES`` (bytes; suffixes ``K``, ``M``, ``G``, ``T`` in powers of
  1024) replaces that budget. A small file therefore never costs gigabytes.
- **Samples per array**: a uniform base built from a stated rate and duration (resampling,
  simulation grids, viewer time lines) holds at most ``MAX_SAMPLES`` samples.

Both raise :class:`groanlab.errors.ResourceLimitError` (exit code 2) naming the input
and the limit.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from groanlab.errors import GroanlabError, ResourceLimitError

#: Environment variable replacing the decoded-bytes budget of every read (bytes).
ENV_MAX_DECODED = "GROANLAB_MAX_DECODED_BYTES"
#: Decoded bytes allowed per byte on disk.
EXPANSION_RATIO = 100
#: Decoded bytes every read may use, however small the file (bytes).
FLOOR_BYTES = 256 * 2**20
#: Decoded bytes no read may exceed without ``GROANLAB_MAX_DECODED_BYTES`` (bytes).
CAP_BYTES = 16 * 2**30
#: Most samples of one array built from a rate and a duration (8 GB as float64).
MAX_SAMPLES = 10**9

_SUFFIXES = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def parse_bytes(text: str) -> int:
    """Bytes of ``"5e8"``, ``"512M"``, ``"4G"`` (suffixes in powers of 1024).

    Raises
    ------
    GroanlabError
        Not a positive number of bytes; the message names ``GROANLAB_MAX_DECODED_BYTES``.
    """
    raw = text.strip().upper().removesuffix("B").removesuffix("I")
    suffix = raw[-1:] if raw[-1:] in _SUFFIXES else ""
    try:
        value = float(raw[:len(raw) - len(suffix)]) * _SUFFIXES[suffix]
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 1):
        raise GroanlabError(f"{ENV_MAX_DECODED}={text!r}: not a number of bytes "
                            "(e.g. 2000000000, 512M, 4G)")
    return int(value)


def decoded_limit(size_on_disk: int) -> int:
    """The decoded-bytes budget (bytes) of a read of a file of ``size_on_disk`` bytes."""
    override = os.environ.get(ENV_MAX_DECODED, "").strip()
    if override:
        return parse_bytes(override)
    return min(CAP_BYTES, max(FLOOR_BYTES, EXPANSION_RATIO * max(0, int(size_on_disk))))


def _size(n: float) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n:.0f} bytes"


class DecodedBudget:
    """What one read of ``path`` may still decode (bytes); :meth:`spend` before allocating.

    Parameters
    ----------
    path : path-like
        The file read (its size on disk sets the budget, :func:`decoded_limit`).
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        try:
            self.size_on_disk = self.path.stat().st_size
        except OSError:
            self.size_on_disk = 0
        self.limit = decoded_limit(self.size_on_disk)
        self.spent = 0

    @property
    def remaining(self) -> int:
        """Bytes left to decode."""
        return max(0, self.limit - self.spent)

    def check(self, nbytes: float, what: str) -> None:
        """Refuse ``nbytes`` more decoded bytes for ``what`` when the budget lacks them.

        Raises
        ------
        ResourceLimitError
            The read would decode more than the budget; names the file, ``what``, the
            budget and ``GROANLAB_MAX_DECODED_BYTES``.
        """
        if not nbytes <= self.remaining:  # NaN refused too
            raise ResourceLimitError(
                f"{self.path}: {what} would decode {_size(self.spent + nbytes)}, beyond the "
                f"decoded-bytes budget of {_size(self.limit)} for this "
                f"{_size(self.size_on_disk)} file (set {ENV_MAX_DECODED} to allow more)")

    def spend(self, nbytes: float, what: str) -> None:
        """:meth:`check`, then account for ``nbytes`` about to be decoded for ``what``."""
        self.check(nbytes, what)
        self.spent += int(nbytes)


def check_samples(count: float, what: str) -> int:
    """``count`` as an int when it is at most :data:`MAX_SAMPLES` (and finite, >= 0).

    Parameters
    ----------
    count : float
        Samples about to be allocated (e.g. duration (s) x rate (Hz) + 1).
    what : str
        The input or parameter responsible, named in the error.

    Raises
    ------
    ResourceLimitError
        ``count`` is not finite, negative or above :data:`MAX_SAMPLES`.
    """
    if not (math.isfinite(count) and count >= 0):
        raise ResourceLimitError(f"{what}: {count} samples (a rate or a duration that is "
                                 "not finite or negative)")
    if count > MAX_SAMPLES:
        raise ResourceLimitError(f"{what}: {count:.3g} samples, above the limit of "
                                 f"{MAX_SAMPLES:.0e} samples per array; refused before "
                                 "allocating")
    return int(count)
