"""Fit the weights of ``groan_confidence`` on one matrix, check them on others.

    python benchmarks/make_matrix.py M16/ --seed 16              # fitted on
    python benchmarks/make_matrix.py M1717/ --seed 1717          # checked on
    python benchmarks/bench_features.py M16/ --json M16.json
    python benchmarks/bench_features.py M1717/ --json M1717.json
    python benchmarks/fit_confidence.py M16.json M1717.json

Reads the rows ``bench_features.py --json`` writes (the verdict's evidence of every
recording and its truth), fits an L2-regularised logistic regression of the truth's
``groan``, each weight of its physical sign, on the terms of
:func:`groanlab.signal.evidence.terms` over the tuning rows the model decides
(pad/disc route, not excluded by :func:`~groanlab.signal.evidence.not_stick_slip`),
prints the weights (to paste into :data:`groanlab.signal.evidence.CALIBRATION`) and,
for every file, the Brier score and the share of recordings classified right at
``groan_confidence >= 0.5``. Exit code 0; 2 if a file cannot be read.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from groanlab.signal.evidence import Evidence, groan_probability, not_stick_slip, terms

#: L2 penalty on the weights (not the bias), in units of the log-likelihood.
PENALTY = 0.3


def _evidence(row: dict) -> Evidence | None:
    ev = row.get("evidence") or {}
    if "closure" not in ev:
        return None
    nan = float("nan")
    return Evidence(**{k: nan if ev.get(k) is None else ev[k]
                       for k in Evidence.__dataclass_fields__})


#: Physical sign of each term's weight: evidence for stick-slip (+1) or against (-1).
SIGNS = {"log_cycles": 1, "unidirectional": 1, "direction": 1, "closure": 1,
         "contrast": 1, "interval_cv": -1, "stick_margin": 1}


def _newton(X: np.ndarray, y: np.ndarray, free: np.ndarray, penalty: float) -> np.ndarray:
    """L2-regularised logistic regression on the columns ``free`` (the others stay 0)."""
    w = np.zeros(X.shape[1])
    Xf = X[:, free]
    ridge = penalty * np.eye(Xf.shape[1])
    ridge[0, 0] = 0.0   # column 0 is the bias, never penalised
    wf = np.zeros(Xf.shape[1])
    for _ in range(100):
        p = 1.0 / (1.0 + np.exp(-np.clip(Xf @ wf, -50, 50)))
        grad = Xf.T @ (p - y) + ridge @ wf
        hess = Xf.T @ (Xf * (p * (1 - p))[:, None]) + ridge + 1e-9 * np.eye(Xf.shape[1])
        step = np.linalg.solve(hess, grad)
        wf -= step
        if np.max(np.abs(step)) < 1e-9:
            break
    w[free] = wf
    return w


def fit(rows: list[dict], penalty: float = PENALTY) -> dict[str, float]:
    """Logistic-regression weights (``bias`` and one per term), each of its physical sign
    (:data:`SIGNS`): a term whose weight comes out of the wrong sign is held at 0 and the
    rest refitted."""
    names = list(SIGNS)
    X, y = [], []
    for row in rows:
        ev = _evidence(row)
        if ev is None or not_stick_slip(ev):
            continue
        t = terms(ev)
        X.append([1.0] + [t[k] for k in names])
        y.append(float(row["truth_groan"]))
    X, y = np.asarray(X), np.asarray(y)
    signs = np.array([1.0] + [SIGNS[k] for k in names])
    free = np.ones(X.shape[1], dtype=bool)
    while True:
        w = _newton(X, y, free, penalty)
        wrong = free & (w * signs < 0)
        wrong[0] = False
        if not wrong.any():
            break
        free &= ~wrong
    return {"bias": float(w[0]), **{k: float(v) for k, v in zip(names, w[1:], strict=True)}}


def score(rows: list[dict], weights: dict[str, float]) -> tuple[float, float, float, int]:
    """Brier score, share right on stick-slip rows, share right on the others, rows."""
    p, y = [], []
    for row in rows:
        ev = _evidence(row)
        if ev is not None:
            p.append(groan_probability(ev, weights))
        elif row.get("evidence"):   # another route: its own probability, as measured
            p.append(float(row["confidence"]))
        else:
            p.append(0.0)
        y.append(float(row["truth_groan"]))
    p, y = np.asarray(p), np.asarray(y)
    hit = (p >= 0.5) == (y > 0.5)
    return (float(np.mean((p - y) ** 2)), float(np.mean(hit[y > 0.5])),
            float(np.mean(hit[y < 0.5])), int(y.size))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tuning", help="bench_features.py --json output (fitted on)")
    parser.add_argument("held_out", nargs="*", help="more such files (checked only)")
    parser.add_argument("--penalty", type=float, default=PENALTY)
    args = parser.parse_args(argv)
    try:
        sets = {path: json.loads(open(path, encoding="utf-8").read())
                for path in [args.tuning, *args.held_out]}
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    weights = fit(sets[args.tuning], args.penalty)
    print("CALIBRATION = {")
    for k, v in weights.items():
        print(f'    "{k}": {v:.3f},')
    print("}")
    rounded = {k: round(v, 3) for k, v in weights.items()}
    for path, rows in sets.items():
        brier, hit_g, hit_q, n = score(rows, rounded)
        print(f"{path}: {n} rows, Brier {brier:.4f}, groan right on {100 * hit_g:.1f} % of "
              f"the stick-slip recordings, {100 * hit_q:.1f} % of the others")
    return 0


if __name__ == "__main__":
    sys.exit(main())
