"""``groanlab view RECORDING``: the recording (and a model run alongside) in Rerun."""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections.abc import Mapping
from typing import Any

from groanlab.cli.common import (
    add_read_args,
    add_set_args,
    add_strict_arg,
    add_window_args,
    emit,
    parse_sets,
    parse_value,
    safe_text,
)

HELP = "show a recording (and a model run alongside it) in the Rerun viewer or an .rrd file"
#: Library arguments whose flag is not named after them (errors name the arguments).
PARAMETER_FLAGS = {"path": "--rrd", "url": "--connect"}

#: Channels of the model run shown beside the recording (the engine makes all of them).
SIMULATED_ROLES = ("pad_accel", "disc_accel", "rel_vel", "stick")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``RECORDING``, ``--model``/``--set``, ``--pad``/``--disc``, window, and one output."""
    p.add_argument("recording", metavar="RECORDING", help="recording (CSV/TSV, MCAP, MAT ...)")
    p.add_argument("--format", metavar="NAME", default=None,
                   help="read as this format instead of guessing from suffix and content")
    add_read_args(p)
    p.add_argument("--model", metavar="PRESET|MODEL.toml", default=None,
                   help="also simulate this model (a preset or a TOML model file) at the "
                        "recording's rate and length")
    p.add_argument("--friction", metavar="LAW", default=None,
                   help="friction law of --model (default: the model's)")
    p.add_argument("--channels", metavar="MAP.toml", default=None,
                   help="channel mapping with calibration: a TOML file whose [channels] "
                        "table maps roles to channels (as analyze --channels)")
    p.add_argument("--blueprint", metavar="FILE.rbl", default=None,
                   help="also save the Rerun blueprint (the layout) to this .rbl file")
    add_set_args(p)
    p.add_argument("--transient", metavar="S", default="0.5",
                   help="simulated start-up time discarded before the model run (s)")
    p.add_argument("--pad", metavar="CH", default=None,
                   help="channel of the pad acceleration (default: by role)")
    p.add_argument("--disc", metavar="CH", default=None,
                   help="channel of the disc acceleration (default: by role)")
    p.add_argument("--highpass", metavar="HZ", default=None,
                   help="high-pass cutoff (Hz) of the analysis and of the filtered "
                        "accelerations shown (default: the analysis's, 2 Hz)")
    add_window_args(p)
    add_strict_arg(p)
    out = p.add_mutually_exclusive_group()
    out.add_argument("--rrd", metavar="FILE", help="write an .rrd file instead of a viewer")
    out.add_argument("--spawn", action="store_true",
                     help="start a native Rerun viewer (the default)")
    out.add_argument("--connect", metavar="URL", nargs="?", const="",
                     help="send to a running viewer (default rerun+http://127.0.0.1:9876/proxy)")
    out.add_argument("--serve-web", action="store_true",
                     help="serve the bundled web viewer and keep serving until Ctrl-C")
    p.add_argument("--web-port", metavar="PORT", default=None,
                   help="HTTP port of --serve-web (default 9090)")
    p.add_argument("--grpc-port", metavar="PORT", default=None,
                   help="gRPC port the --serve-web viewer reads from (default 9876)")
    p.add_argument("--bind", metavar="ADDR", default="127.0.0.1",
                   help="IP address the --serve-web ports listen on (default 127.0.0.1: "
                        "this machine only; 0.0.0.0 opens them to the network)")


def _target(args: argparse.Namespace) -> str:
    if args.rrd:
        return "rrd"
    if args.connect is not None:
        return "connect"
    return "serve_web" if args.serve_web else "spawn"


def _alongside(rec, args: argparse.Namespace, pad: str | None):
    """The model run at the recording's rate, length and start, or ``None``."""
    if args.model is None:
        return None
    from groanlab.cli.simulate import build_model
    from groanlab.validate.alongside import simulate_alongside
    from groanlab.viz.content import role_signal

    base = role_signal(rec, "pad_accel", channel=pad)
    if base is None or not base.is_uniform:
        from groanlab.errors import GroanlabError

        raise GroanlabError(f"--model needs a uniformly sampled pad acceleration in "
                            f"{rec.meta.get('source')} (give --pad CH)")
    model = build_model(args.model, parse_sets(args.params), args.friction)
    return simulate_alongside(model, fs=base.fs, n=base.n, t0=base.t0,
                              transient_s=parse_value(args.transient, "--transient"),
                              roles=SIMULATED_ROLES)


