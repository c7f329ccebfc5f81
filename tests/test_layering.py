"""Import layering (docs/architecture.md): a module imports only from its layer or above."""

from __future__ import annotations

import ast
from pathlib import Path

import groanlab

PKG = Path(groanlab.__file__).parent

#: module prefix -> layer; the longest matching prefix wins.
LAYERS = {
    "groanlab.errors": 0, "groanlab.units": 0, "groanlab.atomic": 0, "groanlab.signal": 0,
    "groanlab.parallel": 0, "groanlab.progress": 0, "groanlab.jsonable": 0,
    "groanlab.kernel_cache": 0, "groanlab.content_key": 0,
    "groanlab.output_marks": 0,
    "groanlab.recording": 1,
    "groanlab.channels": 2, "groanlab.io": 2, "groanlab.models": 2, "groanlab.analysis": 2,
    "groanlab.testbench": 2,
    "groanlab.engine": 3,
    "groanlab.dynamics": 4, "groanlab.validate": 4,
    "groanlab.viz": 5, "groanlab.campaign": 5,
    "groanlab.cli": 6, "groanlab.demo": 6, "groanlab.examples": 6, "groanlab.reference": 6,
    "groanlab.__main__": 6,
}


def layer_of(module: str) -> int:
    best = max((p for p in LAYERS if module == p or module.startswith(p + ".")), key=len,
               default=None)
    assert best is not None, f"{module} is in no layer: add it to LAYERS and the docs"
    return LAYERS[best]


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
            found.append((mod, node.lineno))
    return [(m, ln) for m, ln in found if m.startswith("groanlab.")]


def test_every_module_respects_the_layers():
    bad = []
    for path in sorted(PKG.rglob("*.py")):
        here = module_name(path)
        if here == "groanlab":
            continue  # the lazy re-export table names every layer by string only
        mine = layer_of(here)
        for mod, lineno in imports_of(path):
            if layer_of(mod) > mine:
                bad.append(f"{path.relative_to(PKG.parent)}:{lineno} imports {mod}")
    assert not bad, "layering violations:\n" + "\n".join(bad)


def test_package_init_imports_nothing_heavy():
    tree = ast.parse((PKG / "__init__.py").read_text(encoding="utf-8"))
    top_imports = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
    names = {a.name for n in top_imports for a in n.names}
    assert names <= {"annotations", "importlib", "importlib.metadata", "Any", "kernel_cache"}, names
