"""Fuzzing the MAT reader with damaged copies of valid files, in a child process.

scipy's compiled MAT v5 reader crashed the interpreter (segmentation fault) on a data
element with an invalid type code, and on a real array flagged complex;
``groanlab.io.mat.check`` now refuses such files first. The mutations run in a child
process so that a regression fails this test instead of killing the test session.
``HYPOTHESIS_PROFILE=long`` (see README) runs about 65 times more inputs.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

LONG = os.environ.get("HYPOTHESIS_PROFILE") == "long"
MUTANTS = 20_000 if LONG else 300

CHILD = textwrap.dedent("""
    import collections, json, sys, warnings
    from pathlib import Path
    import numpy as np
    import scipy.io
    import groanlab
    from groanlab.errors import GroanlabError

    folder, n = Path(sys.argv[1]), int(sys.argv[2])
    rng = np.random.default_rng(20261214)
    t = np.arange(300) / 1e3
    outcomes = collections.Counter()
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
    for i in range(n):
        data = bytearray(bases[i % 2])
        for _ in range(int(rng.integers(1, 6))):
            data[int(rng.integers(0, len(data)))] = int(rng.integers(0, 256))
        if rng.random() < 0.3:
            data = data[: int(rng.integers(100, len(data)))]
        cases.append(bytes(data))
    target = folder / "mutant.mat"
    for data in cases:
        target.write_bytes(data)
        (folder / "last.mat").write_bytes(data)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                groanlab.read(target)
                outcomes["ok"] += 1
            except GroanlabError as exc:
                outcomes["error"] += 1
                assert "\\n" not in str(exc).strip()
            except Exception as exc:
                outcomes[f"{type(exc).__name__}: {exc}"[:120]] += 1
    print(json.dumps(outcomes))
""")


def test_damaged_mat_files_never_crash(tmp_path):
    proc = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path), str(MUTANTS)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, (f"child died with {proc.returncode} on "
                                  f"{tmp_path / 'last.mat'}: {proc.stderr[-2000:]}")
    outcomes = json.loads(proc.stdout.strip().splitlines()[-1])
    assert set(outcomes) <= {"ok", "error"}, outcomes
    assert outcomes["error"] >= 2 and sum(outcomes.values()) == MUTANTS + 2
