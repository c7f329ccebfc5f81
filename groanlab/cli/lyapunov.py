"""``groanlab lyapunov PRESET``: Lyapunov spectrum (or the maximal exponent) of a trajectory.

::

    groanlab lyapunov PRESET [--set NAME=VALUE ...] [--friction LAW] [--duration S]
                      [--transient S] [--dt S] [--max-only] [--check-convergence] [--json]

JSON: ``{"exponents": [...], "jacobian_trace_mean": ..., "sum": ..., ...}`` (1/s, sorted,
largest first); the sum of a full spectrum equals the mean Jacobian trace.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

from groanlab.cli.common import add_model_args, emit, fmt, parse_sets

HELP = "Lyapunov spectrum (Benettin/QR) or maximal exponent of a model's trajectory"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``PRESET``, parameters, run lengths, step, ``--max-only``, convergence."""
    add_model_args(p)
    p.add_argument("--duration", type=float, default=2.0, metavar="S",
                   help="time over which the exponents are averaged (s, default 2)")
    p.add_argument("--transient", type=float, default=1.0, metavar="S",
                   help="time integrated first and discarded (s, default 1)")
    p.add_argument("--dt", type=float, metavar="S",
                   help="RK4 step (s; default from the stiffest linearisation)")
    p.add_argument("--max-only", action="store_true",
                   help="the maximal exponent alone (one tangent vector: cheaper)")
    p.add_argument("--check-convergence", action="store_true",
                   help="re-run with a longer transient, half the step and less smoothing; "
                        "report whether the chaos verdict held")


def human_summary(data: Mapping[str, Any]) -> str:
    """Exponents, their sum against the trace, and the verdict."""
    exps = ", ".join(fmt(x, digits=5) for x in data["exponents"])
    lines = [f"{data['model']}: Lyapunov exponents (1/s) {exps}",
             f"  sum {fmt(data['sum'], '1/s', 7)}, mean Jacobian trace "
             f"{fmt(data['jacobian_trace_mean'], '1/s', 7)}",
             f"  verdict {data['verdict']} (maximal exponent {fmt(data['maximal_exponent'])} "
             f"+- {fmt(data['uncertainty'])} 1/s)"]
    conv = data.get("convergence")
    if conv is not None:
        lines.append("  converged" if conv["converged"] else "  NOT converged")
        lines += [f"    {v['name']}: {v['verdict']} ({fmt(v['maximal_exponent'])} 1/s)"
                  for v in conv["variants"]]
    lines += [f"  note: {n}" for n in data["notes"]]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Compute the spectrum and print it."""
    from groanlab.dynamics.convergence import chaos_verdict, check_chaos
    from groanlab.dynamics.model_lyapunov import model_lyapunov
    from groanlab.dynamics.switch_lyapunov import switch_lyapunov
    from groanlab.errors import GroanlabError
    from groanlab.models import LAWS, preset

    model = preset(args.preset, friction=args.friction, **parse_sets(args.params))
    k = 1 if args.max_only else None
    switch = any(LAWS[c.law].kind == "switch" for c in model.contacts)
    if switch and (args.max_only or args.check_convergence):
        raise GroanlabError("--max-only and --check-convergence need a smooth friction law "
                            "(--friction tanh-exp or linear)")
    if switch:
        spectrum = switch_lyapunov(model, duration=args.duration, transient=args.transient,
                                   dt=args.dt)
    else:
        spectrum = model_lyapunov(model, duration=args.duration, transient=args.transient,
                                  dt=args.dt, n_exponents=k)
    data = {"model": model.name, "params": dict(model.params), **spectrum.to_dict(),
            **chaos_verdict(spectrum)}
    if args.check_convergence:
        data["convergence"] = check_chaos(model, duration=args.duration,
                                          transient=args.transient, dt=spectrum.dt,
                                          n_exponents=k, base=spectrum)
    emit(args, data, human_summary)
    return 0
