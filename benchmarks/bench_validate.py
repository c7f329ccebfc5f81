"""Validation speed: a fit's cost evaluation, a batch on the pool, and the alignment.

0. One cost evaluation of ``groanlab fit`` (simulate the model's sensors, condition,
   analyse, score the chosen metrics) on a 6 s recording at 25.6 kHz through a
   measurement chain (caliper-disc-2dof), against a whole ``validate_model`` of the same
   recording (which reads, conditions and analyses the measured side too, and scores
   every segment, at the recording's rate); and where the evaluation's time goes. The
   fit works at the rate of :mod:`groanlab.validate.fitrate` (the recording decimated
   so that the spectral band and the stick-slip cycles keep their samples).

1. ``validate_batch`` of 8 rig-like recordings (caliper-disc-2dof, 4 s at 4 kHz) on the
   local process pool against the same validations in a plain loop in this process.
2. ``metrics.best_lag`` (FFT cross-correlation with running sums) against the direct
   sliding-window normalised correlation it replaces (the same argmax), for a 3-cycle
   window searched over a 10 s signal at 10 kHz.

Run: ``python benchmarks/bench_validate.py``.
"""

from __future__ import annotations

import cProfile
import os
import pstats
import sys
import tempfile
import time
import warnings
from pathlib import Path
from unittest import mock

import numpy as np
from _util import report, timed

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "validate"))
from test_chain import EXPORT_SPEC, export_recording
from validate_rig import STRUCTURE, rig_recording, spec_text

from groanlab._util.parallel import usable_cpus
from groanlab.validate import calibrate
from groanlab.validate.batch import validate_batch
from groanlab.validate.compare import analyse, metric_values, validate_model
from groanlab.validate.metrics import best_lag
from groanlab.validate.spec import load_spec

FS_EXPORT, DURATION_S = 25_600.0, 6.0  # the export of test_chain, 6 s long

N_RECORDINGS = 8


def _export(folder: Path) -> Path:
    export_recording(folder / "export.csv", seed=0, duration=DURATION_S)
    params = ", ".join(f"{k} = {v!r}" for k, v in STRUCTURE.items())
    (folder / "spec.toml").write_text(EXPORT_SPEC.format(params=params), encoding="utf-8")
    return folder / "spec.toml"


def bench_fit_cost() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        spec = load_spec(_export(Path(tmp)))
        fit_params = calibrate.parse_fit(["k1=5000:20000", "delta_mu=0.05:0.5"])
        problem, starts, _ = calibrate._problem(spec, fit_params, spec.recording_paths()[0])
        theta = np.array([starts["k1"], starts["delta_mu"]])
        calibrate.residuals(theta, problem)  # compile once
        ours_s, r = timed(lambda: calibrate.residuals(theta, problem), repeat=3)
        base_s, _ = timed(lambda: validate_model(spec), repeat=1)
        report(f"fit cost evaluation, {DURATION_S:g} s at {FS_EXPORT / 1000:g} kHz "
               f"(fit rate {problem.how.fs:g} Hz, cost {float(r @ r):.3g})", ours_s, base_s,
               baseline="validate_model")
        sim_s, sim_rec = timed(lambda: calibrate._simulated(theta, problem), repeat=3)
        ana_s, sim = timed(lambda: analyse(sim_rec, spec, lowpass_hz=problem.lowpass_hz),
                           repeat=3)
        met_s, _ = timed(lambda: metric_values(problem.measured, sim, band=problem.band,
                                               conditioning=problem.how.conditioning),
                         repeat=3)
        print(f"  of which: simulate + condition {sim_s:.3f} s, analyse {ana_s:.3f} s, "
              f"metrics {met_s:.3f} s")
        cpu_s = cpu_seconds(lambda: calibrate.residuals(theta, problem), repeat=3)
        print(f"  CPU time of one evaluation {cpu_s:.3f} s (this process; wall time counts "
              f"other load too: load average {os.getloadavg()[0]:.1f})")
        shares = time_shares(lambda: calibrate.residuals(theta, problem), STAGES)
        print("  shares of its CPU time (cProfile, cumulative): " + ", ".join(
            f"{label} {share:.0%}" for label, share in shares.items()))
        with mock.patch.object(calibrate, "decimation_factor", lambda *args: 1):
            full, _, _ = calibrate._problem(spec, fit_params, spec.recording_paths()[0])
        full_s, r_full = timed(lambda: calibrate.residuals(theta, full), repeat=2)
        report(f"  the same at the recording's rate, {full.how.fs:g} Hz "
               f"(cost {float(r_full @ r_full):.3g})", ours_s, full_s,
               baseline="full-rate evaluation")


#: Stages of a cost evaluation: label -> (module path ending, function name).
STAGES = {
    "transient (states only)": ("engine/simulate.py", "trajectory"),
    "window simulation": ("engine/simulate.py", "simulate"),
    "sensor view + hum subtraction": ("validate/conditioning.py", "condition"),
    "stick detector": ("signal/stickslip.py", "stick_phases"),
    "rest of the analysis": ("analysis/__init__.py", "_analyze"),
    "metric band-limiting (observe)": ("validate/observe.py", "observe"),
    "metrics": ("validate/compare.py", "metric_values"),
}


def time_shares(fn, stages: dict[str, tuple[str, str]]) -> dict[str, float]:
    """Share of ``fn``'s profiled time spent in each stage (cumulative time of the named
    function; "rest of the analysis" is the analysis less the stick detector)."""
    profile = cProfile.Profile()
    profile.runcall(fn)
    stats = pstats.Stats(profile).stats
    total = max(v[3] for v in stats.values())
    found = {label: sum(v[3] for (path, _, func), v in stats.items()
                        if path.endswith(end) and func == name)
             for label, (end, name) in stages.items()}
    found["rest of the analysis"] -= found["stick detector"]
    return {label: t / total for label, t in found.items()}


def cpu_seconds(fn, *, repeat: int) -> float:
    """Least CPU time (s) of this process over ``repeat`` calls of ``fn``."""
    best = float("inf")
    for _ in range(repeat):
        start = time.process_time()
        fn()
        best = min(best, time.process_time() - start)
    return best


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
            return [r.verdict for r in validate_batch(spec, progress=None).recordings]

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
    bench_fit_cost()
    if "--fit-cost" in sys.argv:
        sys.exit(0)
    bench_alignment()
    bench_batch()
