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
cases: recovered within 5 % (stiffness) / 10 % (delta_mu), whether the 1-sigma
interval covers the truth, and the fit's cost at the truth (below the fit's own cost:
the search missed the truth's valley). ``--keep-fits DIR`` writes each fit's row with
its slices as it ends; ``--rescore --keep-fits DIR`` scores kept rows again without
fitting (the fit's own rule, :func:`groanlab.validate.profile.uncertainties`).

Run: ``python benchmarks/verdicts_matrix.py OUT/ [--seed N] [--select A,B] [--true-only]
[--limit N] [--fits N] [--workers N] [--json ROWS] [--keep-fits DIR [--rescore
[--truth-cost]]]`` (the
matrix of ``--seed`` is written into OUT/ first when it is not there). Each row of the true
model lists the metrics that do not pass: value +- uncertainty (tolerance; measured ->
model).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from groanlab._util.atomic import atomic_open
from groanlab._util.parallel import parallel_map
from groanlab.engine import simulate
from groanlab.errors import GroanlabError
from groanlab.models.presets import preset
from groanlab.testbench.files import write_case
from groanlab.testbench.matrix import matrix
from groanlab.testbench.topologies import TOPOLOGIES
from groanlab.validate import calibrate
from groanlab.validate.calibrate import COMBINATIONS, beyond_tolerance, fit, parse_fit
from groanlab.validate.compare import validate_model
from groanlab.validate.profile import Slice, slice_jacobian, uncertainties
from groanlab.validate.spec import spec_from_dict

MIN_SNR_DB = 20.0
FACTORS = (0.6, 0.4, 0.25)
MIN_SHIFT = 0.15


def _cases(out: Path, limit: int | None, workers: int | None, select: str = "",
           seed: int = 16) -> list[dict]:
    parts = select.split(",")
    chosen = [c for c in matrix(seed) if c.kind == "groan" and c.chain.snr_db >= MIN_SNR_DB
              and any(part in c.name for part in parts)]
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
    # the truth names the channels as written; groanlab's MCAP reader prefixes the topic
    prefix = "/groanlab/batch:" if case["file"].endswith(".mcap") else ""
    channels = {role: prefix + name for role, name in case["channels"].items()}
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


def verdicts_of(item: tuple) -> dict:
    """Verdicts of the true and (unless ``item[2]``, true only) perturbed models."""
    out, case, true_only = Path(item[0]), item[1], item[2]
    warnings.simplefilter("ignore")
    runs: dict[str, dict] = {"true": {}}
    row = {"case": case["case"], "stiffness": None, "factor": None, "shift": None}
    if not true_only:
        name, factor, shift = stiffness_perturbation(case)
        runs.update({f"{name}_x{factor:g}": {name: factor * case["params"][name]},
                     "delta_mu_x0.6": delta_mu_params(case, 0.6),
                     "delta_mu_x1.5": delta_mu_params(case, 1.5)})
        row.update(stiffness=name, factor=factor, shift=shift)
    for label, params in runs.items():
        try:
            result = validate_model(_spec(out, case, params)).result
        except Exception as exc:  # a bench row, not a crash: the message is the finding
            row[label] = {"verdict": "error", "error": str(exc)}
            continue
        row[label] = {"verdict": result["verdict"], "failed": result["failed"],
                      "undecided": result["undecided"],
                      "not_applicable": result.get("not_applicable", {}),
                      "metrics": {n: {k: m.get(k) for k in DETAIL}
                                  for n, m in result["metrics"].items()}}
    return row


#: What a row keeps of each metric (for classifying the failures).
DETAIL = ("status", "value", "uncertainty", "tolerance", "measured", "model")


def fit_of(item: tuple) -> dict:
    """Fit one case (a picklable task); the row is also written to ``item[3]``/
    ``<case>.fit.json`` when a folder is given, so an interrupted run keeps its fits."""
    out, case, name, keep = Path(item[0]), item[1], item[2], item[3]
    warnings.simplefilter("ignore")
    row = _fit_row(out, case, name)
    if keep:
        with atomic_open(Path(keep) / f"{case['case']}.fit.json", "w") as fh:
            json.dump(row, fh, indent=1)
    return row


def _fit_row(out: Path, case: dict, name: str) -> dict:
    truth = {name: case["params"][name]}
    target, base = COMBINATIONS["delta_mu"][case["law"]]
    truth["delta_mu"] = case["coefficients"][target] - case["coefficients"][base]
    start = {name: 1.5 * truth[name], **delta_mu_params(case, 0.5)}
    spec = _spec(out, case, start)
    items = [f"{n}={0.3 * v:.6g}:{3 * v:.6g}" for n, v in truth.items()]
    t, cpu = time.perf_counter(), time.process_time()
    try:
        found = fit(spec, parse_fit(items), workers=1, progress=None)
    except GroanlabError as exc:  # e.g. no stick-slip detected: a row, not a crash
        return {"case": case["case"], "seconds": time.perf_counter() - t,
                "cpu_seconds": time.process_time() - cpu, "evaluations": 0,
                "cost": math.nan, "warnings": [f"error: {exc}"]}
    result = found.to_dict()
    flagged = set(result["identifiability"]["non_identifiable"])
    missing = any(w.startswith("at the optimum the model does not produce")
                  for w in result["warnings"])
    row = {"case": case["case"], "seconds": time.perf_counter() - t,
           "cpu_seconds": time.process_time() - cpu,
           "evaluations": result["evaluations"], "cost": result["cost"],
           "warnings": result["warnings"], "metrics": result["metrics"]["names"],
           "residuals": result["metrics"]["residuals"],
           "profiles": result["uncertainty_along"] == "profiles",
           "slices": {n: {"values": p.profile.values.tolist(), "cost": p.profile.cost.tolist(),
                          "segment_residuals": p.profile.segment_residuals.tolist(),
                          "residuals": p.profile.residuals.tolist(),
                          "seen": not missing and n not in flagged}
                      for n, p in found.params.items()}}
    for n, v in truth.items():
        row[n] = {"truth": v, "value": result["params"][n]["value"]}
    row["cost_at_truth"] = cost_at(spec, parse_fit(items), out / case["file"],
                                   list(truth.values()))
    return scored(row)


def cost_at(spec, params: list, recording: Path, values: list[float]) -> float:
    """The fit's cost at ``values`` (the truth): below the fit's own cost when the search
    missed the valley, above it when the metrics do not point at the truth."""
    problem, _, _ = calibrate._problem(spec, params, recording)
    r = calibrate.residuals(np.array(values, dtype=float), problem)
    return float(r @ r)


def scored(row: dict) -> dict:
    """``row`` with each parameter's uncertainty, identifiable, relative error, within
    and covered, from its kept slices by :func:`~groanlab.validate.profile.
    uncertainties`, the fit's own rule (a kept row is rescored the same way)."""
    kept = row.get("slices", {})
    reproduced = not beyond_tolerance(row.get("metrics", []), _optimum_residuals(row))
    slices = [Slice(n, np.array(s["values"]), np.array(s["cost"]),
                    np.array(s["segment_residuals"], dtype=float), np.array(s["residuals"]))
              for n, s in kept.items()]
    jac = slice_jacobian(slices, np.array([row[n]["value"] for n in kept]),
                         [one.residuals for one in slices]) \
        if slices and not row.get("profiles") else None
    found = uncertainties(slices, [s["seen"] and reproduced for s in kept.values()], jac)
    for n, (sigma, identifiable) in zip(kept, found, strict=True):
        p = row[n]
        err = abs(p["value"] - p["truth"]) / p["truth"]
        p.update(uncertainty=sigma, identifiable=identifiable, relative_error=err,
                 within=err <= (0.10 if n == "delta_mu" else 0.05),
                 covered=identifiable and abs(p["value"] - p["truth"]) <= sigma)
    return row


def _optimum_residuals(row: dict) -> list[float]:
    """The whole-window residuals at the fit's optimum: kept with the row, or (rows kept
    without them) those of the first slice's point at the fitted value."""
    if "residuals" in row:
        return row["residuals"]
    if not row.get("slices"):
        return []
    name, one = next(iter(row["slices"].items()))
    at = int(np.argmin(np.abs(np.array(one["values"]) - row[name]["value"])))
    return one["residuals"][at]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--limit", type=int, default=None)
    parser.add_argument("--fits", type=int, default=0)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--select", default="",
                        help="only cases whose name contains this (or one of A,B,...)")
    parser.add_argument("--seed", type=int, default=16, help="seed of the matrix (16)")
    parser.add_argument("--true-only", action="store_true",
                        help="verdicts of the true model only (no perturbation)")
    parser.add_argument("--skip-verdicts", action="store_true",
                        help="fits only (the stiffness is the most sensitive one)")
    parser.add_argument("--json", default=None, help="write the rows to this file")
    parser.add_argument("--keep-fits", default=None,
                        help="folder: each fit's row as <case>.fit.json once it ends")
    parser.add_argument("--rescore", action="store_true",
                        help="no fits: score the rows kept in --keep-fits DIR (of the "
                        "cases chosen) from their slices")
    parser.add_argument("--truth-cost", action="store_true",
                        help="with --rescore: evaluate the cost at the truth (and at the "
                        "fit's point) for kept rows without it")
    args = parser.parse_args(argv)
    out = Path(args.out)
    if args.rescore:
        warnings.simplefilter("ignore")
        return _rescore(out, Path(args.keep_fits), args.select, args.seed, args.truth_cost)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    cases = _cases(out, args.limit, args.workers, args.select, args.seed)
    if args.skip_verdicts:
        rows = parallel_map(stiffness_row, cases, workers=args.workers, progress="stiffness")
    else:
        rows = _verdicts(out, cases, args.workers, args.true_only)
    fits = _fits(out, cases, rows, args.fits, args.workers, args.keep_fits) \
        if args.fits else []
    if args.json:
        Path(args.json).write_text(json.dumps({"verdicts": rows, "fits": fits}, indent=1))
    print(f"wall time {time.perf_counter() - start:.0f} s")
    return 0


