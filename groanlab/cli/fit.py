"""``groanlab fit``: calibrate model parameters to a recording and write a spec that validates.

::

    groanlab fit SPEC.toml|RECORDING --model PRESET --fit k1=5000:20000 \\
                 --fit delta_mu=0.05:0.5 [--set ...] [-o fitted.toml] [--json]

``--fit NAME=LOW:HIGH[:START]`` names a model parameter or a combination
(``delta_mu = mu_s - mu_k`` at fixed ``mu_k``); the start is the model's value (from
``--set`` or the spec) unless given. Parameters the data cannot identify are flagged,
and the fitted model is validated against the recording (``validation`` in the JSON).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from groanlab.cli.common import emit, fmt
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
             f"{data['recording']}: {data['evaluations']} simulations, cost {fmt(data['cost'])}",
             f"{'parameter':<12} {'value':>12} {'± 1 sigma':>11} {'start':>12}  note"]
    for name, p in data["params"].items():
        unc = p["uncertainty"]
        note = [] if p["identifiable"] else ["NOT IDENTIFIABLE from these data"]
        if p["at_bound"]:
            note.append("at a bound")
        lines.append(f"{name:<12} {fmt(p['value']):>12} "
                     f"{'inf' if unc is None or not math.isfinite(unc) else fmt(unc, digits=2):>11}"
                     f" {fmt(p['start']):>12}  {'; '.join(note)}")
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
    """Fit and report; write the fitted spec with ``-o``."""
    from groanlab.errors import GroanlabError
    from groanlab.validate.calibrate import fit, parse_fit, write_fitted_spec
    from groanlab.validate.compare import validate_model

    params = parse_fit(args.fit)
    spec = load_target(args)
    if is_batch(spec):
        raise GroanlabError("fit works on one recording; name one file, not a glob or folder")
    result = fit(spec, params, global_points=args.global_points, scheduler=args.scheduler,
                 workers=args.workers, progress="fit")
    fitted_spec = result.pop("spec")
    check = validate_model(fitted_spec)
    result["validation"] = {"verdict": check.result["verdict"],
                            "failed": check.result["failed"]}
    if args.output:
        result["spec_written"] = str(write_fitted_spec(fitted_spec, args.output))
    emit(args, result, _human)
    return 0
