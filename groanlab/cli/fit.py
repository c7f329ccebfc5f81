"""``groanlab fit``: calibrate model parameters to a recording and write a spec that validates.

::

    groanlab fit SPEC.toml|RECORDING --model PRESET --fit k1=5000:20000 \\
                 --fit delta_mu=0.05:0.5 [--set ...] [-o fitted.toml] [--json]

``--fit NAME=LOW:HIGH[:START]`` names a model parameter or a combination
(``delta_mu = mu_s - mu_k`` at fixed ``mu_k``); the start is the model's value (from
``--set`` or the spec) unless given. The cost is the sum of squared (metric /
tolerance) over exactly the chosen metrics (``--metrics`` or the spec's). Parameters
the data cannot identify are reported, not fitted; a rough cost surface, an optimum
that is not unique and bounds that are hit are warned about on stderr; the fitted model
is validated against the recording (``validation`` in the JSON).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from groanlab.cli.common import emit, fmt, safe_text
from groanlab.cli.validate import add_model_args, is_batch, load_target

HELP = "fit model parameters to a recording within bounds; write a spec that validates"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``groanlab fit``."""
    add_model_args(p)
    p.add_argument("--fit", dest="fit", nargs="+", action="extend", default=[],
                   metavar="NAME=LOW:HIGH", required=True,
                   help="parameter to fit and its bounds, e.g. k1=5000:20000 delta_mu=0.05:0.5")
    p.add_argument("--global-points", type=int, metavar="N",
                   help="size of the coarse global search (default 8 per parameter; 0: off)")
    p.add_argument("-o", "--output", metavar="FILE",
                   help="write the spec with the fitted parameters (TOML)")


def _human(data: dict[str, Any]) -> str:
    lines = [f"fit of {data['model']['name']} ({data['model']['friction']}) to "
             f"{data['recording']}: {data['evaluations']} simulations, cost "
             f"{fmt(data['cost_at_start'])} at the start, {fmt(data['cost'])} at the end "
             f"(sum of (metric / tolerance)^2 over {len(data['metrics']['names'])} metrics)",
             f"{'parameter':<12} {'value':>12} {'± 1 sigma':>11} {'start':>12}  note"]
    for name, p in data["params"].items():
        unc = p["uncertainty"]
        note = [] if p["identifiable"] else ["NOT IDENTIFIABLE: reported, not fitted"]
        if p["at_bound"]:
            note.append("at a bound")
        shown = ("-" if not p["identifiable"] else "inf" if unc is None or not math.isfinite(unc)
                 else fmt(unc, digits=2))
        lines.append(f"{name:<12} {fmt(p['value']):>12} {shown:>11} {fmt(p['start']):>12}  "
                     f"{'; '.join(note)}")
    if data["identifiability"]["non_identifiable"]:
        lines.append("only combinations of the flagged parameters are determined: fit one "
                     "combination (e.g. delta_mu = mu_s - mu_k) and fix the rest")
    check = data["validation"]
    lines.append(f"the fitted model validates: {check['verdict'].upper()}"
                 + (f" (failed: {', '.join(check['failed'])})" if check["failed"] else ""))
    if data.get("spec_written"):
        lines.append(f"wrote {data['spec_written']}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Fit and report; write the fitted spec with ``-o``; warnings go to stderr."""
    from groanlab.errors import GroanlabError
    from groanlab.validate.calibrate import fit, parse_fit, write_fitted_spec
    from groanlab.validate.compare import validate_model

    params = parse_fit(args.fit)
    spec = load_target(args)
    if is_batch(spec):
        raise GroanlabError("fit works on one recording; name one file, not a glob or folder")
    outcome = fit(spec, params, global_points=args.global_points, scheduler=args.scheduler,
                  workers=args.workers, progress="fit")
    result = outcome.to_dict()
    check = validate_model(outcome.spec)
    result["validation"] = {"verdict": check.result["verdict"],
                            "failed": check.result["failed"],
                            "undecided": check.result["undecided"]}
    if args.output:
        result["spec_written"] = str(write_fitted_spec(outcome.spec, args.output))
    for line in outcome.warnings:
        print(f"warning: {safe_text(line)}", file=sys.stderr)
    emit(args, result, _human)
    return 0
