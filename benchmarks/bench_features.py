"""groanlab analyze over the test bench's matrix: the features against the bench's truths.

    python benchmarks/make_matrix.py OUT/            # the matrix (groanlab.testbench)
    python benchmarks/bench_features.py OUT/         # this benchmark
    python benchmarks/bench_features.py OUT/ --select groan --rows

For every recording of ``OUT/matrix.json``: ``groanlab.analyze`` with its defaults, the
channels named in the truth. Printed, for the criteria of docs/analysis.md "Measured on
the test bench":

- stick-slip recordings with a Coulomb or Stribeck law, SNR >= 20 dB and a mounting
  resonance >= 20 times the stick-slip frequency (the *eligible* ones): stick-fraction
  error (limit 0.03, 0.05 above 150 Hz), stick-slip frequency error (limit 1 %), groan
  frequency error in bins of the truth's periodogram (limit 1), against its peak and
  against the nearest of its lines within 1 dB of the peak (``groan_lines_hz``; two
  harmonics that close are equally the groan; a truth without the key: the peak);
- ``groan`` true on the stick-slip recordings, false on the others (limits 98 %);
- the Brier score of ``groan_confidence`` (limit 0.05).

``--rows`` also prints one line per recording. Exit code 0 whatever the figures (a
benchmark, not a test); 2 if the matrix cannot be read.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path

import groanlab
from groanlab._util.atomic import atomic_open
from groanlab._util.jsonable import to_jsonable
from groanlab.analysis import analyze

GROAN_LAWS = ("coulomb", "stribeck")
MIN_SNR_DB = 20.0
MIN_RESONANCE_RATIO = 20.0


def _limit(truth: dict) -> float:
    return 0.05 if truth["stick_slip_frequency_hz"] > 150 else 0.03


def eligible(truth: dict) -> bool:
    """A stick-slip recording the accuracy criteria apply to."""
    chain = truth.get("chain") or {}
    f_ss = truth.get("stick_slip_frequency_hz") or 0.0
    return bool(truth["groan"] and truth.get("law") in GROAN_LAWS
                and truth.get("snr_db", 0.0) >= MIN_SNR_DB
                and (chain.get("mount_fn_hz") or math.inf) >= MIN_RESONANCE_RATIO * f_ss)


def _with_roles(rec, channels: dict):
    """``rec`` with the truth's roles on its channels (an MCAP topic prefixes the name)."""
    by_name = {}
    for role, name in channels.items():
        match = [n for n in rec.names if n == name or n.endswith(":" + name)]
        if match:
            by_name[match[0]] = role
    signals = [s.derive(s.values, "role from the test-bench truth",
                        meta={**s.meta, "role": by_name[s.name]}) if s.name in by_name else s
               for s in rec]
    return groanlab.Recording(signals, rec.meta)


def one(folder: Path, case: dict) -> dict:
    """Analyse one recording and compare with its truth."""
    truth = json.loads((folder / case["truth"]).read_text(encoding="utf-8"))
    channels = truth.get("channels") or {}
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            rec = groanlab.read(folder / case["recording"])
            rec = _with_roles(rec, channels)
            got = analyze(rec).to_dict()
            error = None
        except groanlab.GroanlabError as exc:
            got, error = {}, str(exc)
    row = {"name": case["name"], "truth_groan": bool(truth["groan"]), "error": error,
           "eligible": eligible(truth), "seconds": time.perf_counter() - start,
           "groan": bool(got.get("groan", False)),
           "confidence": float(got.get("groan_confidence", 0.0)),
           "kind": truth.get("kind"), "law": truth.get("law"), "topology": truth.get("topology"),
           "snr_db": truth.get("snr_db"),
           "evidence": (got.get("settings") or {}).get("groan_evidence", {})}
    if truth["groan"] and got.get("groan"):
        row["stick_fraction_error"] = got["stick_fraction"] - truth["stick_fraction"]
        row["stick_fraction_limit"] = _limit(truth)
        f_ss = truth["stick_slip_frequency_hz"]
        row["frequency_error"] = got["stick_slip_frequency_hz"] / f_ss - 1.0
        f_true = truth.get("groan_frequency_hz")
        if f_true is not None and math.isfinite(got.get("groan_frequency_hz", math.nan)):
            bins = truth["spectrum_resolution_hz"]
            row["groan_frequency_bins"] = abs(got["groan_frequency_hz"] - f_true) / bins
            lines = truth.get("groan_lines_hz") or [f_true]
            row["groan_line_bins"] = min(abs(got["groan_frequency_hz"] - f) / bins
                                         for f in lines)
    return row


