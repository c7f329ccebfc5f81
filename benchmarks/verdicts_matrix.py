"""Verdicts and fits over the test bench's matrix: the true model passes, perturbed ones fail.

For every continuous stick-slip case of :func:`groanlab.testbench.matrix.matrix` with an
SNR of 20 dB or more (recordings made by the test bench's own integrator and chain, not
groanlab's engine), ``groanlab.validate`` runs

- the true model (the case's topology, law, parameters and coefficients),
- the stiffness with the largest sensitivity of the stick-slip frequency scaled so that
  the engine's stick-slip frequency moves by 15 % or more (x0.6, else x0.4, x0.25),
- ``delta_mu`` x0.6 and x1.5 (``mu_s - mu_k`` or ``mu_H - mu_G``, ``mu_k``/``mu_G`` held),

and counts verdicts. With ``--fits N``, ``groanlab fit`` of that stiffness and
``delta_mu`` from starts 50 % away (x1.5 and x0.5, bounds x0.3..x3) on the first N
cases: recovered within 5 % (stiffness) / 10 % (delta_mu), and whether the 1-sigma
interval covers the truth.

Run: ``python benchmarks/verdicts_matrix.py OUT/ [--limit N] [--fits N] [--workers N]``
(the matrix is written into OUT/ first when it is not there).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path

from groanlab._util.parallel import parallel_map
from groanlab.engine import simulate
from groanlab.errors import GroanlabError
from groanlab.models.presets import preset
from groanlab.testbench.files import write_case
from groanlab.testbench.matrix import matrix
from groanlab.testbench.topologies import TOPOLOGIES
from groanlab.validate.calibrate import COMBINATIONS, fit, parse_fit
from groanlab.validate.compare import validate_model
from groanlab.validate.spec import spec_from_dict

MIN_SNR_DB = 20.0
FACTORS = (0.6, 0.4, 0.25)
MIN_SHIFT = 0.15


def _cases(out: Path, limit: int | None, workers: int | None) -> list[dict]:
    chosen = [c for c in matrix(16) if c.kind == "groan" and c.chain.snr_db >= MIN_SNR_DB]
    chosen = chosen[:limit] if limit else chosen
    todo = [c for c in chosen if not (out / f"{c.name}.truth.json").exists()]
    parallel_map(write_one, [(c, str(out)) for c in todo], workers=workers,
                 progress="matrix")
    return [{**json.loads((out / f"{c.name}.truth.json").read_text()),
             "case": c.name, "params": c.params, "target_hz": c.target_hz,
             "coefficients": c.coefficients,
             "topology": c.topology, "law": c.law, "snr_db": c.chain.snr_db,
             "chain_name": c.chain_name} for c in chosen]


def write_one(item: tuple) -> list[str]:
    """Write one case of the matrix (a picklable task)."""
    case, folder = item
    return [str(p) for p in write_case(case, folder)]


def _spec(out: Path, case: dict, params: dict):
    channels = {role: name for role, name in case["channels"].items()}
    return spec_from_dict({"recording": str(out / case["file"]), "channels": channels,
                           "model": {"preset": case["topology"], "friction": case["law"],
                                     "params": {**case["params"], **case["coefficients"],
                                                **params}}}, name=case["case"])


def _frequency(topology: str, law: str, params: dict, f_hint: float) -> float:
    """The engine's stick-slip frequency (events are located independently of fs);
    NaN when the run fails."""
    model = preset(topology, friction=law, **params)
    transient = 20.0 / f_hint
    try:
        run = simulate(model, duration=transient + 40.0 / f_hint, fs=20.0 * f_hint,
                       transient=transient)
    except GroanlabError:
        return math.nan
    return float(run.meta["simulation"]["features"]["stick_slip_frequency_hz"])


def stiffness_perturbation(case: dict) -> tuple[str, float, float]:
    """(stiffness, factor, relative frequency shift) of the most sensitive stiffness."""
    law_params = {**case["params"], **case["coefficients"]}
    hint = float(case.get("stick_slip_frequency_hz") or case["target_hz"])
    f_true = _frequency(case["topology"], case["law"], law_params, hint)
    kinds = TOPOLOGIES[case["topology"]][2]
    shifts = {}
    for name in (k for k, kind in kinds.items() if kind == "k"):
        f = _frequency(case["topology"], case["law"], {**law_params,
                                                       name: 0.8 * law_params[name]}, hint)
        shifts[name] = abs(f - f_true) / f_true if math.isfinite(f) else 0.0
    name = max(shifts, key=shifts.get)
    for factor in FACTORS:
        f = _frequency(case["topology"], case["law"], {**law_params,
                                                       name: factor * law_params[name]}, hint)
        if abs(f - f_true) / f_true >= MIN_SHIFT:
            return name, factor, abs(f - f_true) / f_true
    return name, FACTORS[-1], abs(f - f_true) / f_true


def delta_mu_params(case: dict, factor: float) -> dict:
    target, base = COMBINATIONS["delta_mu"][case["law"]]
    c = case["coefficients"]
    return {target: c[base] + factor * (c[target] - c[base])}


def verdicts_of(item: tuple[str, dict]) -> dict:
    out, case = Path(item[0]), item[1]
    warnings.simplefilter("ignore")
    name, factor, shift = stiffness_perturbation(case)
    runs = {"true": {}, f"{name}_x{factor:g}": {name: factor * case["params"][name]},
            "delta_mu_x0.6": delta_mu_params(case, 0.6),
            "delta_mu_x1.5": delta_mu_params(case, 1.5)}
    row = {"case": case["case"], "stiffness": name, "factor": factor, "shift": shift}
    for label, params in runs.items():
        try:
            result = validate_model(_spec(out, case, params)).result
            row[label] = {"verdict": result["verdict"], "failed": result["failed"],
                          "undecided": result["undecided"]}
        except Exception as exc:  # a bench row, not a crash: the message is the finding
            row[label] = {"verdict": "error", "error": str(exc)}
    return row


def fit_of(item: tuple[str, dict, str]) -> dict:
    out, case, name = Path(item[0]), item[1], item[2]
    warnings.simplefilter("ignore")
    truth = {name: case["params"][name]}
    target, base = COMBINATIONS["delta_mu"][case["law"]]
    truth["delta_mu"] = case["coefficients"][target] - case["coefficients"][base]
    start = {name: 1.5 * truth[name], **delta_mu_params(case, 0.5)}
    spec = _spec(out, case, start)
    items = [f"{n}={0.3 * v:.6g}:{3 * v:.6g}" for n, v in truth.items()]
    t = time.perf_counter()
    result = fit(spec, parse_fit(items), workers=1, progress=None).to_dict()
    row = {"case": case["case"], "seconds": time.perf_counter() - t,
           "evaluations": result["evaluations"], "cost": result["cost"],
           "warnings": result["warnings"]}
    for n, v in truth.items():
        p = result["params"][n]
        err = abs(p["value"] - v) / v
        row[n] = {"truth": v, "value": p["value"], "uncertainty": p["uncertainty"],
                  "identifiable": p["identifiable"], "relative_error": err,
                  "within": err <= (0.10 if n == "delta_mu" else 0.05),
                  "covered": p["identifiable"] and abs(p["value"] - v) <= p["uncertainty"]}
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--limit", type=int, default=None)
    parser.add_argument("--fits", type=int, default=0)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    cases = _cases(out, args.limit, args.workers)
    rows = parallel_map(verdicts_of, [(str(out), c) for c in cases], workers=args.workers,
                        progress="verdicts")
    labels = ["true", "stiffness", "delta_mu_x0.6", "delta_mu_x1.5"]
    counts = {k: {"pass": 0, "fail": 0, "undecided": 0, "error": 0} for k in labels}
    for row in rows:
        stiff = next(k for k in row if k.startswith(row["stiffness"] + "_x"))
        for label in labels:
            counts[label][row[stiff if label == "stiffness" else label]["verdict"]] += 1
        bad = row["true"].get("failed") or row["true"].get("undecided") or []
        print(f"{row['case']:<44} true {row['true']['verdict']:<9} "
              f"{stiff} {row[stiff]['verdict']:<9} (shift {row['shift']:.0%}) "
              f"dmu x0.6 {row['delta_mu_x0.6']['verdict']:<9} "
              f"x1.5 {row['delta_mu_x1.5']['verdict']:<9} {', '.join(bad)}")
    print(f"{len(rows)} stick-slip recordings with SNR >= {MIN_SNR_DB:g} dB:")
    for label in labels:
        print(f"  {label:<14} " + ", ".join(f"{v} {k}" for k, v in counts[label].items()))
    if args.fits:
        picked = [(str(out), c, r["stiffness"]) for c, r in zip(cases, rows, strict=True)
                  ][: args.fits]
        fits = parallel_map(fit_of, picked, workers=args.workers, progress="fits")
        within = covered = total = 0
        for row in fits:
            for n in (k for k in row if isinstance(row[k], dict)):
                p = row[n]
                total += 1
                within += p["within"] and p["identifiable"]
                covered += bool(p["covered"])
                note = "" if p["identifiable"] else ", not identifiable"
                print(f"{row['case']:<44} {n:<9} truth {p['truth']:.5g} fit "
                      f"{p['value']:.5g} +- {p['uncertainty']:.2g} "
                      f"({p['relative_error']:.1%}{note})")
            print(f"  {row['evaluations']} evaluations, {row['seconds']:.0f} s, cost "
                  f"{row['cost']:.3g}; {'; '.join(row['warnings']) or 'no warning'}")
        print(f"fits: {within}/{total} parameters recovered within 5 % / 10 %, "
              f"{covered}/{total} covered by their 1-sigma interval")
    print(f"wall time {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
