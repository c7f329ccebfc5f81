"""Every function of the engine stays readable: at most 120 lines and 15 parameters."""

from __future__ import annotations

import ast
from pathlib import Path

import groanlab.engine

ENGINE = Path(groanlab.engine.__file__).parent
MAX_LINES, MAX_PARAMETERS = 120, 15


def _functions():
    for path in sorted(ENGINE.glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield path.name, node


def _parameters(node) -> int:
    a = node.args
    return (len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs) + (a.vararg is not None)
            + (a.kwarg is not None))


def test_no_engine_function_is_over_120_lines_or_15_parameters():
    found = list(_functions())
    assert len(found) > 50  # the walk saw the engine's modules
    too_long = [(f, n.name, n.end_lineno - n.lineno + 1) for f, n in found
                if n.end_lineno - n.lineno + 1 > MAX_LINES]
    too_many = [(f, n.name, _parameters(n)) for f, n in found if _parameters(n) > MAX_PARAMETERS]
    assert not too_long, too_long
    assert not too_many, too_many


def test_the_check_counts_what_it_claims():
    tree = ast.parse("def f(a, /, b, *c, d, **e):\n    pass\n")
    (node,) = tree.body
    assert _parameters(node) == 5
    assert node.end_lineno - node.lineno + 1 == 2
