"""Stick detection's run-wise helpers against the same numbers computed run by run.

Called by ``python benchmarks/bench_signal.py --stick``. The run-by-run versions here are
the plain numpy path (one ``np.median`` or one parabola fit per run, one median per fold
bin); the helpers of :mod:`groanlab.signal` compute all runs at once. Each row checks
that both give the same numbers and prints the ratio (CPU time of this process).
"""

from __future__ import annotations

import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from _util import report, timed

import groanlab
from groanlab.signal import conditioning, stickslip
from groanlab.signal.intervals import run_medians, runs


def medians_by_run(x: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """One ``np.median`` per run."""
    return np.array([np.median(x[a:b]) for a, b in bounds])


def flat_by_run(a: np.ndarray, bounds: np.ndarray, limit: float) -> np.ndarray:
    """One least-squares parabola per run (orthogonal basis), flat if it varies by at most
    ``limit`` across the run."""
    out = []
    for lo, hi in bounds:
        y = a[lo:hi]
        n = y.size
        if n < 4:
            out.append(True)
            continue
        u = np.arange(n) - (n - 1) / 2
        p2 = u * u - (n * n - 1) / 12.0
        b1 = float(np.dot(y, u) / np.dot(u, u))
        b2 = float(np.dot(y, p2) / np.dot(p2, p2))
        points = [u[0], u[-1]]
        if b2 and abs(b1 / (2 * b2)) < u[-1]:
            points.append(-b1 / (2 * b2))
        values = [b1 * p + b2 * p * p for p in points]
        out.append(max(values) - min(values) <= limit)
    return np.array(out)


def folded_by_bin(x: np.ndarray, fs: float) -> np.ndarray:
    """:func:`groanlab.signal.conditioning.folded_hum`, a median per phase bin and block."""
    hum = np.zeros_like(x)
    block = max(conditioning.MIN_QUIET_SAMPLES, round(conditioning.FOLD_BLOCK_S * fs))
    bins = conditioning.FOLD_BINS
    for mains in conditioning.MAINS_HZ:
        if fs < 8 * mains:
            continue
        rest = x - hum
        for lo in range(0, x.size, block):
            hi = x.size if x.size - lo < 2 * block else lo + block
            t = np.arange(hi - lo) / fs
            cycles = (t * mains % 1.0) * bins
            phase = np.floor(cycles).astype(np.int64)
            order = np.argsort(phase, kind="stable")
            seg = rest[lo:hi][order]
            edges = np.searchsorted(phase[order], np.arange(bins + 1))
            medians = np.array([np.median(seg[edges[k]:edges[k + 1]])
                                if edges[k + 1] > edges[k] else 0.0 for k in range(bins)])
            profile = np.interp(cycles - 0.5, np.arange(bins), medians, period=bins)
            hum[lo:hi] += profile - np.median(medians)
            if hi == x.size:
                break
    return hum


def _cpu(fn, repeat):
    return timed(fn, repeat=repeat, clock=time.process_time)


def stick_rows(repeat: int) -> int:
    """Print the rows; exit code 0, 1 if a helper's numbers differ from the plain path."""
    import bench_campaign

    with tempfile.TemporaryDirectory() as tmp:
        path = bench_campaign.write_recordings(Path(tmp), 1)[0]
        rec = groanlab.read(path)
    pad, disc = (s.values for s in list(rec)[:2])
    fs = float(next(iter(rec)).fs)
    rel, _ = stickslip.relative_motion(pad, disc, fs, kind="accel", baseline_s=0.5)
    sigma = float(np.std(rel)) * 0.05
    bounds = runs(np.abs(rel) <= 5 * sigma)
    pieces = np.column_stack([np.arange(0, rel.size - 512, 512),
                              np.arange(512, rel.size, 512)])
    print(f"{rel.size} samples at {fs:g} Hz, {len(bounds)} quiet runs", flush=True)
    same = True
    cases = [
        ("medians of the quiet runs", lambda: run_medians(rel, bounds),
         lambda: medians_by_run(rel, bounds)),
        ("medians of 512-sample pieces", lambda: run_medians(rel, pieces),
         lambda: medians_by_run(rel, pieces)),
        ("parabola flatness of the quiet runs",
         lambda: stickslip._flat_runs(rel, bounds, 5 * sigma),
         lambda: flat_by_run(rel, bounds, 5 * sigma)),
        ("folded hum (50 and 60 Hz)", lambda: conditioning.folded_hum(rel, fs),
         lambda: folded_by_bin(rel, fs)),
    ]
    for label, ours, plain in cases:
        ours_s, got = _cpu(ours, repeat)
        base_s, want = _cpu(plain, repeat)
        equal = bool(np.array_equal(got, want))
        same &= equal
        report(label, ours_s, base_s, baseline="run by run")
        print(f"  identical numbers: {equal}", flush=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        seconds, _ = _cpu(lambda: groanlab.analyze(rec), repeat)
    print(f"groanlab.analyze of the recording: {seconds:.3f} s CPU", flush=True)
    return 0 if same else 1
