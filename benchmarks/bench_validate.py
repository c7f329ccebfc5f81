"""Validation speed: a batch on the local pool vs one after the other, and the alignment.

1. ``validate_batch`` of 8 rig-like recordings (caliper-disc-2dof, 4 s at 4 kHz) on the
   local process pool against the same validations in a plain loop in this process.
2. ``metrics.best_lag`` (FFT cross-correlation with running sums) against the direct
   sliding-window normalised correlation it replaces (the same argmax), for a 3-cycle
   window searched over a 10 s signal at 10 kHz.

Run: ``python benchmarks/bench_validate.py``.
"""

from __future__ import annotations

import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
from _util import report, timed

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "validate"))
from validate_rig import rig_recording, spec_text

from groanlab.parallel import usable_cpus
from groanlab.validate.batch import validate_batch
from groanlab.validate.compare import validate_model
from groanlab.validate.metrics import best_lag
from groanlab.validate.spec import load_spec

N_RECORDINGS = 8


def bench_batch() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for i in range(N_RECORDINGS):
            rig_recording(folder / f"run{i}.csv", seed=100 + i)
        (folder / "spec.toml").write_text(spec_text("run*.csv"), encoding="utf-8")
        spec = load_spec(folder / "spec.toml")
        paths = spec.recording_paths()
        validate_model(spec, recording=paths[0])  # compile the kernels once

        def serial():
            return [validate_model(spec, recording=p).result["verdict"] for p in paths]

        def pooled():
            return [r["verdict"] for r in validate_batch(spec, progress=None)["recordings"]]

        base_s, verdicts = timed(serial, repeat=1)
        ours_s, same = timed(pooled, repeat=1)
        assert verdicts == same, (verdicts, same)
        report(f"validate {N_RECORDINGS} recordings ({usable_cpus()} CPUs)", ours_s, base_s,
               baseline="serial loop")


def direct_lag(ref: np.ndarray, sig: np.ndarray) -> int:
    n = ref.size
    windows = np.lib.stride_tricks.sliding_window_view(sig, n)
    win0 = windows - windows.mean(axis=1, keepdims=True)
    ref0 = ref - ref.mean()
    corr = (win0 @ ref0) / (np.linalg.norm(win0, axis=1) * np.linalg.norm(ref0))
    return int(np.argmax(corr))


def bench_alignment() -> None:
    fs = 10_000.0
    t = np.arange(int(10 * fs)) / fs
    rng = np.random.default_rng(0)
    sig = np.sign(np.sin(2 * np.pi * 20 * t)) + 0.1 * rng.normal(size=t.size)
    ref = sig[40_000:41_500] + 0.1 * rng.normal(size=1500)
    ours_s, lag = timed(lambda: best_lag(ref, sig, max_lag=sig.size), repeat=3)
    base_s, lag_direct = timed(lambda: direct_lag(ref, sig), repeat=1)
    assert lag == lag_direct, (lag, lag_direct)
    report("best lag, 1500-sample window over 100k samples", ours_s, base_s,
           baseline="sliding-window correlation")


if __name__ == "__main__":
    warnings.simplefilter("ignore")
    bench_alignment()
    bench_batch()
