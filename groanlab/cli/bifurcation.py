"""``groanlab bifurcation PRESET --sweep NAME=A:B:N``: Poincaré sections over a parameter.

::

    groanlab bifurcation PRESET|MODEL.toml --sweep NAME=A:B:N [--transient S]
                         [--duration S] [--set NAME=VALUE ...] [--friction LAW]
                         [--section maxima|crossing] [--channel NAME] [--level X]
                         [--continuation | --restart] [--check-convergence]
                         [--scheduler tcp://HOST:PORT] [--workers N] [-o plot.png] [--json]

Defaults: the section is the local maxima of ``rel_vel`` and every value is integrated
until settled (successive windows of section points agree; at most 20 s).

JSON: ``{"param": "F_N", "points": [{"value": 980.0, "status": "periodic", "period": 2,
"aperiodic": false, "settling": false, "section": [...]}, ...]}`` with ``"period":
null`` and ``"aperiodic": true`` (settled, no period) or ``"settling": true`` (still
settling) where no period is found (docs/design.md "JSON shapes").
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

from groanlab.cli.common import (
    add_model_args,
    add_scale_out_args,
    emit,
    fmt,
    parse_range,
    parse_sets,
    save_figure,
)

HELP = "bifurcation diagram: Poincare sections and period n / aperiodic over one parameter"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Sweep, run lengths, section, mode, convergence, scale-out, plot."""
    add_model_args(p, toml=True)
    p.add_argument("--sweep", required=True, metavar="NAME=A:B:N",
                   help="swept parameter and its N values, e.g. F_N=300:2000:171")
    p.add_argument("--transient", type=float, default=None, metavar="S",
                   help="fixed time integrated before section points are kept (s; default: "
                        "settled, i.e. until successive windows of section points agree, "
                        "at least the decay time of the slowest linear mode, at most 20 s)")
    p.add_argument("--duration", type=float, default=1.0, metavar="S",
                   help="kept window, also the settle test's window (s, default 1)")
    p.add_argument("--section", choices=("maxima", "crossing"), default="maxima",
                   help="maxima: local maxima of --channel (default; channel rel_vel); "
                        "crossing: rel_vel rising through the sliding speed")
    p.add_argument("--channel", metavar="NAME",
                   help="channel reported at crossings (default pad_disp) or whose maxima "
                        "are the section")
    p.add_argument("--level", type=float, metavar="X",
                   help="maxima: keep only maxima above X (SI of the channel)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--continuation", dest="mode", action="store_const",
                      const="continuation", help="start each value from the previous end state")
    mode.add_argument("--restart", dest="mode", action="store_const", const="restart",
                      help="start every value at rest (default; runs in parallel)")
    p.add_argument("--check-convergence", action="store_true",
                   help="re-run each value with a longer transient, tighter tolerance and "
                        "less smoothing; report whether the period held")
    add_scale_out_args(p)
    p.add_argument("-o", "--output", metavar="FILE.png", help="plot of the diagram")


def human_summary(data: Mapping[str, Any]) -> str:
    """One line per value: period and section spread."""
    transient = data["settings"]["transient"]
    lines = [f"{data['model']}: bifurcation over {data['param']} ({data['mode']}, section "
             f"{data['settings']['section']['kind']}, channel {data['channel']}, transient "
             f"{transient if isinstance(transient, str) else fmt(transient, 's')})"]
    for p in data["points"]:
        period = p["status"] if p["period"] is None else f"period {p['period']}"
        conv = p.get("convergence")
        held = "" if conv is None else ("  converged" if conv["converged"] else
                                        "  NOT converged: " + ", ".join(
                                            f"{v['name']} -> {v['period'] or v['status']}"
                                            for v in conv["variants"]))
        few = (" - too few to test periods above "
               f"{p['max_period_checked']}: record longer") if (
            p["aperiodic"] and p["max_period_checked"] < data["settings"]["max_period"]) else ""
        lines.append(f"  {data['param']} = {fmt(p['value']):>10}  {period:<14} "
                     f"({p['n_section_points']} points after {fmt(p['transient'], 's')}"
                     f"{few}){held}")
        lines += [f"      note: {note}" for note in p.get("notes", ())]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the sweep, print it, plot it with ``-o``."""
    import numpy as np

    from groanlab.cli.simulate import build_model
    from groanlab.dynamics.bifurcation import bifurcation
    from groanlab.dynamics.runs import RunSettings
    from groanlab.dynamics.sections import Section
    from groanlab.errors import GroanlabError

    name, start, stop, n = parse_range(args.sweep)
    if args.level is not None and args.section != "maxima":
        raise GroanlabError("--level applies to --section maxima")
    model = build_model(args.preset, parse_sets(args.params), args.friction)
    channel = args.channel or ("rel_vel" if args.section == "maxima" else None)
    section = Section(args.section, channel=channel, level=args.level)
    settings = RunSettings(duration=args.duration, transient=args.transient, section=section)
    result = bifurcation(model, name, np.linspace(start, stop, n), settings=settings,
                         mode=args.mode or "restart", check_convergence=args.check_convergence,
                         scheduler=args.scheduler, workers=args.workers).to_dict()
    if args.output:
        from groanlab.models.presets import preset_spec
        from groanlab.viz.plots import bifurcation_diagram

        unit = model.sensors[result["channel"]].unit if result["channel"] else ""
        spec = None if args.preset.lower().endswith(".toml") else preset_spec(args.preset)
        param_unit = next((q.unit for q in spec.params if q.name == name), "") if spec else ""
        save_figure(bifurcation_diagram(result, unit=param_unit,
                                        section_label=f"{result['channel']} ({unit})"),
                    args.output)
        result["plot"] = args.output
    emit(args, result, human_summary)
    return 0
