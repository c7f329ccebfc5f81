"""``groanlab validate``: does the model reproduce the recording? Exit 0 pass, else 1.

Exit 1 covers a failed and an undecided verdict alike (an undecided metric is one whose
uncertainty straddles its tolerance): only a pass exits 0.

Forms::

    groanlab validate SPEC.toml [options]
    groanlab validate RECORDING --model PRESET|MODEL.toml [--friction LAW] [--set ...]
                      [--pad CH --disc CH] [--from S --to S] [--rrd FILE] [--report DIR]
    groanlab validate 'runs/*.csv' --model PRESET ...     (a batch: glob or folder)

A batch runs in parallel (``--workers``, or ``--scheduler tcp://HOST:PORT`` for Dask),
stores each result in ``--results DIR`` (default ``REPORT/results`` with ``--report``)
and skips the recordings already stored there when re-run with the same options.
"""

from __future__ import annotations

import argparse
import glob
from pathlib import Path
from typing import Any

from groanlab.cli.common import (
    add_read_args,
    add_set_args,
    add_window_args,
    emit,
    fmt,
    parse_sets,
    safe_text,
)
from groanlab.errors import GroanlabError

HELP = "validate a model against a recording (or a batch): metrics, verdict, report"
#: Library arguments whose flag is not named after them (errors name the arguments).
PARAMETER_FLAGS = {"out_dir": "--report", "path": "--rrd"}


def add_model_args(p: argparse.ArgumentParser) -> None:
    """Options shared by ``validate`` and ``fit``: the target, model and channel mapping."""
    p.add_argument("target", metavar="SPEC|RECORDING",
                   help="validation spec (.toml), or a recording / glob / folder with --model")
    p.add_argument("--model", metavar="PRESET|MODEL.toml",
                   help="preset name (groanlab models) or a user model TOML file")
    p.add_argument("--friction", metavar="LAW", help="friction law (default: the model's)")
    add_set_args(p)
    p.add_argument("--pad", metavar="CH", help="pad accelerometer channel")
    p.add_argument("--disc", metavar="CH", help="disc accelerometer channel")
    add_window_args(p)
    add_read_args(p)
    p.add_argument("--highpass", dest="highpass_hz", type=float, metavar="HZ",
                   help="high-pass cutoff of the analysis (Hz)")
    p.add_argument("--metrics", action="append", metavar="NAME[,NAME...]",
                   help="score exactly these metrics (repeatable; overrides the spec's "
                        "[metrics] choice, keeps its tolerances)")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="Dask scheduler, e.g. tcp://HOST:PORT (default: local processes)")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``groanlab validate``."""
    add_model_args(p)
    p.add_argument("--rrd", metavar="FILE", help="write measured and simulated to a Rerun .rrd")
    p.add_argument("--report", metavar="DIR", help="write an HTML/JSON/JUnit report here "
                   "(and report.pdf when Chromium is on PATH)")
    p.add_argument("--zoom", metavar="A:B", default=None,
                   help="zoom window of the report's time traces (s; default 5 cycles from "
                        "the breakaway nearest the middle of the longest episode)")
    p.add_argument("--blueprint", metavar="FILE.rbl", default=None,
                   help="with --rrd, also save the Rerun blueprint to this .rbl file")
    p.add_argument("--results", metavar="DIR",
                   help="batch: folder of per-recording results (makes re-runs resume)")


def load_target(args: argparse.Namespace, **outputs: str | None):
    """The ValidationSpec of the command line (spec file + options, or the short form)."""
    from groanlab.validate.spec import (
        command_line_overrides,
        load_spec,
        parse_metric_names,
        select_metrics,
        spec_for_recording,
        with_overrides,
    )

    overrides = command_line_overrides(
        model=args.model, friction=args.friction, params=parse_sets(args.params),
        pad=args.pad, disc=args.disc, t_from=args.t_from, t_to=args.t_to,
        highpass_hz=args.highpass_hz, fs=args.fs, time_column=args.time_column, **outputs)
    names = parse_metric_names(args.metrics)
    target = args.target
    if target.lower().endswith(".toml") and not glob.has_magic(target):
        return select_metrics(with_overrides(load_spec(target), overrides), names)
    return select_metrics(spec_for_recording(target, overrides), names)


def is_batch(spec) -> bool:
    """True when the spec names a glob, a folder or several recordings."""
    return (len(spec.recordings) > 1 or any(glob.has_magic(r) for r in spec.recordings)
            or any(Path(r).is_dir() for r in spec.recordings))


def metric_lines(result: dict[str, Any]) -> list[str]:
    """The human metric table of one validation."""
    lines = [f"{'metric':<28} {'value':>10} {'± unc.':>9} {'tolerance':>10}  result"]
    for name, m in result["metrics"].items():
        tol = m["tolerance"]
        tol_text = f"|v-1|<={tol:g}" if m.get("rule") == "ratio" else f"<={tol:g}"
        lines.append(f"{name:<28} {fmt(m['value']):>10} {fmt(m['uncertainty'], digits=2):>9} "
                     f"{tol_text:>10}  {metric_result(m)}")
    return lines


def metric_result(metric: dict[str, Any]) -> str:
    """``pass``, ``FAIL`` or ``undecided`` for a metric row."""
    outcome = metric.get("status") or ("pass" if metric["pass"] else "fail")
    return "FAIL" if outcome == "fail" else outcome


def count_line(result: dict[str, Any]) -> str:
    """``verdict: FAIL (9 passed / 2 failed / 1 undecided; failed: ...)``."""
    rows = result["metrics"].values()
    counts = {k: sum(1 for m in rows if (m.get("status") or
                                         ("pass" if m["pass"] else "fail")) == k)
              for k in ("pass", "fail", "undecided")}
    line = (f"verdict: {result['verdict'].upper()} ({counts['pass']} passed / "
            f"{counts['fail']} failed / {counts['undecided']} undecided")
    for key in ("failed", "undecided"):
        if result.get(key):
            line += f"; {key}: {', '.join(result[key])}"
    return line + ")"


def _human_one(result: dict[str, Any]) -> str:
    model = result["model"]
    head = [f"recording: {safe_text(result['recording']['path'])} "
            f"({fmt(result['recording']['t_to_s'] - result['recording']['t_from_s'], 's')} "
            f"at {fmt(result['recording']['fs_hz'], 'Hz')})",
            f"model: {model['name']} ({model['friction']}), "
            f"normal force {fmt(model['conditions'].get('normal_force'), 'N')}, "
            f"sliding speed {fmt(model['conditions'].get('sliding_speed'), 'm/s')}"]
    return "\n".join([*head, *metric_lines(result), count_line(result)])


def _human_batch(summary: dict[str, Any]) -> str:
    lines = [f"{'recording':<40} verdict  failed metrics / error"]
    for row in summary["recordings"]:
        detail = (row["error"] or ", ".join(row["failed"])
                  or ", ".join(f"{n} (undecided)" for n in row.get("undecided", [])) or "-")
        mark = " (resumed)" if row["resumed"] else ""
        lines.append(f"{safe_text(Path(row['path']).name):<40} {row['verdict']:<8} "
                     f"{safe_text(detail)}{mark}")
    lines.append(f"{summary['n_pass']}/{summary['n_recordings']} pass, {summary['n_fail']} "
                 f"fail, {summary['n_undecided']} undecided, {summary['n_error']} error; "
                 f"verdict: {summary['verdict'].upper()}")
    return "\n".join(lines)


def write_one_report(outcome, folder: Path, *, zoom: tuple[float, float] | None = None
                     ) -> Path:
    """One recording's HTML/JSON/JUnit(/PDF) report into ``folder``; returns ``folder``."""
    from groanlab.viz import write_report

    write_report(folder, measured=outcome.measured, simulated=outcome.simulated,
                 analyses=outcome.analyses, validation=outcome.result, zoom=zoom)
    return folder


