"""Reference tables generated from the registries, for the README and ``--help``.

One source of truth for every list: the verbs (:data:`groanlab.cli.VERBS`), formats
(:data:`groanlab.io.FORMATS`), presets (:data:`groanlab.models.presets.PRESETS`),
friction laws (:data:`groanlab.models.friction.LAWS`) and fit metrics
(:data:`groanlab.validate.metrics.METRICS`). The README carries these tables between
``<!-- begin: NAME -->`` and ``<!-- end: NAME -->`` markers;
``python -m groanlab.app.reference README.md`` rewrites them and a test checks they are
current.
"""

from __future__ import annotations

import importlib
import re
import sys
from collections.abc import Callable
from pathlib import Path

from groanlab._util.atomic import atomic_open
from groanlab.cli import VERBS
from groanlab.io import FORMATS
from groanlab.models.friction import LAWS
from groanlab.models.presets import PRESETS, describe
from groanlab.validate.metrics import METRICS


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def verbs_table() -> str:
    """Every ``groanlab`` verb with its one-line help."""
    rows = [[f"`groanlab {verb}`", importlib.import_module(f"groanlab.cli.{mod}").HELP]
            for verb, mod in VERBS.items()]
    return _table(["command", "what it does"], rows)


def formats_table() -> str:
    """Every recording format: suffixes, and whether groanlab writes it."""
    rows = [[f"`{name}`", ", ".join(f"`{s}`" for s in mod.SUFFIXES),
             "read + write" if hasattr(mod, "write") else "read",
             (mod.__doc__ or "").strip().splitlines()[0]] for name, mod in FORMATS.items()]
    return _table(["format", "suffixes", "", "what"], rows)


def presets_table() -> str:
    """Every model preset: DOFs, default friction law, operating conditions, source."""
    rows = []
    for name in PRESETS:
        d = describe(name)
        ops = ", ".join(f"{k} = `{v}`" for k, v in d["operating"].items())
        params = ", ".join(f"`{p['name']}`" for p in d["params"])
        rows.append([f"`{name}`", d["summary"].replace("``", "`"), params,
                     f"`{d['friction']}`", ops, d["source"]])
    return _table(["preset", "model", "parameters", "friction", "operating conditions",
                   "source"], rows)


def laws_table() -> str:
    """Every friction law: formula, coefficients with defaults, stick treatment, source."""
    rows = [[f"`{law.name}`", law.formula,
             ", ".join(f"`{p.name}` = {p.default:g} {'' if p.unit == '1' else p.unit}".rstrip()
                       for p in law.params),
             law.kind, law.source] for law in LAWS.values()]
    return _table(["law", "mu(v)", "coefficients (defaults)", "stick", "source"], rows)


def metrics_table() -> str:
    """Every fit metric: meaning, unit, default tolerance and pass rule."""
    rows = []
    for name, m in METRICS.items():
        rule = f"|value - 1| <= {m.tolerance:g}" if m.rule == "ratio" else \
            f"|value| <= {m.tolerance:g}"
        rows.append([f"`{name}`", m.description, m.unit, rule])
    return _table(["metric", "meaning", "unit", "passes when (default)"], rows)


#: Block name -> generator. The README's generated blocks.
TABLES: dict[str, Callable[[], str]] = {
    "verbs": verbs_table,
    "formats": formats_table,
    "presets": presets_table,
    "laws": laws_table,
    "metrics": metrics_table,
}

_BLOCK = re.compile(r"(<!-- begin: (\w+) -->\n)(.*?)(<!-- end: \2 -->)", re.S)


def render(text: str) -> str:
    """``text`` with every generated block replaced by its current table."""
    def fill(match: re.Match) -> str:
        name = match.group(2)
        if name not in TABLES:
            return match.group(0)
        return f"{match.group(1)}{TABLES[name]()}\n{match.group(4)}"

    return _BLOCK.sub(fill, text)


def main(argv: list[str]) -> int:
    """``python -m groanlab.app.reference FILE.md ...``: rewrite the generated blocks."""
    for name in argv:
        path = Path(name)
        text = path.read_text(encoding="utf-8")
        new = render(text)
        if new != text:
            with atomic_open(path, "w", encoding="utf-8", force=True) as fh:  # in place
                fh.write(new)
            print(f"updated {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
