"""The full bench campaign (200 recordings): the occurrence map against the generator's truth.

2 directions x 5 pressures x 4 temperatures x 5 repeats, CSV/MCAP/MAT, a quarter of the
cells without groan, 2 broken files, SNR 30-40 dB (groanlab.testbench.campaign).
"""

from __future__ import annotations

import csv
import json

import pytest

from groanlab.testbench.campaign import BROKEN, NO_GROAN, PATTERN, write_campaign

from .conftest import run_cli

pytestmark = pytest.mark.slow


def test_occurrence_map_matches_the_truth_in_every_cell(tmp_path):
    folder = tmp_path / "recordings"
    truth = json.loads(write_campaign(folder, workers=2, progress=None).read_text())
    recordings = truth["recordings"]
    assert len(recordings) == 200 and sum(r["broken"] for r in recordings) == 2
    assert sum(not c["groan"] for c in truth["cells"]) == len(NO_GROAN) == 10
    assert {r["format"] for r in recordings} == {"csv", "mcap", "mat"}
    assert min(r["snr_db"] for r in recordings) >= 30.0
    out = tmp_path / "store"
    code, text, err = run_cli("campaign", folder, "--pattern", PATTERN, "-o", out, "--json",
                              "--workers", "2")
    summary = json.loads(text)
    assert code == 2, err
    broken = {f"{d}/p{p}_T{t}_run{n}" for d, p, t, n in BROKEN}
    assert {e["path"].rsplit(".", 1)[0] for e in summary["errors"]} == broken
    with open(out / "occurrence.csv", encoding="utf-8") as fh:
        fh.readline()
        cells = list(csv.DictReader(fh))
    assert len(cells) == 40
    wrong = []
    for cell in cells:
        key = (cell["direction"], int(cell["pressure"]), int(cell["temperature"]))
        expected = 0.0 if key in NO_GROAN else 1.0
        n = int(cell["n"])
        assert n == 5 - sum(1 for b in BROKEN if b[:3] == key)
        if float(cell["groan_rate"]) != expected:
            wrong.append((key, cell["n_groan"], n))
    assert not wrong, f"cells whose groan rate differs from the truth: {wrong}"
