"""``groanlab study PRESET --sweep NAME=A:B:N``: stick-slip features against one parameter.

::

    groanlab study PRESET --sweep k1=5000:40000:8 [--duration S] [--transient S]
                   [--set NAME=VALUE ...] [--friction LAW] [--scheduler tcp://HOST:PORT]
                   [--workers N] [-o plot.png] [--json]

Columns: stick-slip frequency (Hz), stick fraction, mean stick duration (s), amplitude
(half peak-to-peak of pad_disp), groan frequency (pad-acceleration peak, Hz), as in
the student project's parameter studies.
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

HELP = "parameter study: stick-slip frequency, stick duration, amplitude against a parameter"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Sweep, run lengths, parameters, scale-out, plot."""
    add_model_args(p)
    p.add_argument("--sweep", required=True, metavar="NAME=A:B:N",
                   help="parameter and its N values, e.g. k1=5000:40000:8")
    p.add_argument("--duration", type=float, default=30.0, metavar="S",
                   help="simulated time per value (s, default 30)")
    p.add_argument("--transient", type=float, default=15.0, metavar="S",
                   help="time excluded from the features (s, default 15)")
    add_scale_out_args(p)
    p.add_argument("-o", "--output", metavar="FILE.png", help="plot of the study")


def human_summary(data: Mapping[str, Any]) -> str:
    """A table: one row per value."""
    lines = [f"{data['model']}: study over {data['param']} "
             f"({data['duration']} s per value, transient {data['transient']} s)",
             f"  {data['param']:>10}  {'f_ss (Hz)':>10}  {'stick':>7}  {'stick (s)':>10}  "
             f"{'amplitude':>10}  {'f_groan (Hz)':>13}"]
    for p in data["points"]:
        lines.append(f"  {fmt(p['value']):>10}  {fmt(p['stick_slip_frequency_hz']):>10}  "
                     f"{fmt(p['stick_fraction'], digits=3):>7}  {fmt(p['mean_stick_s']):>10}  "
                     f"{fmt(p['amplitude']):>10}  {fmt(p['groan_frequency_hz']):>10}"
                     + _row_note(p))
    return "\n".join(lines)


def _row_note(point: Mapping[str, Any]) -> str:
    """``(failed: why)`` for a run that failed, ``(no stick-slip)`` for one that slid."""
    if point.get("error"):
        return f"  (failed: {point['error']})"
    return "" if point["stick_slip"] else "  (no stick-slip)"


def run(args: argparse.Namespace) -> int:
    """Run the study, print the table, plot it with ``-o``."""
    import numpy as np

    from groanlab.dynamics.study import COLUMNS, parameter_study
    from groanlab.models import preset

    name, start, stop, n = parse_range(args.sweep)
    model = preset(args.preset, friction=args.friction, **parse_sets(args.params))
    result = parameter_study(model, name, np.linspace(start, stop, n), duration=args.duration,
                             transient=args.transient, scheduler=args.scheduler,
                             workers=args.workers)
    data = result.to_dict()
    if args.output:
        from groanlab.viz.plots import parameter_study as draw

        series = {c: result.column(c) for c in COLUMNS}
        units = {**COLUMNS, "amplitude": result.points[0].amplitude_unit or ""}
        save_figure(draw(result.values, series, param=name, units=units), args.output)
        data["plot"] = args.output
    emit(args, data, human_summary)
    return 0
