"""Write the test bench's matrix: recordings with and without stick-slip, each with a truth.

    python benchmarks/make_matrix.py OUT/                  # every case (180)
    python benchmarks/make_matrix.py OUT/ --seed 16 --select bursty --workers 2

Each case is a recording groanlab reads (groanlab CSV, catman-style ASCII in g, or MCAP)
and ``<name>.truth.json`` beside it (``groan``, ``stick_fraction``,
``stick_slip_frequency_hz``, ``groan_frequency_hz``, ``burst_rate_hz``, ``topology``,
``law``, ``parameters``, ``chain``, ``snr_db`` ...); ``OUT/matrix.json`` lists them. Made by
:mod:`groanlab.testbench` (its own integrator, not groanlab's engine); deterministic
from the seed. Prints the counts and the wall time.
"""

from __future__ import annotations

import argparse
import sys
import time

from groanlab.testbench.files import write_matrix
from groanlab.testbench.matrix import GROAN_KINDS, matrix


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="output folder")
    parser.add_argument("--seed", type=int, default=16)
    parser.add_argument("--select", default="", help="only cases whose name contains this")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: CPUs)")
    args = parser.parse_args(argv)
    cases = [c for c in matrix(args.seed) if args.select in c.name]
    if not cases:
        print(f"error: no case name contains {args.select!r}", file=sys.stderr)
        return 2
    start = time.perf_counter()
    index = write_matrix(args.out, cases, workers=args.workers)
    n_groan = sum(c.kind in GROAN_KINDS for c in cases)
    print(f"{len(cases)} cases ({n_groan} with stick-slip, {len(cases) - n_groan} without) "
          f"in {time.perf_counter() - start:.1f} s -> {index}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
