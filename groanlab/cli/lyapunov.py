"""``groanlab lyapunov PRESET|MODEL.toml``: Lyapunov spectrum (or the maximal exponent).

::

    groanlab lyapunov PRESET|MODEL.toml [--set NAME=VALUE ...] [--friction LAW]
                      [--duration S] [--transient S] [--dt S] [--budget S] [--max-only]
                      [--check-convergence] [--json]

Defaults: the transient is settled (successive windows of rel_vel maxima agree) and the
spectrum runs until every exponent's standard error is <= 0.05 max(|lambda_1|, 0.1 1/s)
or the wall budget (60 s) is spent.

JSON: ``{"exponents": [...], "uncertainties": [...], "stopped_by": "converged" |
"budget" | "duration", "verdict": "chaotic" | "regular" | "undecided",
"jacobian_trace_mean": ..., "sum": ..., ...}`` (1/s, sorted, largest first); the sum of
a full spectrum equals the mean Jacobian trace.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from typing import Any

from groanlab.cli.common import add_model_args, emit, fmt, parse_sets

HELP = "Lyapunov spectrum (tangent equations + QR, run until converged) of a model"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``PRESET``, parameters, run lengths, step, ``--max-only``, convergence."""
    add_model_args(p, toml=True)
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="measured time (s; default: until every standard error is <= 0.05 "
                        "max(|lambda_1|, 0.1 1/s) or the budget is spent)")
    p.add_argument("--transient", type=float, default=None, metavar="S",
                   help="time integrated first and discarded (s; default: settled)")
    p.add_argument("--dt", type=float, metavar="S",
                   help="QR re-orthonormalisation interval (s; default from the "
                        "linearisation; the integration step is adaptive)")
    p.add_argument("--budget", type=float, default=60.0, metavar="S",
                   help="wall-time budget of a run until converged (s, default 60)")
    p.add_argument("--max-only", action="store_true",
                   help="the maximal exponent alone (one tangent vector: cheaper)")
    p.add_argument("--check-convergence", action="store_true",
                   help="re-run with a longer transient, a tighter tolerance and less "
                        "smoothing; "
                        "report whether the chaos verdict held")


def _exponent(value: float | None, error: float) -> str:
    """One exponent for human output; a collapsed direction (-inf, JSON null) named."""
    if value is None or value == -math.inf:
        return "-inf (collapsed)"
    return f"{fmt(value, digits=5)} +- {fmt(error, digits=2)}"


def human_summary(data: Mapping[str, Any]) -> str:
    """Exponents, their sum against the trace, and the verdict."""
    exps = ", ".join(_exponent(x, e) for x, e in zip(data["exponents"],
                                                      data["uncertainties"]))
    lines = [f"{data['model']}: Lyapunov exponents (1/s) {exps}",
             f"  stopped by {data['stopped_by']} after {fmt(data['duration'], 's')} measured "
             f"({fmt(data['compute_s'], 's')} of compute)",
             f"  sum {fmt(data['sum'], '1/s', 7)}, mean Jacobian trace "
             f"{fmt(data['jacobian_trace_mean'], '1/s', 7)}",
             f"  verdict {data['verdict']} (maximal exponent {fmt(data['maximal_exponent'])} "
             f"+- {fmt(data['uncertainty'])} 1/s, 2 sigma)"]
    conv = data.get("convergence")
    if conv is not None:
        lines.append("  converged" if conv["converged"] else "  NOT converged")
        lines += [f"    {v['name']}: {v['verdict']} ({fmt(v['maximal_exponent'])} 1/s)"
                  for v in conv["variants"]]
    lines += [f"  note: {n}" for n in data["notes"]]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Compute the spectrum and print it."""
    from groanlab.cli.simulate import build_model
    from groanlab.dynamics.convergence import chaos_verdict, check_chaos
    from groanlab.dynamics.model_lyapunov import model_lyapunov
    from groanlab.dynamics.switch_lyapunov import switch_lyapunov
    from groanlab.errors import GroanlabError
    from groanlab.models import LAWS

    model = build_model(args.preset, parse_sets(args.params), args.friction)
    k = 1 if args.max_only else None
    switch = any(LAWS[c.law].kind == "switch" for c in model.contacts)
    if switch and args.check_convergence:
        raise GroanlabError("--check-convergence needs a smooth friction law (--friction "
                            "tanh-exp or linear): a switch law has no smoothing to reduce")
    spectrum = (switch_lyapunov if switch else model_lyapunov)(
        model, duration=args.duration, transient=args.transient, dt=args.dt, n_exponents=k,
        budget=args.budget)
    data = {"model": model.name, "params": dict(model.params), **spectrum.to_dict(),
            **chaos_verdict(spectrum).to_dict()}
    if args.check_convergence:
        data["convergence"] = check_chaos(model, duration=args.duration,
                                          transient=args.transient, n_exponents=k,
                                          base=spectrum).to_dict()
    emit(args, data, human_summary)
    return 0
