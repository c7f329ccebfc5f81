"""``groanlab campaign``: a test campaign into a results store, a query, an overview.

::

    groanlab campaign FOLDER|GLOB [--list FILE] [--spec SPEC | --model PRESET]
                      [--pattern "p{pressure}_T{temperature}_run{n}"] [--conditions SIDE.csv]
                      -o OUT/ [--report] [--rrd] [--scheduler tcp://HOST:PORT] [--workers N]
                      [--json] [--force]
    groanlab campaign OUT/ --query "SELECT ... FROM recordings ..."

Exit 0 when every recording was analysed (and every validation passed), 1 when a
validation failed or was undecided, 2 when a recording could not be analysed or the
input is bad (the store and overview are written all the same).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from groanlab.cli.common import emit, fmt, parse_sets, safe_text
from groanlab.errors import GroanlabError

HELP = "analyse a test campaign into a results store (Parquet), query it, overview report"

#: At most this many analysed names are listed in the human summary.
LISTED = 20


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Targets, conditions, model, outputs, query and scale-out options."""
    p.add_argument("target", metavar="FOLDER|GLOB|OUT", nargs="?",
                   help="recordings: a folder (searched recursively), a glob or a file; "
                        "with --query the store folder")
    p.add_argument("--list", dest="list_file", metavar="FILE",
                   help="a text file naming recordings, one per line")
    p.add_argument("-o", "--out", metavar="OUT/", help="store folder (resumed when it exists)")
    p.add_argument("--pattern", metavar="PATTERN",
                   help='conditions from file names, e.g. "p{pressure}_T{temperature}_run{n}" '
                        "(with a / it matches the path below the folder)")
    p.add_argument("--conditions", metavar="SIDE.csv",
                   help="side table of conditions: a path (or file) column, one column each")
    p.add_argument("--spec", metavar="SPEC.toml", help="validate each recording with this spec")
    p.add_argument("--model", metavar="PRESET|MODEL.toml",
                   help="validate each recording against this model")
    p.add_argument("--set", dest="params", nargs="+", action="extend", default=[],
                   metavar="NAME=VALUE", help="model parameters (with --model or --spec)")
    p.add_argument("--highpass", metavar="HZ", type=float, default=None,
                   help="high-pass cutoff of the analysis (Hz, default 2)")
    p.add_argument("--report", action="store_true",
                   help="also write each recording's HTML report (linked from the overview)")
    p.add_argument("--rrd", action="store_true",
                   help="also write each recording's Rerun .rrd (linked from the overview)")
    p.add_argument("--query", metavar="SQL",
                   help="run SQL (DuckDB) over the store: views recordings, episodes")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on this Dask distributed scheduler (default: local processes)")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes")


def _spec(args: argparse.Namespace):
    if not (args.spec or args.model):
        if args.params:
            raise GroanlabError("--set needs --model or --spec")
        return None
    from groanlab.validate.spec import (
        command_line_overrides,
        load_spec,
        spec_from_dict,
        with_overrides,
    )

    overrides = command_line_overrides(model=args.model, friction=None,
                                       params=parse_sets(args.params))
    if args.spec:
        return with_overrides(load_spec(args.spec), overrides)
    return spec_from_dict({"recording": "campaign", **overrides}, name="command line")


def _human_query(data: dict[str, Any]) -> str:
    cols = data["columns"]
    cells = [[safe_text(fmt(row[c]) if not isinstance(row[c], str) else row[c])
              for c in cols] for row in data["rows"]]
    widths = [max([len(c), *(len(r[i]) for r in cells)]) for i, c in enumerate(cols)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths, strict=True))]
    lines += ["  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)) for r in cells]
    lines.append(f"({len(cells)} rows)")
    return "\n".join(lines)


def _human(data: dict[str, Any]) -> str:
    lines = [f"campaign {safe_text(data['out'])}: {data['n_recordings']} recordings, "
             f"{data['n_analysed']} analysed, {data['n_unchanged']} unchanged, "
             f"{data['n_removed']} removed, {data['n_error']} errors, "
             f"{data['n_groan']} with groan"]
    if data["recordings_per_minute"]:
        lines.append(f"  {fmt(data['recordings_per_minute'], digits=3)} recordings per "
                     f"minute ({fmt(data['elapsed_s'], 's', 3)})")
    for name in data["analysed"][:LISTED]:
        lines.append(f"  analysed {safe_text(name)}")
    if len(data["analysed"]) > LISTED:
        lines.append(f"  ... {len(data['analysed']) - LISTED} more (see --json)")
    lines += [f"  removed  {safe_text(n)}" for n in data["removed"][:LISTED]]
    lines += [f"  error    {safe_text(e['path'])}: {safe_text(e['error'])}"
              for e in data["errors"]]
    if data["verdicts"]:
        lines.append("  verdicts " + ", ".join(f"{k} {v}" for k, v in data["verdicts"].items()))
    figures = [k for k in data["files"] if k.startswith("figure_")]
    lines += [f"  wrote {safe_text(p)}" for k, p in data["files"].items() if k not in figures]
    if figures:
        lines.append(f"  wrote {len(figures)} figures (PNG and SVG) beside the overview")
    return "\n".join(lines)


def _run_query(args: argparse.Namespace) -> int:
    from groanlab.campaign.query import query

    store = args.out or args.target
    if not store:
        raise GroanlabError("--query needs the store folder (OUT/)")
    emit(args, query(store, args.query).to_dict(), _human_query)
    return 0


def run(args: argparse.Namespace) -> int:
    """Run the campaign (or the query); exit 0/1/2 as the module docstring says."""
    if args.query:
        return _run_query(args)
    if not args.out:
        raise GroanlabError("campaign: give the store folder with -o OUT/")
    if not (args.target or args.list_file):
        raise GroanlabError("campaign: give a folder, glob or file of recordings (or --list)")
    if args.workers is not None and args.workers < 1:
        raise GroanlabError(f"--workers must be >= 1, got {args.workers}")
    from groanlab._util.atomic import make_folder
    from groanlab.campaign import compile_pattern, find_recordings, run_campaign, side_table
    from groanlab.campaign.overview import write_overview
    from groanlab.campaign.store import RECORDING_COLUMNS

    reserved = tuple(RECORDING_COLUMNS)
    pattern = compile_pattern(args.pattern, reserved=reserved) if args.pattern else None
    side = side_table(args.conditions, reserved=reserved) if args.conditions else None
    spec = _spec(args)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise GroanlabError(f"-o {out}: exists and is not a folder")
    found = find_recordings(args.target, list_file=args.list_file, exclude=out)
    make_folder(out, output="-o")
    options = {} if args.highpass is None else {"highpass_hz": args.highpass}
    result = run_campaign(found, out, pattern=pattern, side=side, spec=spec, options=options,
                          report=args.report, rrd=args.rrd, scheduler=args.scheduler,
                          workers=args.workers, progress="campaign")
    files = {**result.files, **write_overview(out, list(result.rows))}
    data = {**result.to_dict(), "files": {k: str(v) for k, v in files.items()}}
    emit(args, data, _human)
    if result.errors:
        first = result.errors[0]
        print(f"error: {len(result.errors)} of {len(result.rows)} recordings could not be "
              f"analysed (first: {safe_text(first['path'])}: {safe_text(first['error'])})",
              file=sys.stderr)
    return result.exit_code
