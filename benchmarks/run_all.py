"""Run every benchmark in this folder: ``python benchmarks/run_all.py [NAME ...]``.

Each ``bench_*.py`` times a groanlab fast path and its baseline side by side in one
process and prints the ratios; this script runs them one after the other (each in its own
process, so peak-memory figures do not mix) and prints a summary of the wall time.
The long ones (:data:`LONG`) run only when named.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: Run only when named: the campaign takes an hour or more at its default size.
LONG = ("bench_campaign",)
#: Not timing benchmarks of their own: they take a command line or a matrix folder
#: (bench_compile profiles a command; bench_features scores a matrix; bench_stick_helpers
#: holds the baselines bench_signal times).
NOT_RUN = ("bench_compile", "bench_features", "bench_stick_helpers")


def main(argv: list[str]) -> int:
    scripts = [s for s in sorted(HERE.glob("bench_*.py")) if s.stem not in NOT_RUN]
    if argv:
        scripts = [s for s in scripts if any(name in s.stem for name in argv)]
    else:
        scripts = [s for s in scripts if s.stem not in LONG]
    failed = []
    timings = []
    for script in scripts:
        print(f"\n=== {script.name} ===", flush=True)
        start = time.perf_counter()
        code = subprocess.call([sys.executable, str(script)], cwd=HERE.parent)
        timings.append((script.name, time.perf_counter() - start, code))
        if code:
            failed.append(script.name)
    print("\n=== summary ===")
    for name, seconds, code in timings:
        print(f"{name:28s} {seconds:7.1f} s  {'ok' if code == 0 else f'exit {code}'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