def _rescore(out: Path, folder: Path, select: str, seed: int, truth_cost: bool) -> int:
    parts = select.split(",")
    rows = [scored(json.loads(p.read_text())) for p in sorted(folder.glob("*.fit.json"))
            if any(part in p.name for part in parts)]
    cases = {c["case"]: c for c in _cases(out, None, 1, select, seed)} if truth_cost else {}
    for row in rows:  # rows kept without it: the cost at the truth, evaluated now
        if "slices" in row and "cost_at_truth" not in row and row["case"] in cases:
            case, names = cases[row["case"]], list(row["slices"])
            start = {names[0]: 1.5 * row[names[0]]["truth"], **delta_mu_params(case, 0.5)}
            items = [f"{n}={0.3 * row[n]['truth']:.6g}:{3 * row[n]['truth']:.6g}"
                     for n in names]
            spec, params = _spec(out, case, start), parse_fit(items)
            row["cost_at_truth"] = cost_at(spec, params, out / case["file"],
                                           [row[n]["truth"] for n in names])
            # the fit's own point with the same code, so that the two compare
            row["cost"] = cost_at(spec, params, out / case["file"],
                                  [row[n]["value"] for n in names])
    _summary(rows)
    return 0


def stiffness_row(case: dict) -> dict:
    """The row of a case without verdicts: its most sensitive stiffness (a picklable task)."""
    warnings.simplefilter("ignore")
    name, factor, shift = stiffness_perturbation(case)
    return {"case": case["case"], "stiffness": name, "factor": factor, "shift": shift}


