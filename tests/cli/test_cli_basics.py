"""The command line: --help lists every verb and answers fast; usage errors exit 2."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from groanlab.cli import VERBS, build_parser, main


def test_every_verb_is_registered_and_has_a_module():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "verb")
    assert list(sub.choices) == list(VERBS)


def test_help_lists_every_verb_and_is_fast():
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "groanlab", "--help"], capture_output=True,
                         text=True, check=True)
    elapsed = time.perf_counter() - start
    for verb in VERBS:
        assert verb in out.stdout
    # Not a timing assertion on speed: --help must not import the heavy stack at all.
    probe = subprocess.run(
        [sys.executable, "-c",
         "import sys; from groanlab.cli import build_parser; build_parser(); "
         "heavy = [m for m in ('numpy', 'pandas', 'scipy', 'numba', 'rerun', 'matplotlib', "
         "'dask') if m in sys.modules]; print(','.join(heavy))"],
        capture_output=True, text=True, check=True)
    assert probe.stdout.strip() == "", f"--help imports {probe.stdout.strip()} ({elapsed:.2f} s)"


def test_every_verb_has_json_flag():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "verb")
    for verb, p in sub.choices.items():
        assert any("--json" in a.option_strings for a in p._actions), verb


def test_usage_error_is_one_line_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["no-such-verb"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
