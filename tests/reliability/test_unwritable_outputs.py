"""Outputs that cannot be written (issue 18, class 9): a folder the user may not write
in, and a file beyond the file size limit (``ulimit -f``, EFBIG). Each is one
``error:`` line naming the output and exit 2; no partial output, no temporary file, no
library log line."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from groanlab.cli import main
from groanlab.io import write
from groanlab.recording import Recording, Signal

ROOT = Path(__file__).resolve().parents[2]
#: File size limit of the EFBIG runs (bytes): below every output of the runs.
FSIZE = 64 * 1024


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "rig.csv"
    t = np.arange(20000) / 2000.0
    write(Recording([Signal("pad_accel", np.sin(2 * np.pi * 40 * t), "m/s^2", fs=2000.0),
                     Signal("disc_accel", np.cos(2 * np.pi * 40 * t), "m/s^2", fs=2000.0)]),
          path)
    return path


@pytest.fixture
def unwritable(tmp_path) -> Path:
    """A folder this process may not create files in: mode 555, or for root (whom modes
    do not stop) a folder under /sys (read-only in containers)."""
    if os.geteuid() != 0:
        folder = tmp_path / "locked"
        folder.mkdir(mode=0o555)
        return folder
    folder = Path("/sys/groanlab-test")
    if os.access("/sys", os.W_OK) and not _refused(folder):
        pytest.skip("running as root with a writable /sys: no unwritable folder")
    return folder


def _refused(folder: Path) -> bool:
    try:
        folder.mkdir()
    except OSError:
        return True
    folder.rmdir()
    return False


def _one_error(code: int, err: str, name: str) -> str:
    lines = [ln for ln in err.splitlines() if ln and not ln.startswith("warning:")]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: ") and name in lines[0], err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("outputs", [
    ["simulate", "minimal-1dof", "--duration", "1", "-o", "{out}/run.csv"],
    ["view", "{rec}", "--rrd", "{out}/run.rrd"],
    ["view", "{rec}", "--rrd", "{out}/sub/run.rrd"],
])
def test_an_unwritable_folder_is_exit_2_naming_the_output(outputs, unwritable, recording,
                                                          capsys):
    argv = [a.format(out=unwritable, rec=recording) for a in outputs]
    code = main(argv)
    line = _one_error(code, capsys.readouterr().err, str(unwritable))
    assert "cannot" in line
    assert not unwritable.exists() or not any(unwritable.iterdir())


def _limited() -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (FSIZE, FSIZE))


@pytest.mark.parametrize(("args", "output"), [
    (["simulate", "minimal-1dof", "--duration", "20", "--fs", "2000", "-o", "run.csv"],
     "run.csv"),
    (["view", "{rec}", "--rrd", "run.rrd"], "run.rrd"),
])
def test_a_file_beyond_the_file_size_limit_is_exit_2_without_a_partial_file(
        args, output, recording, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "GROANLAB_PROGRESS": "0"}
    env.pop("RUST_LOG", None)
    argv = [a.format(rec=recording) for a in args]
    proc = subprocess.run([sys.executable, "-m", "groanlab", *argv], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600, preexec_fn=_limited)
    line = _one_error(proc.returncode, proc.stderr, output)
    assert "File too large" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == []
