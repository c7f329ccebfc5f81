"""A CSV with malformed rows spanning several pyarrow blocks reads and exits cleanly.

pyarrow parses blocks of 1 MiB on worker threads. A Python invalid-row handler held by
those threads could be released on one of them while the interpreter shuts down, which
aborts the process (``terminate called without an active exception``, exit 134), more
often when the machine is busy. Each read runs in its own interpreter, pinned to one
core (under ``-m slow`` shared with a busy process), and must end with exit 0 and the
skipped rows reported.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]

CHILD = """
import sys, warnings
import groanlab
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    rec = groanlab.read(sys.argv[1])
assert len(rec.signals) == 3, rec.signals
assert any("skipped 8 row(s)" in str(w.message) for w in caught), [str(w.message) for w in caught]
print(len(next(iter(rec.signals.values())).values))
"""

N_ROWS = 40_000


def _write_csv(path: Path) -> Path:
    """A 1.4 MB accelerometer log at 1 kHz with 8 two-field rows spread over 2 blocks."""
    rng = np.random.default_rng(18)
    lines = ["time,ax,ay,az"]
    for i in range(N_ROWS):
        if i % 5000 == 17:
            lines.append("bad,row")
        x, y, z = rng.normal(size=3)
        lines.append(f"{i / 1000:.4f},{x:.6f},{y:.6f},{z:.6f}")
    path.write_text("\n".join(lines) + "\n")
    assert path.stat().st_size > 1 << 20
    return path


@pytest.fixture(scope="module")
def big_csv(tmp_path_factory) -> Path:
    return _write_csv(tmp_path_factory.mktemp("csvexit") / "vibration.csv")


def _pin(core: int):
    return lambda: os.sched_setaffinity(0, {core})


def _reads(path: Path, runs: int, *, contended: bool) -> list[tuple[int, str, str]]:
    """Exit code, stdout and stderr of ``runs`` reads, each pinned to one core, which
    a busy loop shares when ``contended``."""
    core = min(os.sched_getaffinity(0))
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"],
                            preexec_fn=_pin(core)) if contended else None
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = []
    try:
        for _ in range(runs):
            proc = subprocess.run([sys.executable, "-c", CHILD, str(path)], env=env,
                                  capture_output=True, text=True, timeout=300,
                                  preexec_fn=_pin(core))
            out.append((proc.returncode, proc.stdout.strip(), proc.stderr))
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()
    return out


def _check(results) -> None:
    bad = [(code, err[-300:]) for code, _, err in results if code != 0]
    assert not bad, f"{len(bad)} of {len(results)} runs ended abnormally: {bad[:3]}"
    assert all(n == str(N_ROWS) for _, n, _ in results)


def test_multi_block_csv_with_bad_rows_exits_cleanly(big_csv):
    _check(_reads(big_csv, 3, contended=False))


@pytest.mark.slow
def test_multi_block_csv_with_bad_rows_exits_cleanly_50_times(big_csv):
    _check(_reads(big_csv, 50, contended=True))
