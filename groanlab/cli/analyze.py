"""``groanlab analyze RECORDING``: stick phases, stick-slip frequency, spectrum, episodes.

::

    groanlab analyze rig.mcap [--pad CH] [--disc CH] [--friction-force CH] [--channels MAP.toml]
                     [--from S] [--to S] [--fs HZ] [--time-column NAME]
                     [--highpass HZ] [--groan-band LO:HI] [--set NAME=VALUE ...]
                     [--rrd FILE] [--json] [--strict]

Channels are taken by role when not named. ``--channels`` reads a channel mapping with
calibration (the ``[channels]`` table of a validation spec: role -> channel name or
``{source, sensitivity, sensitivity_unit, sign, ...}``). ``--set`` passes analysis
options (``groanlab.analysis.OPTIONS``, e.g. ``--set exit_sigma=6 min_stick_s=0.002``).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

from groanlab.cli.common import (
    add_read_args,
    add_set_args,
    add_strict_arg,
    add_window_args,
    emit,
    fmt,
    parse_sets,
    parse_value,
    safe_text,
)

HELP = "find stick phases, stick-slip frequency, spectral features and groan episodes"
#: Library arguments whose flag is not named after them (errors name the arguments).
PARAMETER_FLAGS = {"force": "--friction-force", "path": "--rrd"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``RECORDING``, channel choice, window, high-pass, options, ``--rrd``, ``--strict``."""
    p.add_argument("recording", metavar="RECORDING", help="recording (CSV/TSV, MCAP, MAT ...)")
    p.add_argument("--pad", metavar="CH", help="pad acceleration (or velocity) channel")
    p.add_argument("--disc", metavar="CH", help="disc acceleration (or velocity) channel")
    p.add_argument("--friction-force", dest="friction_force", metavar="CH",
                   help="friction-force channel (default: by role)")
    p.add_argument("--channels", metavar="MAP.toml",
                   help="channel mapping with calibration: a TOML file whose [channels] "
                        "table maps roles to channels (e.g. a validation spec)")
    add_window_args(p)
    add_read_args(p)
    p.add_argument("--highpass", metavar="HZ", default=None,
                   help="high-pass cutoff of the integration drift control (Hz, default 2); "
                        "stick detection removes offsets over 1/HZ seconds")
    p.add_argument("--groan-band", metavar="LO:HI", default=None,
                   help="band of the groan frequency and level (Hz, default 10:1000)")
    add_set_args(p)
    p.add_argument("--rrd", metavar="FILE",
                   help="also write the recording and its analysis to a Rerun .rrd file")
    add_strict_arg(p)


def _episode_line(ep: Mapping[str, Any]) -> str:
    return (f"    {fmt(ep['start_s'], 's')} .. {fmt(ep['end_s'], 's')}: "
            f"{ep['n_cycles']} cycles, {fmt(ep['stick_slip_frequency_hz'], 'Hz')}, "
            f"stick {fmt(ep['stick_fraction'])}, rms {fmt(ep['rms'])}")


