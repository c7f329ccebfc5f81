"""A validation killed mid-run (SIGKILL or SIGTERM, seeded random points): no output is
partial, no temporary file is left (beside the outputs or in the temporary folder), and
the next run resumes what was stored and writes the whole summary and report.

The recordings are 2 s rig recordings (caliper-disc-2dof, whose kernel is compiled once
and cached), so that an uninterrupted run takes seconds of CPU time; the kill points are
drawn over the measured duration of an uninterrupted run."""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from validate_rig import rig_recording, spec_text

ROOT = Path(__file__).resolve().parents[2]
RECORDINGS = ("a.csv", "b.csv", "c.csv")


@pytest.fixture
def scratch():
    """The runs' temporary folder (``TMPDIR``), with a short path: Chromium's sockets in
    it must fit the 108 bytes of a Unix socket address."""
    folder = Path(tempfile.mkdtemp(prefix="kill-"))
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


def _temporaries(folder: Path, scratch: Path) -> list[Path]:
    """groanlab's temporaries beside the outputs, and anything left in ``scratch``."""
    return sorted([*folder.rglob(".*.tmp"), *scratch.iterdir()])


def _batch(folder: Path) -> list[str]:
    runs = folder / "runs"
    runs.mkdir()
    for seed, name in enumerate(RECORDINGS, start=11):
        rig_recording(runs / name, seed=seed, duration=2.0, fs=2000.0)
    (folder / "spec.toml").write_text(spec_text("runs/*.csv"), encoding="utf-8")
    return ["validate", "spec.toml", "--results", "results", "--report", "report",
            "--scheduler", "serial", "--json"]


def _run(args: list[str], cwd: Path, scratch: Path, *,
         kill: tuple[int, float] | None = None):
    """Run groanlab in ``cwd`` with the temporary folder ``scratch`` (``TMPDIR``),
    sending ``kill = (signal, seconds)`` after that delay."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "GROANLAB_PROGRESS": "0",
           "TMPDIR": str(scratch)}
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


def _kill_and_resume(tmp_path: Path, scratch: Path, sig: int, n: int, seed: int
                     ) -> None:
    args = _batch(tmp_path)
    reference_dir = tmp_path / "reference"
    reference_dir.mkdir()
    for name in ("runs", "spec.toml"):
        os.symlink(tmp_path / name, reference_dir / name)
    start = time.monotonic()
    code, out, err = _run(args, reference_dir, scratch)
    duration = time.monotonic() - start
    assert code in (0, 1), err
    reference = json.loads(out)
    verdicts = [r["verdict"] for r in reference["recordings"]]
    rng = random.Random(seed)
    for i in range(n):
        code, _, err = _run(args, tmp_path, scratch, kill=(sig, rng.uniform(0.2, duration)))
        assert code in (0, 1, 128 + sig, -sig), (i, code, err[-500:])
        _whole_outputs(tmp_path)
        if sig == signal.SIGTERM:
            assert not _temporaries(tmp_path, scratch), (i, _temporaries(tmp_path, scratch))
    stored = len(list((tmp_path / "results").glob("*.json"))) \
        if (tmp_path / "results").is_dir() else 0
    code, out, err = _run(args, tmp_path, scratch)
    assert code in (0, 1), err
    summary = json.loads(out)
    assert [r["verdict"] for r in summary["recordings"]] == verdicts
    assert summary["n_resumed"] == stored
    assert not _temporaries(tmp_path, scratch), _temporaries(tmp_path, scratch)
    _whole_outputs(tmp_path)
    assert (tmp_path / "report" / "index.html").is_file()


def test_sigkill_at_3_random_points_of_a_batch_then_the_rerun_resumes(tmp_path, scratch):
    _kill_and_resume(tmp_path, scratch, signal.SIGKILL, n=3, seed=18)


@pytest.mark.slow
def test_sigterm_at_50_random_points_of_a_batch(tmp_path, scratch):
    _kill_and_resume(tmp_path, scratch, signal.SIGTERM, n=50, seed=18)


def _whole_validation(cwd: Path, reference: dict[str, bytes], rrd_size: int) -> None:
    """Every output of ``validate --report report --rrd run.rrd`` is absent or whole.

    The JUnit and results.json are byte-identical to the uninterrupted run's; the HTML
    page, the PDF and the .rrd differ between runs (a creation time, a random recording
    id), so they must end as a whole one ends and the .rrd be within 1 % of the size."""
    for name, data in reference.items():
        path = cwd / name
        assert not path.exists() or path.read_bytes() == data, name
    html = cwd / "report" / "report.html"
    assert not html.exists() or html.read_text(encoding="utf-8").rstrip().endswith("</html>")
    pdf = cwd / "report" / "report.pdf"
    assert not pdf.exists() or (pdf.read_bytes().startswith(b"%PDF")
                                and b"%%EOF" in pdf.read_bytes()[-200:])
    rrd = cwd / "run.rrd"
    assert not rrd.exists() or abs(rrd.stat().st_size - rrd_size) <= 0.01 * rrd_size


@pytest.mark.slow
def test_sigterm_at_50_random_points_of_validate_report_rrd(tmp_path, scratch):
    rig_recording(tmp_path / "rig.csv", seed=11, duration=2.0, fs=2000.0)
    (tmp_path / "spec.toml").write_text(spec_text("rig.csv"), encoding="utf-8")
    args = ["validate", "spec.toml", "--report", "report", "--rrd", "run.rrd"]
    outputs = ("report/junit.xml", "report/results.json")
    code, _, err = _run(args, tmp_path, scratch)  # fills the kernel cache if it is cold
    assert code in (0, 1), err
    reference = {name: (tmp_path / name).read_bytes() for name in outputs}
    rrd_size = (tmp_path / "run.rrd").stat().st_size
    # the kill points span a warm run: a cold one (compiling) would put most of them
    # after the end of every later, warm run
    start = time.monotonic()
    code, _, err = _run(args, tmp_path, scratch)
    duration = time.monotonic() - start
    assert code in (0, 1), err
    _whole_validation(tmp_path, reference, rrd_size)
    rng = random.Random(18)
    for i in range(50):
        shutil.rmtree(tmp_path / "report", ignore_errors=True)  # none when killed early
        (tmp_path / "run.rrd").unlink(missing_ok=True)
        kill = (signal.SIGTERM, rng.uniform(0.2, duration))
        code, _, err = _run(args, tmp_path, scratch, kill=kill)
        assert code in (0, 1, 2, 128 + signal.SIGTERM, -signal.SIGTERM), (i, code, err[-500:])
        if code == 2:  # interrupted: one line saying so, no traceback
            assert "Traceback" not in err and err.count("error:") == 1, (i, err[-500:])
        assert not _temporaries(tmp_path, scratch), (i, _temporaries(tmp_path, scratch))
        _whole_validation(tmp_path, reference, rrd_size)
    code, _, err = _run(args, tmp_path, scratch)
    assert code in (0, 1), err
    assert not _temporaries(tmp_path, scratch), _temporaries(tmp_path, scratch)
    assert all((tmp_path / name).read_bytes() == data for name, data in reference.items())
    _whole_validation(tmp_path, reference, rrd_size)