def write_batch_report(outcome, root: Path) -> Path:
    """Batch reporter: the report in the recording's own sanitised sub-folder of ``root``."""
    from groanlab.viz.report import report_dir

    path = Path(outcome.result["recording"]["path"])
    name = f"{path.parent.name}_{path.name}" if path.parent.name else path.name
    return write_one_report(outcome, report_dir(root, name))


def _run_batch(args: argparse.Namespace, spec) -> int:
    from groanlab.validate.batch import validate_batch
    from groanlab.viz import write_index

    results = spec.results
    if results is None and spec.report is not None:
        results = Path(spec.report) / "results"
    summary = validate_batch(spec, results=results, scheduler=args.scheduler,
                             workers=args.workers, progress="validate",
                             reporter=write_batch_report if spec.report else None)
    if spec.report is not None:
        write_index(spec.report, [
            {"name": Path(r["recording"]["path"]).name, "validation": r,
             "report": (Path(r["report"]) / "report.html") if r.get("report") else None,
             "error": r.get("error")} for r in summary.results])
    data = {k: v for k, v in summary.to_dict().items() if k != "results"}
    emit(args, data, _human_batch)
    if summary.n_recordings and summary.n_error == summary.n_recordings:
        # nothing could be validated: bad input (exit 2), not a failed validation (1)
        first = next(r for r in summary.recordings if r.verdict == "error")
        raise GroanlabError(f"no recording of the batch could be validated "
                            f"({summary.n_error} errors; first: {first.error})")
    return 0 if summary.verdict == "pass" else 1


def with_recording_named(exc: GroanlabError, what: str) -> GroanlabError:
    """``exc`` with ``what`` (the recording) in front of its message, unless it names it:
    an error of one validation (a model without a sensor the recording maps, say) says
    which recording it is about."""
    message = str(exc)
    if what not in message and exc.args:
        exc.args = (f"{what}: {exc.args[0]}", *exc.args[1:])
    return exc


def run(args: argparse.Namespace) -> int:
    """Validate; exit 0 on pass, 1 on fail or undecided (2 for bad input, raised)."""
    from groanlab.viz.zoom import parse_zoom

    zoom = parse_zoom(args.zoom) if args.zoom else None  # bad flags before any work
    spec = load_target(args, rrd=args.rrd, report=args.report, results=args.results)
    if is_batch(spec):
        return _run_batch(args, spec)
    from groanlab.validate.compare import validate_model

    try:
        outcome = validate_model(spec)
    except GroanlabError as exc:
        raise with_recording_named(exc, spec.recordings[0]) from None
    if spec.rrd is not None:
        from groanlab.viz import write_rrd

        write_rrd(spec.rrd, measured=outcome.measured, simulated=outcome.simulated,
                  analyses=outcome.analyses, validation=outcome.result,
                  blueprint_path=args.blueprint)
    if spec.report is not None:
        write_one_report(outcome, Path(spec.report), zoom=zoom)
    emit(args, outcome.result, _human_one)
    return 0 if outcome.passed else 1
