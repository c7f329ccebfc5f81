"""Import layering: the table in docs/architecture.md is the contract, one row per folder.

Each row names a folder (or top-level module) of ``groanlab/``, its layer and the folders
it may import from; every module must keep to its row, and every row to the layer rule
(a folder imports only from its own layer or the layers below).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import groanlab

PKG = Path(groanlab.__file__).parent
ARCHITECTURE = PKG.parent / "docs" / "architecture.md"
_ROW = re.compile(r"^\|\s*`(?P<unit>[\w.]+/?)`\s*\|\s*(?P<layer>\d+|—)\s*\|(?P<allowed>[^|]*)\|")


def layer_table() -> dict[str, tuple[int | None, frozenset[str]]]:
    """Rows of the layer table: unit (folder or module name) -> (layer, may import)."""
    text = ARCHITECTURE.read_text(encoding="utf-8")
    section = text.split("## Import layers", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        match = _ROW.match(line)
        if match:
            unit = match["unit"].removesuffix("/").removesuffix(".py")
            layer = None if match["layer"] == "—" else int(match["layer"])
            allowed = frozenset(re.findall(r"`([\w.]+)`", match["allowed"]))
            rows[unit] = (layer, frozenset(a.removesuffix("/").removesuffix(".py")
                                           for a in allowed))
    assert rows, f"no layer table under '## Import layers' in {ARCHITECTURE}"
    return rows


def unit_of(module: str) -> str:
    """``groanlab.io.mcap.cdr`` -> ``io``; ``groanlab`` -> ``__init__``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path) -> list[tuple[str, int]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = module_name(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod == "groanlab":  # from groanlab import x: x is a module or __version__
                found += [(f"groanlab.{a.name}", node.lineno) for a in node.names
                          if (PKG / a.name).is_dir() or (PKG / f"{a.name}.py").is_file()]
            else:
                found.append((mod, node.lineno))
    return [(m, ln) for m, ln in found if m.startswith("groanlab.")]


def test_the_table_has_one_row_per_folder():
    on_disk = {p.name for p in PKG.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    on_disk |= {p.stem for p in PKG.glob("*.py")}
    assert set(layer_table()) == on_disk


def test_every_row_keeps_to_the_layer_rule():
    table = layer_table()
    bad = [f"{unit} (layer {layer}) may import {other} (layer {table[other][0]})"
           for unit, (layer, allowed) in table.items() if layer is not None
           for other in allowed if other not in table or table[other][0] > layer]
    assert not bad, "\n".join(bad)


def test_every_module_keeps_to_its_row():
    table = layer_table()
    bad = []
    for path in sorted(PKG.rglob("*.py")):
        here = unit_of(module_name(path))
        for mod, lineno in imports_of(path):
            there = unit_of(mod)
            if there != here and there not in table[here][1]:
                bad.append(f"{path.relative_to(PKG.parent)}:{lineno} imports {mod}")
    assert not bad, "imports the layer table does not allow:\n" + "\n".join(bad)


def test_package_init_imports_nothing_heavy():
    tree = ast.parse((PKG / "__init__.py").read_text(encoding="utf-8"))
    top_imports = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
    names = {a.name for n in top_imports for a in n.names}
    assert names <= {"annotations", "importlib", "importlib.metadata", "Any", "kernel_cache"}, names