def human_summary(data: Mapping[str, Any]) -> str:
    """The readable summary of ``groanlab analyze``."""
    chans = ", ".join(f"{role}={safe_text(name)}" for role, name in data["channels"].items())
    lines = [
        f"{safe_text(data['recording'])}",
        f"  channels              {chans}",
        f"  stick detection       {safe_text(data['settings']['stick_method'])}",
        f"  groan                 {'yes' if data['groan'] else 'no'} (confidence "
        f"{fmt(data['groan_confidence'], digits=2)})",
        f"  groan frequency       {fmt(data['groan_frequency_hz'], 'Hz')} (pad acceleration "
        f"peak in {fmt(data['groan_band_hz'][0])}..{fmt(data['groan_band_hz'][1], 'Hz')})"
        + ("  (period doubling: line at f/2)" if data.get("period_doubling") else ""),
        f"  level                 {fmt(data['level_rms_m_s2'], 'm/s^2')} RMS "
        f"({fmt(data['level_rms_g'], 'g')})",
    ]
    if "spl_db" in data:
        lines.append(f"  sound pressure level  {fmt(data['spl_db'], 'dB')} "
                     f"({fmt(data['spl_dba'], 'dB(A)')})")
    if data["groan"]:
        lines += [
            f"  stick-slip frequency  {fmt(data['stick_slip_frequency_hz'], 'Hz')}",
            f"  stick fraction        {fmt(data['stick_fraction'])}",
            f"  stick phases          {data['n_stick_phases']} (mean stick "
            f"{fmt(data['mean_stick_s'], 's')}, mean slip {fmt(data['mean_slip_s'], 's')}, "
            f"confidence {fmt(data['stick_confidence'], digits=2)})"]
        if data["burst_rate_hz"] is not None:
            lines.append(f"  bursts                {fmt(data['burst_rate_hz'], 'Hz')}")
    else:
        lines.append(f"  stick fraction        - ({safe_text(data['stick_fraction_reason'])})")
    lines += [
        f"  r200                  {fmt(data['r200'])}",
        f"  spectral centroid     {fmt(data['spectral_centroid_hz'], 'Hz')}",
    ]
    if "n_force_events" in data:
        lines.append(f"  force drops           {data['n_force_events']} (mean period "
                     f"{fmt(data['mean_force_period_s'], 's')}, mean drop "
                     f"{fmt(data['mean_force_drop'])})")
    lines.append(f"  episodes              {len(data['episodes'])}")
    lines += [_episode_line(ep) for ep in data["episodes"][:20]]
    if len(data["episodes"]) > 20:
        lines.append(f"    ... {len(data['episodes']) - 20} more (see --json)")
    # warnings reach stderr as they arise (one ``warning:`` line each); JSON lists them
    if data.get("rrd"):
        lines.append(f"  wrote {safe_text(data['rrd'])}")
    return "\n".join(lines)


def parse_band(text: str) -> tuple[float, float]:
    """``LO:HI`` (Hz) of ``--groan-band``."""
    from groanlab.errors import GroanlabError

    lo, sep, hi = str(text).partition(":")
    if not sep:
        raise GroanlabError(f"--groan-band {text!r}: expected LO:HI in Hz, e.g. 10:1000")
    return parse_value(lo, "--groan-band LO"), parse_value(hi, "--groan-band HI")


def load_mapping(path: str) -> dict[str, Any]:
    """The ``[channels]`` table of a TOML file (or the whole file if it has none)."""
    import tomllib
    from pathlib import Path

    from groanlab.errors import GroanlabError

    try:
        doc = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise GroanlabError(f"--channels {path}: no such file") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise GroanlabError(f"--channels {path}: not a readable TOML file ({exc})") from None
    except RecursionError:
        raise GroanlabError(f"--channels {path}: not a readable TOML file "
                            "(nested too deeply)") from None
    table = doc.get("channels", doc)
    if not isinstance(table, dict) or not table:
        raise GroanlabError(f"--channels {path}: no [channels] table (role = channel)")
    return table


def run(args: argparse.Namespace) -> int:
    """Read, analyse, print (and write the .rrd when asked)."""
    from groanlab.analysis import DEFAULT_HIGHPASS_HZ, analyze
    from groanlab.io import read

    highpass_hz = (DEFAULT_HIGHPASS_HZ if args.highpass is None
                   else parse_value(args.highpass, "--highpass"))
    options = parse_sets(args.params)
    if args.groan_band is not None:
        options["groan_band_hz"] = parse_band(args.groan_band)
    mapping = load_mapping(args.channels) if args.channels else None
    rec = read(args.recording, channels=mapping, strict=args.strict, fs=args.fs,
               time_column=args.time_column)
    result = analyze(rec, pad=args.pad, disc=args.disc, force=args.friction_force,
                     t_from=args.t_from, t_to=args.t_to, highpass_hz=highpass_hz, **options)
    data = {"recording": args.recording, **result.to_dict()}
    if args.rrd:
        from groanlab.viz.rerun_log import write_rrd

        kind = "simulated" if rec.meta.get("synthetic") else "measured"
        write_rrd(args.rrd, **{kind: rec.window(args.t_from, args.t_to)},
                  analyses={kind: result}, pad=args.pad, disc=args.disc,
                  highpass_hz=highpass_hz)
        data["rrd"] = args.rrd
    emit(args, data, human_summary)
    return 0
