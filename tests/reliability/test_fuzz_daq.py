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

import os
import textwrap
from pathlib import Path

from mutants import run_child

LONG = os.environ.get("HYPOTHESIS_PROFILE") == "long"
PER_FORMAT = 1000 if LONG else 50
TESTS = Path(__file__).resolve().parents[1]

CHILD = textwrap.dedent("""
    import json, sys
    from pathlib import Path
    import numpy as np
    sys.path[:0] = [sys.argv[3], sys.argv[4]]
    import daq_makers as dm
    from mutants import mutant, read_each
    import groanlab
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
    cases = ((suffix, mutant(base.read_bytes(), rng))
             for suffix, base in bases.items() for _ in range(n))
    print(json.dumps(read_each(cases, folder)))
""")


def test_damaged_daq_files_never_crash(tmp_path):
    outcomes = run_child(CHILD, tmp_path, str(PER_FORMAT), str(TESTS / "io"), timeout=1800)
    assert outcomes["ok"] > 0 and outcomes["error"] > 0
    assert sum(outcomes.values()) == 7 * PER_FORMAT
