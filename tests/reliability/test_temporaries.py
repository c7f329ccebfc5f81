"""No temporary file outlives its run; no output is partial after SIGTERM or SIGKILL.

- SIGTERM (the default of ``timeout`` and ``kill``) unwinds the command line like
  Ctrl-C, so the temporary file of a write in progress is removed.
- A temporary file left by a killed process (SIGKILL) is removed by the next write to
  the same folder once its process is gone; a concurrent writer's file survives.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

from groanlab._util.atomic import atomic_open, remove_stale_temporaries, scratch_folder

ROOT = Path(__file__).resolve().parents[2]


def _temporaries(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob(".*.tmp"))


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_a_killed_writers_temporary_is_removed_by_the_next_write(tmp_path):
    stale = tmp_path / f".out.csv.{_dead_pid()}.abcd1234.tmp"
    stale.write_text("half a file")
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        live = tmp_path / f".other.csv.{sleeper.pid}.wxyz5678.tmp"
        live.write_text("being written")
        foreign = tmp_path / ".notes.tmp"  # not one of groanlab's temporaries
        foreign.write_text("mine")
        with atomic_open(tmp_path / "out.csv", "w") as fh:
            fh.write("# groanlab\n")
        assert not stale.exists()
        assert live.exists() and foreign.exists()
        assert remove_stale_temporaries(tmp_path) == []
    finally:
        sleeper.kill()
        sleeper.wait()
    assert remove_stale_temporaries(tmp_path) == [live]


def test_a_killed_runs_scratch_folder_is_removed_by_the_next_one(tmp_path, monkeypatch):
    """Scratch folders in the system's temporary folder (Chromium's profile when printing
    report.pdf, asammdf's copies) go with their block, and those of a SIGKILLed run with
    the next scratch folder made; a live process's and other programs' names stay."""
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    dead = tmp_path / f".groanlab-print.{_dead_pid()}.abcd1234.tmp"
    (dead / "profile").mkdir(parents=True)
    (dead / "report.html").write_text("<html>")
    live = tmp_path / f".groanlab-print.{os.getppid()}.abcd1234.tmp"
    live.mkdir()
    other = tmp_path / f".other.{_dead_pid()}.abcd1234.tmp"  # not groanlab's
    other.write_text("theirs")
    with scratch_folder("mdf") as work:
        assert work.parent == tmp_path and work.is_dir()
        (work / "copy.mf4").write_bytes(b"MDF")
        assert not dead.exists() and live.is_dir() and other.is_file()
    assert not work.exists()
    assert sorted(tmp_path.iterdir()) == sorted([live, other])


def test_a_temporary_name_fits_the_file_system_for_a_long_output_name(tmp_path):
    name = "x" * 250 + ".csv"  # 254 bytes: the final name fits, a longer one would not
    with atomic_open(tmp_path / name, "w") as fh:
        fh.write("# groanlab\n")
    assert (tmp_path / name).read_text() == "# groanlab\n"


def _run(args: list[str], cwd: Path, *, kill_after: float | None = None):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "GROANLAB_PROGRESS": "0"}
    proc = subprocess.Popen([sys.executable, "-m", "groanlab", *args], cwd=cwd, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if kill_after is not None:
        time.sleep(kill_after)
        proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=600)
    return proc.returncode, err


def _kill_points(args, outputs, cwd: Path, *, n: int, seed: int) -> None:
    """SIGTERM ``args`` at ``n`` seeded random points of a normal run's duration; after
    each no temporary is left and every output is absent or whole; a last full run
    leaves no temporary and writes the whole outputs."""
    start = time.monotonic()
    code, err = _run(args, cwd)
    duration = time.monotonic() - start
    assert code in (0, 1), err
    reference = {p: (cwd / p).read_bytes() for p in outputs}
    rng = random.Random(seed)
    for i in range(n):
        for p in outputs:
            (cwd / p).unlink(missing_ok=True)
        code, err = _run(args, cwd, kill_after=rng.uniform(0.2, duration))
        assert code in (0, 1, 143, -signal.SIGTERM), (i, code, err[-500:])
        assert not _temporaries(cwd), (i, _temporaries(cwd))
        for p in outputs:
            assert not (cwd / p).exists() or (cwd / p).read_bytes() == reference[p], (i, p)
    code, err = _run(args, cwd)
    assert code in (0, 1) and not _temporaries(cwd)
    assert all((cwd / p).read_bytes() == reference[p] for p in outputs)


SIMULATE = ["simulate", "minimal-1dof", "--duration", "200", "--fs", "2000", "-o", "run.csv"]


def test_sigterm_at_random_points_of_simulate_leaves_nothing_partial(tmp_path):
    _kill_points(SIMULATE, ["run.csv"], tmp_path, n=4, seed=18)