def _fraction_ok(r: dict) -> bool:
    return abs(r.get("stick_fraction_error", 1.0)) <= r.get("stick_fraction_limit", 0.0)


def _share(rows: list[dict], test) -> str:
    n = len(rows)
    k = sum(bool(test(r)) for r in rows)
    return f"{k}/{n} ({100 * k / n:.1f} %)" if n else "-"


def summary(rows: list[dict]) -> list[str]:
    """The figures of the "Done when" criteria, as markdown table rows."""
    groan = [r for r in rows if r["truth_groan"]]
    others = [r for r in rows if not r["truth_groan"]]
    ok = [r for r in rows if r["eligible"]]
    found = [r for r in ok if "stick_fraction_error" in r]
    brier = sum((r["confidence"] - r["truth_groan"]) ** 2 for r in rows) / max(1, len(rows))

    def worst(key):
        values = [abs(r[key]) for r in found if key in r]
        return f"{max(values):.4g}" if values else "-"

    return [
        "| criterion | measured | limit |",
        "|---|---|---|",
        f"| recordings (stick-slip / without) | {len(groan)} / {len(others)} | >= 50 / >= 100 |",
        f"| `groan` true on stick-slip recordings | {_share(groan, lambda r: r['groan'])} "
        "| >= 98 % |",
        f"| `groan` false on the others | {_share(others, lambda r: not r['groan'])} "
        "| >= 98 % |",
        f"| Brier score of `groan_confidence` | {brier:.4f} | <= 0.05 |",
        f"| eligible stick-slip recordings (law, SNR, resonance) | {len(ok)} | |",
        f"| ... stick fraction within the limit | {_share(ok, _fraction_ok)}"
        f" (worst {worst('stick_fraction_error')}) | 0.03 (0.05 above 150 Hz) |",
        f"| ... stick-slip frequency within 1 % | "
        f"{_share(ok, lambda r: abs(r.get('frequency_error', 1)) <= 0.01)}"
        f" (worst {worst('frequency_error')}) | 1 % |",
        f"| ... groan frequency within one bin | "
        f"{_share(ok, lambda r: r.get('groan_frequency_bins', 9) <= 1.0)}"
        f" (worst {worst('groan_frequency_bins')} bins) | 1 bin |",
        f"| ... groan frequency within one bin of a truth line within 1 dB of its peak | "
        f"{_share(ok, lambda r: r.get('groan_line_bins', 9) <= 1.0)}"
        f" (worst {worst('groan_line_bins')} bins) | 1 bin |",
    ]


def _row_line(r: dict) -> str:
    def f(key, spec):
        return format(r[key], spec) if key in r else "-"
    return (f"{r['name']:<48} truth {'G' if r['truth_groan'] else '-'} got "
            f"{'G' if r['groan'] else '-'} p {r['confidence']:.3f} "
            f"{'E' if r['eligible'] else ' '} dsf {f('stick_fraction_error', '+.4f')} "
            f"df {f('frequency_error', '+.4f')} bins {f('groan_frequency_bins', '.2f')}"
            + (f"  error: {r['error']}" if r["error"] else ""))


def _cases(folder: Path) -> list[dict]:
    """The cases of ``matrix.json``, else of the ``*.truth.json`` files (a matrix still
    being written)."""
    index = folder / "matrix.json"
    if index.is_file():
        return json.loads(index.read_text(encoding="utf-8"))["cases"]
    truths = sorted(folder.glob("*.truth.json"))
    if not truths:
        raise OSError("no matrix.json and no *.truth.json")
    return [{"name": p.name[:-len(".truth.json")], "truth": p.name,
             "recording": json.loads(p.read_text(encoding="utf-8"))["file"]} for p in truths]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("matrix", help="folder written by benchmarks/make_matrix.py")
    parser.add_argument("--select", default="", help="only cases whose name contains this")
    parser.add_argument("--rows", action="store_true", help="one line per recording")
    parser.add_argument("--json", default=None, help="also write the rows to this JSON file")
    args = parser.parse_args(argv)
    folder = Path(args.matrix)
    try:
        cases = [c for c in _cases(folder) if args.select in c["name"]]
    except (OSError, ValueError, KeyError) as exc:
        print(f"error: {folder}: not a test-bench matrix ({exc})", file=sys.stderr)
        return 2
    start = time.perf_counter()
    rows = [one(folder, c) for c in cases]
    if args.rows:
        print("\n".join(_row_line(r) for r in rows))
    print("\n".join(summary(rows)))
    if args.json:
        with atomic_open(args.json, "w", encoding="utf-8") as fh:
            json.dump(to_jsonable(rows), fh, indent=1)
    print(f"{len(rows)} recordings in {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
