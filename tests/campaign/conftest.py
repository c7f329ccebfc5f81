"""A small campaign from the independent test bench, written once per test session."""

from __future__ import annotations

import contextlib
import io
import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest

from groanlab.cli import main
from groanlab.testbench.campaign import PATTERN, campaign_cells, write_campaign

#: A broken file added to the small campaign: prose, no numbers.
BROKEN_NAME = "forward/p15_T20_run9.csv"


@pytest.fixture(scope="session")
def small_campaign(tmp_path_factory) -> Path:
    """2 directions x 2 pressures (5 bar: no groan, 15 bar: groan) x 20 °C x 3 repeats
    (CSV, MCAP, MAT) and one broken CSV: 13 files."""
    folder = tmp_path_factory.mktemp("campaign") / "recordings"
    cells = [c for c in campaign_cells() if c.pressure_bar in (5, 15) and c.temperature_c == 20]
    write_campaign(folder, cells, repeats=3, duration_s=0.6, workers=2, progress=None)
    (folder / BROKEN_NAME).write_text("the logger crashed here\n", encoding="utf-8")
    return folder


@pytest.fixture()
def campaign_copy(small_campaign, tmp_path) -> Path:
    """A copy of the small campaign that a test may change."""
    target = tmp_path / "recordings"
    shutil.copytree(small_campaign, target)
    return target


@dataclass(frozen=True)
class Run:
    """One ``groanlab campaign ... --json`` run: exit code, summary, stderr, store."""

    code: int
    summary: dict
    err: str
    out: Path


def run_cli(*argv) -> tuple[int, str, str]:
    """``groanlab ARGV``: exit code, stdout, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="session")
def small_store(small_campaign, tmp_path_factory) -> Run:
    """The small campaign analysed once with per-recording reports and .rrd files."""
    out = tmp_path_factory.mktemp("store") / "out"
    code, text, err = run_cli("campaign", small_campaign, "--pattern", PATTERN, "-o", out,
                              "--report", "--rrd", "--json", "--workers", "2")
    assert text, f"exit {code}: {err[-2000:]}"
    return Run(code, json.loads(text), err, out)


def truth_of(folder: Path) -> dict:
    return json.loads((folder / "campaign_truth.json").read_text(encoding="utf-8"))


__all__ = ["BROKEN_NAME", "PATTERN", "truth_of"]
