"""A damaged variable-length string attribute from another HDF5 writer never takes the
process down (the HDF5 library crashes in ``H5Aread`` on it): exit 2 naming it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def _vlen_file(path: Path) -> Path:
    import h5py

    with h5py.File(path, "w") as fh:
        dset = fh.create_dataset("channels/pad_accel", data=np.sin(np.arange(200) / 5.0))
        dset.attrs["rate_hz"] = 1000.0
        dset.attrs["unit"] = "m/s^2"  # a Python str: h5py writes a variable-length string
        dset.attrs["role"] = "pad_accel"
    return path


def _inspect(path: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "GROANLAB_PROGRESS": "0"}
    return subprocess.run([sys.executable, "-m", "groanlab", "inspect", str(path)], env=env,
                          capture_output=True, text=True, timeout=300)


def test_variable_length_strings_of_other_writers_are_read(tmp_path):
    proc = _inspect(_vlen_file(tmp_path / "other.h5"))
    assert proc.returncode == 0, proc.stderr
    assert "m/s^2" in proc.stdout and "pad_accel" in proc.stdout


def test_a_damaged_variable_length_string_attribute_is_exit_2_not_a_crash(tmp_path):
    path = _vlen_file(tmp_path / "damaged.h5")
    data = bytearray(path.read_bytes())
    at = data.find(b"unit\x00")
    # the attribute's datatype message follows its padded name: version 1, class 9
    # (variable length), then the class bits: 0x01 = string. 0x9f is no valid kind.
    assert data[at + 8] == 0x19 and data[at + 9] == 0x01, data[at:at + 16].hex()
    data[at + 9] = 0x9F
    path.write_bytes(bytes(data))
    crash = subprocess.run([sys.executable, "-c", "import h5py, sys; f = h5py.File(sys.argv[1]);"
                            " print(dict(f['channels/pad_accel'].attrs))", str(path)],
                           capture_output=True, timeout=120)
    assert crash.returncode < 0  # the library itself dies on this file (SIGSEGV)
    proc = _inspect(path)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and str(path) in errors[0] and "'unit'" in errors[0], proc.stderr
    assert "crashed" in errors[0]
