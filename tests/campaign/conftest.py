"""A small campaign from the independent test bench, written once per test session."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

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


def truth_of(folder: Path) -> dict:
    return json.loads((folder / "campaign_truth.json").read_text(encoding="utf-8"))


__all__ = ["BROKEN_NAME", "PATTERN", "truth_of"]
