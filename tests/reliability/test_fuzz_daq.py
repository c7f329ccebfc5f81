"""Fuzzing the TDMS, MDF, UFF, LVM, WAV and HDF5 readers with damaged copies of valid
files, in a child process.

Valid files are written by npTDMS, asammdf, pyuff (58b), LVM text
(tests/io/daq_makers.py), groanlab's HDF5 and WAV writers, and one real ASCII UFF (HBM
catman). The HDF5 base is groanlab's (fixed-length string attributes): a damaged
variable-length string attribute (h5py's default for ``str``) crashed the HDF5 library
itself (segmentation fault in ``H5Aread``, found by the long run), which no check before
the read can rule out.
Each copy gets 1-5 random bytes overwritten or is cut at a random place; reading it
must give a Recording or a one-line GroanlabError. The child process turns a crash of
a compiled library (libsndfile, HDF5) into a failure of this test instead of the
session. ``HYPOTHESIS_PROFILE=long`` runs 20 times more inputs.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

LONG = os.environ.get("HYPOTHESIS_PROFILE") == "long"
PER_FORMAT = 1000 if LONG else 50
TESTS = Path(__file__).resolve().parents[1]

CHILD = textwrap.dedent("""
    import collections, json, sys, warnings
    from pathlib import Path
    import numpy as np
    sys.path.insert(0, sys.argv[3])
    import daq_makers as dm
    import groanlab
    from groanlab.errors import GroanlabError
    from groanlab.recording import Recording, Signal

    folder, n = Path(sys.argv[1]), int(sys.argv[2])
    t = np.arange(300) / 1e3
    rec = Recording([Signal("Pad accel X", np.sin(2 * np.pi * 37 * t), "m/s^2", fs=1e3),
                     Signal("Disc accel X", np.cos(2 * np.pi * 37 * t), "m/s^2", fs=1e3)],
                    {"start_ns": 10**18})
    bases = {
        ".tdms": dm.make_tdms(rec, folder / "b.tdms"), ".mf4": dm.make_mdf(rec, folder / "b.mf4"),
        ".uff": dm.make_uff(rec, folder / "b.uff"), ".lvm": dm.make_lvm(rec, folder / "b.lvm"),
        ".h5": groanlab.write(rec, folder / "b.h5"), ".wav": groanlab.write(rec, folder / "b.wav"),
        ".unv": dm.REAL_DAQ / "uff" / "time-history-not-all-columns-filled.uff"}
    rng = np.random.default_rng(20261218)
    outcomes = collections.Counter()
    for suffix, base in bases.items():
        whole = base.read_bytes()
        target = folder / f"mutant{suffix}"
        for _ in range(n):
            data = bytearray(whole)
            if rng.random() < 0.3:
                data = data[: int(rng.integers(1, len(data)))]
            else:
                for _ in range(int(rng.integers(1, 6))):
                    data[int(rng.integers(0, len(data)))] = int(rng.integers(0, 256))
            target.write_bytes(bytes(data))
            (folder / f"last{suffix}").write_bytes(bytes(data))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    groanlab.read(target)
                    outcomes["ok"] += 1
                except GroanlabError as exc:
                    outcomes["error"] += 1
                    assert "\\n" not in str(exc).strip()
                except Exception as exc:
                    outcomes[f"{suffix} {type(exc).__name__}: {exc}"[:160]] += 1
    print(json.dumps(outcomes))
""")


def test_damaged_daq_files_never_crash(tmp_path):
    proc = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path), str(PER_FORMAT),
                           str(TESTS / "io")], capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, (f"child died with {proc.returncode} (last inputs: "
                                  f"{tmp_path}/last.*): {proc.stderr[-2000:]}")
    outcomes = json.loads(proc.stdout.strip().splitlines()[-1])
    assert set(outcomes) <= {"ok", "error"}, outcomes
    assert outcomes["ok"] > 0 and outcomes["error"] > 0
    assert sum(outcomes.values()) == 7 * PER_FORMAT
