"""Damaged copies of valid files, read in a child process: what the fuzz tests share.

A fuzz test's child script imports :func:`mutant` and :func:`read_each` (this folder is
on its ``sys.path``), reads every damaged copy and prints its outcome counts as one JSON
line; the test runs it with :func:`run_child`, so that a crash of a compiled library
(scipy's MAT reader, libsndfile, HDF5) fails the test instead of killing the session.
"""

from __future__ import annotations

import collections
import json
import subprocess
import sys
import warnings
from collections.abc import Iterable
from pathlib import Path

HERE = Path(__file__).resolve().parent


def mutant(whole: bytes, rng, *, min_length: int = 1) -> bytes:
    """``whole`` cut at a random length >= ``min_length`` (3 times in 10), else with 1-5
    random bytes overwritten."""
    data = bytearray(whole)
    if rng.random() < 0.3:
        return bytes(data[: int(rng.integers(min_length, len(data)))])
    for _ in range(int(rng.integers(1, 6))):
        data[int(rng.integers(0, len(data)))] = int(rng.integers(0, 256))
    return bytes(data)


def read_each(cases: Iterable[tuple[str, bytes]], folder: Path) -> collections.Counter:
    """Read each ``(suffix, bytes)`` case through :func:`groanlab.read`.

    Each is written as ``mutant<suffix>`` and kept as ``last<suffix>`` (the input a crash
    died on). Counts ``"ok"`` (a Recording), ``"error"`` (a one-line GroanlabError) and,
    for anything else, ``"<suffix> <exception>: <message>"``.
    """
    import groanlab
    from groanlab.errors import GroanlabError

    outcomes: collections.Counter = collections.Counter()
    for suffix, data in cases:
        target = folder / f"mutant{suffix}"
        target.write_bytes(data)
        (folder / f"last{suffix}").write_bytes(data)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                groanlab.read(target)
                outcomes["ok"] += 1
            except GroanlabError as exc:
                outcomes["error"] += 1
                assert "\n" not in str(exc).strip()
            except Exception as exc:
                outcomes[f"{suffix} {type(exc).__name__}: {exc}"[:160]] += 1
    return outcomes


def run_child(code: str, folder: Path, *args: str, timeout: float) -> dict[str, int]:
    """Run ``code`` in a child interpreter (``sys.argv[1:]``: ``folder``, ``args``, this
    folder); check it did not die and that it met nothing but ``ok`` and ``error``;
    return those counts (its last output line)."""
    proc = subprocess.run([sys.executable, "-c", code, str(folder), *args, str(HERE)],
                          capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, (f"child died with {proc.returncode} (last inputs: "
                                  f"{folder}/last.*): {proc.stderr[-2000:]}")
    outcomes = json.loads(proc.stdout.strip().splitlines()[-1])
    assert set(outcomes) <= {"ok", "error"}, outcomes
    return outcomes