def _analyses(recordings: Mapping[str, Any], args: argparse.Namespace,
              highpass_hz: float) -> dict[str, Any]:
    """Analyse each recording alike; one that cannot be analysed is shown unanalysed."""
    from groanlab.analysis import analyze
    from groanlab.errors import DataQualityWarning, GroanlabError

    found = {}
    for kind, rec in recordings.items():
        if rec is None:
            continue
        chosen = {"pad": args.pad, "disc": args.disc} if kind == "measured" else {}
        try:
            found[kind] = analyze(rec, highpass_hz=highpass_hz, **chosen)
        except GroanlabError as exc:
            warnings.warn(f"{kind} recording not analysed ({exc}); showing its channels "
                          "only", DataQualityWarning, stacklevel=2)
    return found


def summary_text(data: Mapping[str, Any]) -> str:
    """The human summary: where it went and what was logged."""
    where = {"rrd": f"wrote {safe_text(data['rrd'])}", "spawn": "sent to a native viewer",
             "connect": f"sent to {safe_text(data['url'] or 'the default viewer')}",
             "serve_web": f"serving the web viewer at {safe_text(data.get('web_url'))} "
                          f"(data at {safe_text(data['url'])})"}
    lines = [f"{where[data['target']]}: {data['samples']} samples in "
             f"{len(data['entities'])} series from {safe_text(data['recording'])}"]
    if data.get("model"):
        lines.append(f"  with model {safe_text(data['model'])} run alongside")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Read, optionally simulate, and log to the chosen Rerun target."""
    from groanlab.io import read
    from groanlab.viz import rerun_log

    target = _target(args)
    serve = _serve_options(args) if target != "rrd" else {}  # bad flags before any work
    from groanlab.cli.analyze import load_mapping

    mapping = load_mapping(args.channels) if args.channels else None
    rec = read(args.recording, format=args.format, strict=args.strict, channels=mapping,
               t_from=args.t_from, t_to=args.t_to, fs=args.fs, time_column=args.time_column)
    from groanlab.viz.content import DEFAULT_HIGHPASS_HZ

    highpass_hz = (DEFAULT_HIGHPASS_HZ if args.highpass is None
                   else parse_value(args.highpass, "--highpass"))
    simulated = _alongside(rec, args, args.pad)
    analyses = _analyses({"measured": rec, "simulated": simulated}, args, highpass_hz)
    options = {"measured": rec, "simulated": simulated, "pad": args.pad, "disc": args.disc,
               "analyses": analyses, "highpass_hz": highpass_hz,
               "blueprint_path": args.blueprint}
    served = None
    if target == "rrd":
        counts = dict(rerun_log.write_rrd(args.rrd, **options).entities)
    else:
        stream, served, counts = rerun_log.log_live(target, url=args.connect or None,
                                                    **serve, **options)
    data = {"recording": args.recording, "target": target, "rrd": args.rrd,
            "analysed": sorted(analyses),
            "url": served.grpc_url if served else (args.connect or None),
            "model": args.model, "blueprint": args.blueprint, "entities": counts,
            "samples": sum(counts.values())}
    if served is not None:
        data.update(web_url=served.web_url, bind=served.bind)
    try:
        emit(args, data, summary_text)
        if served is not None:
            serve_until_interrupted(stream, served)
    finally:
        if served is not None:
            served.stop()
    return 0


def _serve_options(args: argparse.Namespace) -> dict[str, Any]:
    """``--bind``, ``--web-port``, ``--grpc-port`` checked (a warning off loopback)."""
    from groanlab.viz.web_viewer import check_bind, check_port, is_loopback

    if not args.serve_web:
        return {}
    bind = check_bind(args.bind)
    if not is_loopback(bind):
        from groanlab.errors import GroanlabWarning

        warnings.warn(f"--bind {bind}: the web viewer and the recording's data are open "
                      "to every machine that can reach this one", GroanlabWarning,
                      stacklevel=2)
    return {"bind": bind,
            "web_port": None if args.web_port is None else check_port(args.web_port,
                                                                       "--web-port"),
            "grpc_port": None if args.grpc_port is None else check_port(args.grpc_port,
                                                                         "--grpc-port")}


def serve_until_interrupted(stream, served, *, poll_s: float = 0.5) -> None:
    """Keep the web viewer serving until Ctrl-C (or until its server ends).

    The summary already printed is flushed inside the Ctrl-C guard: a reader sees the
    last line only once the flush is done, so a Ctrl-C sent on it ends serving cleanly.
    """
    try:
        sys.stdout.flush()
        while served.running():
            time.sleep(poll_s)
    except KeyboardInterrupt:
        pass
    finally:
        stream.disconnect()
