"""The whole package stays readable: small functions, one meaning per public class name."""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import groanlab

PKG = Path(groanlab.__file__).parent
MAX_LINES, MAX_PARAMETERS = 120, 15


def _trees():
    for path in sorted(PKG.rglob("*.py")):
        yield path.relative_to(PKG.parent), ast.parse(path.read_bytes(), filename=str(path))


def _signature_size(args: ast.arguments) -> int:
    named = args.posonlyargs + args.args + args.kwonlyargs
    return len(named) + sum(extra is not None for extra in (args.vararg, args.kwarg))


def test_no_function_is_over_120_lines_or_15_parameters():
    oversized, n_functions = [], 0
    for path, tree in _trees():
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n_functions += 1
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_LINES or _signature_size(node.args) > MAX_PARAMETERS:
                    oversized.append(f"{path}:{node.lineno} {node.name}: {lines} lines, "
                                     f"{_signature_size(node.args)} parameters")
    assert n_functions > 500  # the walk saw the package
    assert not oversized, "\n".join(oversized)


def test_each_public_class_name_is_defined_once():
    where = defaultdict(list)
    for path, tree in _trees():
        for node in tree.body:
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                where[node.name].append(f"{path}:{node.lineno}")
    twice = {name: places for name, places in where.items() if len(places) > 1}
    assert not twice, twice


def test_the_size_check_counts_what_it_claims():
    (node,) = ast.parse("def f(a, /, b, *c, d, **e):\n    pass\n").body
    assert _signature_size(node.args) == 5
    assert node.end_lineno - node.lineno + 1 == 2
