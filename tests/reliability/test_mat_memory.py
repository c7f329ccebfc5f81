"""Reading a large legitimate MAT v5 file costs memory proportional to its data (issue
18, class 6): the peak RSS of a child reading it, above the same child reading a small
file, is measured against the bytes of the file's variables (child ``VmHWM``, as in
test_budgets.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
_PEAK = ("import sys\nfrom groanlab.io import read\nrec = read(sys.argv[1])\n"
         "hwm = next(ln for ln in open('/proc/self/status') if ln.startswith('VmHWM'))\n"
         "print(len(rec), int(hwm.split()[1]) * 1024)\n")


def _peak_bytes(path: Path) -> tuple[int, int]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", _PEAK, str(path)], env=env, text=True,
                         capture_output=True, timeout=600, check=True).stdout.split()
    return int(out[0]), int(out[1])


def _mat(path: Path, n: int, *, compress: bool) -> int:
    import scipy.io

    rng = np.random.default_rng(5)
    variables = {"t": np.arange(n) / 10_000.0, "pad_accel": rng.standard_normal(n),
                 "disc_accel": rng.standard_normal(n)}
    scipy.io.savemat(path, variables, do_compression=compress)
    return sum(v.nbytes for v in variables.values())


@pytest.mark.parametrize(("compress", "most"), [(False, 1.6), (True, 2.2)])
def test_a_large_mat_v5_file_peaks_near_its_data(tmp_path, compress, most):
    data = _mat(tmp_path / "big.mat", 2_000_000, compress=compress)  # 48 MB of doubles
    _mat(tmp_path / "small.mat", 1000, compress=compress)
    channels, big = _peak_bytes(tmp_path / "big.mat")
    _, base = _peak_bytes(tmp_path / "small.mat")
    assert channels == 2
    ratio = (big - base) / data
    # scipy.io.loadmat holds the variables once (1.0x uncompressed; 1.37x with the
    # inflated buffers of a compressed file, measured on 120 MB); the Signals keep its
    # arrays without copies and the time checks go block by block. Measured on a 120 MB
    # file: 1.37x uncompressed, 2.03x compressed (2.41x and 2.45x when each Signal
    # copied its values and the time base was converted and checked whole)
    assert ratio <= most, f"peak {ratio:.2f} x the data ({(big - base) / 1e6:.0f} MB)"