def _verdicts(out: Path, cases: list[dict], workers: int | None,
              true_only: bool = False) -> list[dict]:
    rows = parallel_map(verdicts_of, [(str(out), c, true_only) for c in cases],
                        workers=workers, progress="verdicts")
    labels = ["true"] if true_only else ["true", "stiffness", "delta_mu_x0.6",
                                         "delta_mu_x1.5"]
    counts = {k: {"pass": 0, "fail": 0, "undecided": 0, "error": 0} for k in labels}
    for row in rows:
        stiff = next((k for k in row if row["stiffness"] and
                      k.startswith(row["stiffness"] + "_x")), None)
        for label in labels:
            counts[label][row[stiff if label == "stiffness" else label]["verdict"]] += 1
        others = "" if true_only else (
            f"{stiff} {row[stiff]['verdict']:<9} (shift {row['shift']:.0%}) "
            f"dmu x0.6 {row['delta_mu_x0.6']['verdict']:<9} "
            f"x1.5 {row['delta_mu_x1.5']['verdict']:<9} ")
        print(f"{row['case']:<44} true {row['true']['verdict']:<9} {others}"
              f"{_missed(row['true'])}")
    print(f"{len(rows)} stick-slip recordings with SNR >= {MIN_SNR_DB:g} dB:")
    for label in labels:
        print(f"  {label:<14} " + ", ".join(f"{v} {k}" for k, v in counts[label].items()))
    print("  true model, metrics not passing (recordings): " + _metric_counts(rows))
    skipped: dict[str, int] = {}
    for row in rows:
        for name in row["true"].get("not_applicable") or {}:
            skipped[name] = skipped.get(name, 0) + 1
    print("  not applicable (recordings): " + (
        "; ".join(f"{n} {k}" for n, k in skipped.items()) or "none"))
    return rows


