"""Shared command-line grammar (docs/design.md "Command line") and output helpers.

- parameters ``--set NAME=VALUE``; ranges ``NAME=START:STOP:N`` (N values, both ends);
- time windows ``--from S --to S``; outputs ``-o FILE``, ``--rrd FILE``, ``--report DIR``;
- ``--json``: one JSON document on stdout (snake_case keys, SI numbers, complex as
  ``[re, im]``, NaN/inf as ``null``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Mapping
from typing import Any

from groanlab._util.jsonable import to_jsonable
from groanlab.errors import GroanlabError


def finite_float(text: str) -> float:
    """An argparse type: a finite number (``nan``, ``inf`` are usage errors, exit 2)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def add_window_args(p: argparse.ArgumentParser) -> None:
    """``--from S --to S``: analysis window in seconds from the recording start."""
    p.add_argument("--from", dest="t_from", type=finite_float, metavar="S",
                   help="start of the time window (s from the recording start)")
    p.add_argument("--to", dest="t_to", type=finite_float, metavar="S",
                   help="end of the time window (s)")


def add_set_args(p: argparse.ArgumentParser) -> None:
    """``--set NAME=VALUE ...``: model or analysis parameters."""
    p.add_argument("--set", dest="params", nargs="+", action="extend", default=[],
                   metavar="NAME=VALUE", help="set parameters, e.g. --set k1=2e4 F=15")


def positive_hz(text: str) -> float:
    """An ``--fs`` value: a finite rate > 0 (Hz), else an argparse error."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (Hz)") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite rate > 0 (Hz)")
    return value


def add_read_args(p: argparse.ArgumentParser) -> None:
    """``--fs HZ`` and ``--time-column NAME``: how a recording's time base is read."""
    p.add_argument("--fs", type=positive_hz, metavar="HZ", default=None,
                   help="sample rate of the recording (Hz): for files without a time "
                        "column or rate; overrides the file's rate (warning if different)")
    p.add_argument("--time-column", metavar="NAME", default=None,
                   help="the column (CSV) or variable (MAT, e.g. t_NI) holding the time")


def add_strict_arg(p: argparse.ArgumentParser) -> None:
    """``--strict``: recoveries from damaged input become errors."""
    p.add_argument("--strict", action="store_true",
                   help="refuse damaged input instead of recovering what can be saved")


def parse_value(text: str, name: str) -> float:
    """A float from the command line, or an error naming the parameter."""
    try:
        value = float(text)
    except ValueError:
        raise GroanlabError(f"parameter {name}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise GroanlabError(f"parameter {name}: {text!r} is not a finite number")
    return value


def parse_sets(items: list[str]) -> dict[str, float]:
    """``["k1=2e4", "F=15"]`` -> ``{"k1": 20000.0, "F": 15.0}``."""
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise GroanlabError(f"--set expects NAME=VALUE, got {item!r}")
        out[name.strip()] = parse_value(value.strip(), name.strip())
    return out


def parse_range(item: str) -> tuple[str, float, float, int]:
    """``"F_N=300:2000:171"`` -> ``("F_N", 300.0, 2000.0, 171)`` (N values, both ends)."""
    name, sep, spec = item.partition("=")
    parts = spec.split(":")
    if not sep or not name or len(parts) != 3:
        raise GroanlabError(f"a range is NAME=START:STOP:N, got {item!r}")
    start, stop = parse_value(parts[0], name), parse_value(parts[1], name)
    try:
        n = int(parts[2])
    except ValueError:
        raise GroanlabError(f"range {name}: N must be an integer, got {parts[2]!r}") from None
    if n < 1:
        raise GroanlabError(f"range {name}: N must be >= 1, got {n}")
    return name.strip(), start, stop, n


def emit(args: argparse.Namespace, data: Mapping[str, Any],
         human: Callable[[Mapping[str, Any]], str]) -> None:
    """Print ``data`` as JSON with ``--json``, else the human summary ``human(data)``."""
    if getattr(args, "json", False):
        json.dump(to_jsonable(data), sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        text = safe_lines(human(data))
        sys.stdout.write(text if text.endswith("\n") else text + "\n")


def safe_text(text: Any) -> str:
    """``text`` with control characters escaped, for printing names read from files.

    Every character that is not printable (ESC, BEL, CR, newline, tab, DEL, C1 controls,
    bidirectional overrides ...) is written as its Python escape (``\\x1b``, ``\\n``,
    ``\\u202e``), so no terminal sequence (colours, OSC 8 links, clearing the screen)
    reaches the terminal. The one helper of every line groanlab prints.
    """
    s = str(text)
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in s)


def safe_lines(text: str) -> str:
    """Each line of ``text`` through :func:`safe_text` (the line breaks kept)."""
    return "\n".join(safe_text(line) for line in str(text).split("\n"))


def fmt(value: Any, unit: str = "", digits: int = 4) -> str:
    """A number for human output: ``4 significant digits + unit``, ``-`` for None/NaN."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, int | float):
        return f"{value:.{digits}g}{' ' + unit if unit else ''}"
    return str(value)


def save_figure(fig: Any, path: str) -> None:
    """Write a matplotlib figure atomically; the format follows the suffix (png/pdf/svg)."""
    from groanlab._util.atomic import atomic_path

    suffix = str(path).rsplit(".", 1)[-1].lower()
    if suffix not in ("png", "pdf", "svg"):
        raise GroanlabError(f"-o {path}: plots are written as .png, .pdf or .svg")
    from groanlab import __version__

    mark = {"Software" if suffix == "png" else "Creator": f"groanlab {__version__}"}
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=suffix, dpi=120, metadata=mark)


def add_model_args(p: argparse.ArgumentParser, *, toml: bool = False) -> None:
    """``PRESET``, ``--set NAME=VALUE ...`` and ``--friction LAW``: the model to analyse.

    With ``toml`` the positional also takes a TOML model file (``MODEL.toml``).
    """
    if toml:
        p.add_argument("preset", metavar="PRESET|MODEL.toml",
                       help="a model preset (groanlab models lists them) or a TOML model file")
    else:
        p.add_argument("preset", metavar="PRESET",
                       help="model preset (groanlab models lists them)")
    add_set_args(p)
    p.add_argument("--friction", metavar="LAW", help="friction law (default: the preset's)")


def add_scale_out_args(p: argparse.ArgumentParser) -> None:
    """``--scheduler tcp://HOST:PORT`` and ``--workers N`` for sweeps."""
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run the values on this Dask distributed scheduler")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes")
