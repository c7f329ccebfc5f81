"""A batch killed mid-run (SIGKILL or SIGTERM, seeded random points): no output is
partial, and the next run resumes what was stored, leaves no temporary file and writes
the whole summary and report."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from validate_rig import rig_recording, spec_text

ROOT = Path(__file__).resolve().parents[2]
RECORDINGS = ("a.csv", "b.csv", "c.csv")


def _temporaries(folder: Path) -> list[Path]:
    return sorted(folder.rglob(".*.tmp"))


def _batch(folder: Path) -> list[str]:
    runs = folder / "runs"
    runs.mkdir()
    for seed, name in enumerate(RECORDINGS, start=11):
        rig_recording(runs / name, seed=seed, duration=2.0, fs=2000.0)
    (folder / "spec.toml").write_text(spec_text("runs/*.csv"), encoding="utf-8")
    return ["validate", "spec.toml", "--results", "results", "--report", "report",
            "--scheduler", "serial", "--json"]


def _run(args: list[str], cwd: Path, *, kill: tuple[int, float] | None = None):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "GROANLAB_PROGRESS": "0"}
    proc = subprocess.Popen([sys.executable, "-m", "groanlab", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if kill is not None:
        time.sleep(kill[1])
        proc.send_signal(kill[0])
    out, err = proc.communicate(timeout=1200)
    return proc.returncode, out, err


def _whole_outputs(cwd: Path) -> None:
    """Every stored result and the summary parse whole (a partial file would not)."""
    for path in sorted((cwd / "results").glob("*.json")) if (cwd / "results").is_dir() else []:
        json.loads(path.read_text(encoding="utf-8"))
    for path in sorted((cwd / "report").rglob("*.json")) if (cwd / "report").is_dir() else []:
        json.loads(path.read_text(encoding="utf-8"))


def _kill_and_resume(tmp_path: Path, sig: int, n: int, seed: int) -> None:
    args = _batch(tmp_path)
    reference_dir = tmp_path / "reference"
    reference_dir.mkdir()
    for name in ("runs", "spec.toml"):
        os.symlink(tmp_path / name, reference_dir / name)
    start = time.monotonic()
    code, out, err = _run(args, reference_dir)
    duration = time.monotonic() - start
    assert code in (0, 1), err
    reference = json.loads(out)
    verdicts = [r["verdict"] for r in reference["recordings"]]
    rng = random.Random(seed)
    for i in range(n):
        code, _, err = _run(args, tmp_path, kill=(sig, rng.uniform(0.2, duration)))
        assert code in (0, 1, 128 + sig, -sig), (i, code, err[-500:])
        _whole_outputs(tmp_path)
        if sig == signal.SIGTERM:
            assert not _temporaries(tmp_path), (i, _temporaries(tmp_path))
    stored = len(list((tmp_path / "results").glob("*.json"))) \
        if (tmp_path / "results").is_dir() else 0
    code, out, err = _run(args, tmp_path)
    assert code in (0, 1), err
    summary = json.loads(out)
    assert [r["verdict"] for r in summary["recordings"]] == verdicts
    assert summary["n_resumed"] == stored
    assert not _temporaries(tmp_path), _temporaries(tmp_path)
    _whole_outputs(tmp_path)
    assert (tmp_path / "report" / "index.html").is_file()


def test_sigkill_at_3_random_points_of_a_batch_then_the_rerun_resumes(tmp_path):
    _kill_and_resume(tmp_path, signal.SIGKILL, n=3, seed=18)


@pytest.mark.slow
def test_sigterm_at_50_random_points_of_a_batch(tmp_path):
    _kill_and_resume(tmp_path, signal.SIGTERM, n=50, seed=18)