def _metric_counts(rows: list[dict]) -> str:
    """``name fail n / undecided n`` over the true model's runs (most frequent first)."""
    counts: dict[str, dict[str, int]] = {}
    for row in rows:
        for name, m in (row["true"].get("metrics") or {}).items():
            if m["status"] != "pass":
                counts.setdefault(name, {"fail": 0, "undecided": 0})[m["status"]] += 1
    ranked = sorted(counts.items(), key=lambda kv: -sum(kv[1].values()))
    return "; ".join(f"{n} fail {c['fail']} / undecided {c['undecided']}"
                     for n, c in ranked) or "none"


def _missed(run: dict) -> str:
    """The true model's failed and undecided metrics: value +- uncertainty (tolerance),
    measured -> model; or the error."""
    if run["verdict"] == "error":
        return run["error"]
    parts = []
    for name, m in run["metrics"].items():
        if m["status"] != "pass":
            parts.append(f"{name} {m['status']} {_g(m['value'])}+-{_g(m['uncertainty'])} "
                         f"(tol {_g(m['tolerance'])}; {_g(m['measured'])}->{_g(m['model'])})")
    return "; ".join(parts)


def _g(x: float | None) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3g}"


def _fits(out: Path, cases: list[dict], rows: list[dict], n: int,
          workers: int | None, keep: str | None = None) -> list[dict]:
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
    picked = [(str(out), c, r["stiffness"], keep)
              for c, r in zip(cases, rows, strict=True)][:n]
    fits = parallel_map(fit_of, picked, workers=workers, progress="fits")
    _summary(fits)
    return fits


def _summary(fits: list[dict]) -> None:
    """Each fit's parameters, then recovery and coverage over the identifiable ones."""
    reported = within = covered = total = 0
    for row in fits:
        for name in (k for k in row if isinstance(row[k], dict) and "truth" in row[k]):
            p = row[name]
            total += 1
            reported += bool(p["identifiable"])
            within += bool(p["within"] and p["identifiable"])
            covered += bool(p["covered"])
            note = "" if p["identifiable"] else ", not identifiable"
            print(f"{row['case']:<44} {name:<9} truth {p['truth']:.5g} fit "
                  f"{p['value']:.5g} +- {p['uncertainty']:.2g} "
                  f"({p['relative_error']:.1%}{note})")
        print(f"  {row['evaluations']} evaluations, {row['seconds']:.0f} s "
              f"({row.get('cpu_seconds', math.nan):.0f} s CPU), cost "
              f"{row['cost']:.3g} (at the truth {row.get('cost_at_truth', math.nan):.3g}); "
              f"{'; '.join(row['warnings']) or 'no warning'}")
    print(f"fits: {reported}/{total} parameters reported identifiable; of those "
          f"{within} recovered within 5 % (stiffness) / 10 % (delta_mu), {covered} "
          "covered by their 1-sigma interval")
    costs = [(r["cost"], r["cost_at_truth"]) for r in fits if "cost_at_truth" in r]
    print(f"  the truth's cost is below the fit's on {sum(t < c for c, t in costs)} of "
          f"{len(costs)} fits (the search missed its valley there)")
    cpu = [r["cpu_seconds"] for r in fits if r.get("evaluations")]
    if cpu:
        print(f"  CPU per fit: median {np.median(cpu):.0f} s, {min(cpu):.0f}-{max(cpu):.0f} s "
              f"over {len(cpu)} fits")

if __name__ == "__main__":
    sys.exit(main())
