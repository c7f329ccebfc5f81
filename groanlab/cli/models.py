"""``groanlab models``: presets, their parameters and the friction laws (from the registries)."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

from groanlab.cli.common import emit, fmt

HELP = "list the model presets (parameters, units, defaults, friction law) and friction laws"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``[PRESET]``: one preset in full (with its docstring)."""
    p.add_argument("preset", nargs="?", default=None, metavar="PRESET",
                   help="show one preset with its equations")


def listing(name: str | None) -> dict[str, Any]:
    """The JSON document: ``presets`` (see :func:`groanlab.models.presets.describe`), ``laws``."""
    from groanlab.models.friction import LAWS
    from groanlab.models.presets import PRESETS, describe, preset_spec

    names = list(PRESETS) if name is None else [preset_spec(name).name]
    presets = []
    for n in names:
        d = describe(n)
        if name is not None:
            d["doc"] = PRESETS[n].doc
        presets.append(d)
    laws = [{"name": s.name, "kind": s.kind, "formula": s.formula, "source": s.source,
             "params": [{"name": p.name, "default": p.default, "unit": p.unit, "doc": p.doc}
                        for p in s.params]} for s in LAWS.values()]
    return {"presets": presets, "laws": laws}


def human(d: Mapping[str, Any]) -> str:
    """Readable listing: one block per preset, then the laws."""
    lines = []
    for p in d["presets"]:
        ops = ", ".join(f"{k} = {v}" for k, v in p["operating"].items())
        lines += [f"{p['name']}: {p['summary']}", f"  source: {p['source']}",
                  f"  friction: {p['friction']}; operating: {ops}; default run "
                  f"{fmt(p['default_run']['duration_s'], 's')} at "
                  f"{fmt(p['default_run']['fs_hz'], 'Hz')}"]
        law_params = p["friction_params"][p["friction"]]
        for q in [*p["params"], *law_params]:
            mark = " (chosen)" if q["chosen"] else ""
            unit = "" if q["unit"] == "1" else q["unit"]
            lines.append(f"    {q['name']:<8} {fmt(q['default'], unit):<16} {q['doc']}{mark}")
        if "doc" in p:
            lines += ["", *("  " + line for line in p["doc"].splitlines())]
        lines.append("")
    lines.append("friction laws (--friction):")
    for law in d["laws"]:
        names = ", ".join(q["name"] for q in law["params"])
        lines.append(f"  {law['name']:<9} [{law['kind']}] {law['formula']}  ({names})")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Print the listing."""
    emit(args, listing(args.preset), human)
    return 0
