"""``groanlab demo [--out DIR]``: the main job on the bundled example recordings."""

from __future__ import annotations

import argparse

from groanlab.cli.common import emit

HELP = "run the main job on the bundled example recordings: analysis, validation, .rrd, report"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``groanlab demo``."""
    p.add_argument("--out", metavar="DIR", default="groanlab-demo",
                   help="output folder for the .rrd files and reports (default: groanlab-demo)")


def run(args: argparse.Namespace) -> int:
    """Run the demo; exit 0 when every step succeeded and every validation passed."""
    from groanlab.app.demo import run_demo, where_it_went

    summary = run_demo(args.out, as_json=args.json)
    emit(args, summary, where_it_went)
    return summary["exit_code"]
