"""Rerun logging of 10 million samples: ``send_columns`` (groanlab) vs per-row ``rr.log``.

groanlab's :class:`~groanlab.viz.rerun_log.SeriesLog` sends each signal as one column
batch. The baseline is the naive loop, one ``set_time`` + ``rr.log(Scalars)`` per sample.
The loop is far too slow to run 10 million times, so it runs on a subsample of
``BASELINE_ROWS`` rows and its time is extrapolated linearly to 10 million (every call
does the same work; the per-row cost is printed for half and all of the subsample so
the linearity can be checked). Both log to an .rrd file in a temporary
folder, not to a viewer. Peak memory is tracemalloc's (Python allocations, which include
the numpy/arrow buffers passed in; Rerun's own Rust buffers are not seen), plus the
process's peak RSS.

Run: ``python benchmarks/bench_rerun.py [N_SAMPLES]``.
"""

from __future__ import annotations

import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rerun as rr
from _util import peak_memory, report, timed

from groanlab.recording import Recording, Signal
from groanlab.viz.rerun_log import SeriesLog

N_SAMPLES = 10_000_000
BASELINE_ROWS = 20_000
FS = 10_000.0


def _stream(path: Path) -> rr.RecordingStream:
    stream = rr.RecordingStream("groanlab-bench")
    stream.save(path)
    return stream


def columns_run(folder: Path, rec: Recording) -> int:
    """groanlab: every signal with one send_columns call, flushed to the .rrd file."""
    stream = _stream(folder / "columns.rrd")
    log = SeriesLog(stream)
    sig = rec["pad_accel"]
    log.series("measured/pad/raw", rec, sig.t, sig.values, name="pad [m/s^2]",
               color=(31, 119, 180))
    stream.flush()
    stream.disconnect()
    return log.counts["measured/pad/raw"]


def per_row_run(folder: Path, t: np.ndarray, x: np.ndarray) -> int:
    """Baseline: one set_time + rr.log per sample."""
    stream = _stream(folder / "rows.rrd")
    for ti, xi in zip(t.tolist(), x.tolist()):
        stream.set_time("time", duration=ti)
        stream.log("measured/pad/raw", rr.Scalars(xi))
    stream.flush()
    stream.disconnect()
    return t.size


def main(n: int = N_SAMPLES) -> dict:
    x = np.sin(2 * np.pi * 40.0 * np.arange(n) / FS)
    rec = Recording([Signal("pad_accel", x, "m/s^2", fs=FS, meta={"role": "pad_accel"})],
                    {"start_ns": 1_700_000_000_000_000_000})
    rows = min(BASELINE_ROWS, n)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        ours_s, sent = timed(lambda: columns_run(folder, rec), repeat=2)
        assert sent == n
        t = rec["pad_accel"].t
        half_s, _ = timed(lambda: per_row_run(folder, t[:rows // 2], x[:rows // 2]), repeat=1)
        sub_s, _ = timed(lambda: per_row_run(folder, t[:rows], x[:rows]), repeat=1)
        base_s = sub_s * n / rows
        ours_peak = peak_memory(lambda: columns_run(folder, rec))
        size = (folder / "columns.rrd").stat().st_size
    print(f"per-row baseline: {rows // 2} rows in {half_s:.3f} s "
          f"({half_s / (rows // 2) * 1e6:.1f} us/row), {rows} rows in {sub_s:.3f} s "
          f"({sub_s / rows * 1e6:.1f} us/row), extrapolated x{n / rows:g} to {n} rows")
    print(f"send_columns .rrd: {size / 2**20:.1f} MB for {n} samples; process peak RSS "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10:.0f} MB")
    return report(f"log {n} samples to .rrd", ours_s, base_s,
                  baseline="per-row rr.log (extrapolated)", ours_bytes=ours_peak,
                  size_bytes=n * 8)


if __name__ == "__main__":
    start = time.perf_counter()
    main(int(sys.argv[1]) if len(sys.argv) > 1 else N_SAMPLES)
    print(f"total {time.perf_counter() - start:.1f} s")
