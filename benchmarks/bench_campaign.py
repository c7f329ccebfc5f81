"""Campaign throughput: recordings of 10 s at 25.6 kHz (pad and disc), analysis only.

Writes N recordings (MCAP, batched schema) from two test-bench templates — stick-slip of
the bench's own ``caliper-disc-2dof`` integrator (Coulomb, about 60 Hz) and band-limited
creep vibration without stick-slip, alternating — each with its own white noise at
35 dB SNR, so every file's bytes differ. Then runs ``run_campaign`` on them

1. on local processes (``--workers``, default the usable CPUs),
2. on a Dask ``LocalCluster`` on 127.0.0.1 started here (as many single-threaded worker
   processes), through ``--scheduler``'s code path,

and prints recordings per minute, the peak resident memory of a worker, the decoded
size of one recording and the Dask/local ratio.

Both sides are timed the same way: from the call of ``run_campaign`` to its return
(hashing, every analysis, the store), with warm workers — the imports a worker needs
(:func:`groanlab.campaign.record.warm_up`) are done before the clock starts, in this
process for the local processes (which are forked from it) and with ``Client.run`` on
the Dask workers, and their time is printed apart (``warm-up``). Same number of worker
processes, one thread each, one BLAS thread each, glibc's default ``malloc`` settings
(the Dask nanny's ``MALLOC_TRIM_THRESHOLD_`` is unset: it costs this analysis about
0.5 s of system time per recording, docs/campaign.md), one recording per task on both.

Run: ``python benchmarks/bench_campaign.py [--n 1000] [--workers 2] [--out DIR]``;
with ``--out``, recordings already in ``DIR/recordings`` (same names, same seeds: the
same bytes) are reused.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from groanlab._util.parallel import usable_cpus
from groanlab.campaign import find_recordings, run_campaign
from groanlab.campaign.record import warm_up
from groanlab.io import write
from groanlab.recording import Recording, Signal
from groanlab.testbench import generate, signals
from groanlab.testbench.matrix import DESIGNS, _scaled

FS, DURATION_S, SNR_DB = 25_600.0, 10.0, 35.0


def templates() -> list[tuple[np.ndarray, np.ndarray]]:
    """(pad, disc) accelerations (m/s^2): stick-slip of the bench rig, and creep vibration."""
    params, coefficients = _scaled(DESIGNS["rig-coulomb"], 60.0, 10.0)
    run = generate("caliper-disc-2dof", law="coulomb", coefficients=coefficients,
                   params=params, duration=DURATION_S, fs=FS, transient=0.3)
    n = run.pad_accel.size
    rng = np.random.default_rng(7)
    quiet = (signals.road_vibration(n, FS, (20.0, 300.0), 3.0, rng),
             signals.road_vibration(n, FS, (20.0, 300.0), 1.0, rng))
    return [(run.pad_accel, run.disc_accel), quiet]


def write_recordings(folder: Path, n: int) -> list[Path]:
    """``n`` MCAP recordings, templates alternating, each with its own noise (files
    already there are kept: the writer is atomic and the seeds fixed)."""
    paths = [folder / f"stop{i:04d}.mcap" for i in range(n)]
    missing = [i for i, path in enumerate(paths) if not path.is_file()]
    shapes = templates() if missing else []
    for i in missing:
        pad, disc = shapes[i % len(shapes)]
        rng = np.random.default_rng(1000 + i)
        sigs = []
        for name, role, x in (("Pad accel X", "pad_accel", pad), ("Disc accel X", "disc_accel",
                                                                  disc)):
            noise = np.std(x) * 10 ** (-SNR_DB / 20)
            sigs.append(Signal(name, x + rng.normal(0.0, noise, x.size), unit="m/s^2", fs=FS,
                               meta={"role": role}))
        write(Recording(sigs, {"synthetic": True}), paths[i], schema="batched")
    return paths


def campaign_row(label: str, folder: Path, out: Path, warm_up_s: float, **where) -> dict:
    shutil.rmtree(out, ignore_errors=True)
    found = find_recordings(str(folder), exclude=out)
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = run_campaign(found, out, progress=label, **where)
    wall = time.perf_counter() - start
    summary = result.to_dict()
    return {"label": label, "n": summary["n_analysed"], "wall_s": wall, "warm_up_s": warm_up_s,
            "recordings_per_minute": summary["n_analysed"] / wall * 60.0,
            "peak_worker_rss_mb": (summary["peak_worker_rss_bytes"] or 0) / 2 ** 20,
            "n_error": summary["n_error"], "n_groan": summary["n_groan"]}


def local_row(folder: Path, out: Path, workers: int) -> dict:
    start = time.perf_counter()
    warm_up()  # the workers are forked from this process
    return campaign_row("local processes", folder, out, time.perf_counter() - start,
                        workers=workers)


def dask_row(folder: Path, out: Path, workers: int) -> dict:
    import dask
    from distributed import Client, LocalCluster

    # the workers get glibc's malloc defaults, as the local processes have them (the nanny
    # would set MALLOC_TRIM_THRESHOLD_, which makes every array over 128 kB an mmap)
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}), \
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                         host="127.0.0.1", dashboard_address=None) as cluster, \
            Client(cluster) as client:
        start = time.perf_counter()
        client.run(warm_up)
        return campaign_row("dask LocalCluster", folder, out, time.perf_counter() - start,
                            scheduler=client)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000, help="recordings (default 1000)")
    parser.add_argument("--workers", type=int, default=usable_cpus())
    parser.add_argument("--out", type=Path, default=None, help="keep the files here")
    args = parser.parse_args()
    base = args.out or Path(tempfile.mkdtemp(prefix="bench_campaign_"))
    folder = base / "recordings"
    folder.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    paths = write_recordings(folder, args.n)
    made_s = time.perf_counter() - start
    decoded_mb = 2 * FS * DURATION_S * 8 / 2 ** 20
    rows = [local_row(folder, base / "store_local", args.workers),
            dask_row(folder, base / "store_dask", args.workers)]
    ratio = rows[1]["recordings_per_minute"] / rows[0]["recordings_per_minute"]
    print(f"{len(paths)} recordings of {DURATION_S:g} s at {FS:g} Hz, 2 channels "
          f"({decoded_mb:.1f} MB decoded each; {sum(p.stat().st_size for p in paths) / 2**20:.0f}"
          f" MB of MCAP, ready in {made_s:.0f} s), {args.workers} workers, load average "
          f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    print(f"{'run':<20} {'recordings/min':>15} {'wall (s)':>9} {'warm-up (s)':>12} "
          f"{'peak RSS/worker (MB)':>21} {'groan':>6} {'errors':>6}")
    for r in rows:
        print(f"{r['label']:<20} {r['recordings_per_minute']:>15.1f} {r['wall_s']:>9.1f} "
              f"{r['warm_up_s']:>12.1f} {r['peak_worker_rss_mb']:>21.0f} {r['n_groan']:>6} "
              f"{r['n_error']:>6}")
    print(f"dask / local throughput: {ratio:.2f}")
    print(json.dumps({"rows": rows, "dask_over_local": ratio, "decoded_mb": decoded_mb}))
    if args.out is None:
        shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    main()
