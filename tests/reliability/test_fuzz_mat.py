"""Fuzzing the MAT reader with damaged copies of valid files, in a child process.

scipy's compiled MAT v5 reader crashed the interpreter (segmentation fault) on a data
element with an invalid type code, and on a real array flagged complex;
``groanlab.io.mat.check`` refuses such files first. The mutations run in a child
process so that a regression fails this test instead of killing the test session.
``HYPOTHESIS_PROFILE=long`` (see README) runs about 65 times more inputs.
"""

from __future__ import annotations

import os
import textwrap

from mutants import run_child

LONG = os.environ.get("HYPOTHESIS_PROFILE") == "long"
MUTANTS = 20_000 if LONG else 300

CHILD = textwrap.dedent("""
    import json, sys
    from pathlib import Path
    import numpy as np
    import scipy.io
    sys.path.insert(0, sys.argv[3])
    from mutants import mutant, read_each

    folder, n = Path(sys.argv[1]), int(sys.argv[2])
    rng = np.random.default_rng(20261214)
    t = np.arange(300) / 1e3
    bases = []
    for compress in (False, True):
        path = folder / f"base{int(compress)}.mat"
        scipy.io.savemat(path, {"t": t, "x": np.sin(t), "s": {"a": t, "b": "txt"},
                                "c": [[1, "a"]]}, do_compression=compress)
        bases.append(path.read_bytes())
    # the crashes found so far: the type code of the first data element flipped, and
    # the complex flag set on a real array (scipy read a missing imaginary part)
    flipped = bytearray(bases[0])
    flipped[176] = 233
    complex_flag = bytearray(bases[0])
    complex_flag[145] |= 0x08
    cases = [bytes(flipped), bytes(complex_flag)]
    cases += [mutant(bases[i % 2], rng, min_length=100) for i in range(n)]
    print(json.dumps(read_each(((".mat", data) for data in cases), folder)))
""")


def test_damaged_mat_files_never_crash(tmp_path):
    outcomes = run_child(CHILD, tmp_path, str(MUTANTS), timeout=900)
    assert outcomes["error"] >= 2 and sum(outcomes.values()) == MUTANTS + 2
