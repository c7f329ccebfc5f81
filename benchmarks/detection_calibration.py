"""Does the stick metrics' stated uncertainty cover their true error?

The true model of a test bench recording is exact, so each of its stick metrics'
values is the metric's true error. Over the true-model rows of
``verdicts_matrix.py --json`` runs this prints, per stick metric, the distribution of
``|value| / uncertainty`` (the share within 1 and 2 uncertainties, the median and the
largest), and the same with the detector's resolution replaced by an edge timing
uncertainty from noise over slope (``--edges``: re-validates the cases and reads each
edge's slope from the detector's relative acceleration).

    python benchmarks/detection_calibration.py rows16.json rows1717.json
    python benchmarks/detection_calibration.py --edges /work/wt/matrix16 --seed 16 \\
        --select 029_,049_,058_

An edge placed at an interpolated crossing of half the jump (``refine_edges``) moves
by ``n / slope`` for noise ``n`` on the crossing, plus half the noise on the jump's
height taken from its peak: ``sqrt(1 + 1/4) sigma / |slope|`` samples, with ``sigma``
the detector's noise and the slope per sample; an edge on a whole sample (a threshold
start) keeps ``1 / sqrt(12)``. A slip's two edges are independent, and the mean over
``n`` slips divides their noise by ``sqrt(n)``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np

from groanlab.validate.detection import DETECTED, cycles, side_uncertainty

#: Noise on the jump's height moves the half-way level by half of it.
LEVEL_SHARE = 0.5


def coverage(rows: list[dict]) -> dict[str, dict]:
    """Per stick metric: n, shares of ``|value| / u`` within 1 and 2, median, largest."""
    ratios: dict[str, list[float]] = {name: [] for name in DETECTED}
    for row in rows:
        metrics = (row.get("true") or {}).get("metrics") or {}
        for name in DETECTED:
            m = metrics.get(name)
            if not m or m.get("value") is None or not m.get("uncertainty"):
                continue
            if not (math.isfinite(m["value"]) and math.isfinite(m["uncertainty"])):
                continue
            ratios[name].append(abs(m["value"]) / m["uncertainty"])
    out = {}
    for name, r in ratios.items():
        a = np.asarray(r)
        out[name] = {"n": int(a.size),
                     "within_1u": float(np.mean(a <= 1)) if a.size else math.nan,
                     "within_2u": float(np.mean(a <= 2)) if a.size else math.nan,
                     "median": float(np.median(a)) if a.size else math.nan,
                     "max": float(np.max(a)) if a.size else math.nan}
    return out


def edge_sd_samples(stick) -> np.ndarray:
    """Timing standard deviation (samples) of each edge of ``stick`` after its first
    phase, from the detector's noise over the slope of ``|rel_acc|`` at the edge."""
    mag = np.abs(stick.rel_acc)
    out = []
    for t in np.asarray(stick.intervals)[1:].ravel():
        x = (t - stick.t0) * stick.fs
        i = int(np.floor(x))
        if i <= 0 or i + 1 >= mag.size:
            continue
        if x == i:
            out.append(math.sqrt(1 / 12))
            continue
        slope = abs(float(mag[i + 1] - mag[i]))
        out.append(math.hypot(1.0, LEVEL_SHARE) * stick.noise / slope if slope > 0
                   else math.inf)
    return np.asarray(out)


def noise_slip_uncertainty(stick) -> float:
    """Relative 1-sigma of the mean slip from the edges' noise over slope."""
    c = cycles(stick)
    if c is None or len(c) < 3:
        return math.inf
    sd = edge_sd_samples(stick)
    mean_slip = float(np.mean(c.slip_s)) * stick.fs
    return float(np.sqrt(np.sum(sd ** 2))) / len(c) / mean_slip


def edges(out: Path, seed: int, select: str) -> None:
    """Per case: mean_slip_error, its stated uncertainty and that from noise over slope."""
    sys.path.insert(0, str(Path(__file__).parent))
    import verdicts_matrix as vm

    from groanlab.validate.compare import validate_model

    warnings.simplefilter("ignore")
    print(f"{'case':42} {'value':>7} {'u':>6} {'u_res m/r':>13} {'u_noise m/r':>15} "
          f"{'|v|/u':>6} {'|v|/u_noise':>11}")
    ratios: list[tuple[float, float]] = []
    for case in vm._cases(out, None, 1, select, seed):
        try:
            v = validate_model(vm._spec(out, case, {}))
        except Exception as exc:  # a bench row, not a crash
            print(f"{case['case'][:42]:42} error: {exc}")
            continue
        row = v.result["metrics"].get("mean_slip_error")
        if not row or row["value"] is None or not math.isfinite(row["uncertainty"]):
            continue
        sides = [v.analyses[k].stick for k in ("measured", "simulated")]
        res = [side_uncertainty(cycles(s), "slip_s") for s in sides]
        noise = [noise_slip_uncertainty(s) for s in sides]
        ratio = row["model"] / row["measured"] if row["measured"] else math.nan
        u_seg = math.sqrt(max(row["uncertainty"] ** 2 - row["uncertainty_detection"] ** 2, 0))
        u_noise = math.hypot(u_seg, abs(ratio) * math.hypot(*noise))
        value = abs(row["value"])
        print(f"{case['case'][:42]:42} {row['value']:+7.3f} {row['uncertainty']:6.3f} "
              f"{res[0]:6.4f}/{res[1]:6.4f} {noise[0]:7.4f}/{noise[1]:7.4f} "
              f"{value / row['uncertainty']:6.2f} {value / u_noise:11.2f}")
        ratios.append((value / row["uncertainty"], value / u_noise))
    r = np.asarray(ratios).reshape(-1, 2)
    for k, label in enumerate(("stated u", "u with noise over slope")):
        print(f"{label}: {r.shape[0]} recordings, |v|/u <= 1 on {np.sum(r[:, k] <= 1)}, "
              f"<= 2 on {np.sum(r[:, k] <= 2)}, largest {np.max(r[:, k]):.2f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rows", nargs="*", type=Path, help="verdicts_matrix.py --json files")
    ap.add_argument("--edges", type=Path, help="matrix folder: noise-over-slope check")
    ap.add_argument("--seed", type=int, default=16)
    ap.add_argument("--select", default="")
    args = ap.parse_args(argv)
    if args.rows:
        rows = [r for path in args.rows for r in json.loads(path.read_text())["verdicts"]]
        print(f"{'metric':30} {'n':>4} {'<=1u':>6} {'<=2u':>6} {'median':>7} {'max':>6}")
        for name, c in coverage(rows).items():
            print(f"{name:30} {c['n']:4d} {c['within_1u']:6.2f} {c['within_2u']:6.2f} "
                  f"{c['median']:7.2f} {c['max']:6.2f}")
    if args.edges:
        edges(args.edges, args.seed, args.select)
    return 0


if __name__ == "__main__":
    sys.exit(main())
