"""``groanlab demo`` end to end, and the example recordings' regeneration recipe."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import groanlab as gl
from groanlab.app import demo
from groanlab.app.examples import SPECS, write_examples
from groanlab.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_demo_writes_reports_rrd_and_index(tmp_path, capsys):
    out = tmp_path / "demo"
    code = main(["demo", "--out", str(out), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["exit_code"] == 0
    assert [s["exit_code"] for s in summary["steps"]] == [0] * len(summary["steps"])
    for spec in SPECS:
        name = Path(spec).stem
        result = json.loads((out / name / "results.json").read_text())
        assert result["verdict"] == "pass", name
        assert (out / name / "report.html").stat().st_size > 10_000
        assert (out / name / "junit.xml").is_file()
        assert (out / f"{name}.rrd").stat().st_size > 0
    index = (out / "index.html").read_text()
    for spec in SPECS:
        assert f"{Path(spec).stem}/report.html" in index
    verbs = [s["command"].split()[1] for s in summary["steps"]]
    # measurements first, the validations (the engine's kernel) last
    assert verbs == ["inspect", "analyze", "analyze", "campaign"] + ["validate"] * len(SPECS)
    colas = summary["steps"][2]["result"]
    assert colas["stick_slip_frequency_hz"] == pytest.approx(1.42, abs=0.05)
    campaign = summary["steps"][3]["result"]
    assert campaign["n_recordings"] == 8 and campaign["n_error"] == 0
    truth = json.loads((out / "campaign" / "recordings" / "campaign_truth.json").read_text())
    assert campaign["n_groan"] == sum(r["groan"] for r in truth["recordings"]) == 4
    assert (out / "campaign" / "store" / "overview.html").stat().st_size > 10_000
    assert summary["outputs"]["campaign"] == str(out / "campaign" / "store" / "overview.html")


def test_demo_human_output_says_where_everything_went(tmp_path, capsys):
    summary = {"out": "o", "steps": [{"command": "groanlab x", "exit_code": 0}],
               "outputs": {"rrd": ["o/a.rrd"], "reports": ["o/a/report.html"],
                           "index": "o/index.html"}}
    text = demo.where_it_went(summary)
    assert "o/index.html" in text and "rerun FILE.rrd" in text and "o/a.rrd" in text
    assert "every step succeeded" in text


def test_demo_refuses_a_file_as_output_folder(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["demo", "--out", str(target)]) == 2
    assert capsys.readouterr().err.startswith("error: --out")


def test_demo_output_folder_that_cannot_be_made_is_a_one_line_error(tmp_path, capsys):
    parent = tmp_path / "file"
    parent.write_text("x")  # a folder under a file: NotADirectoryError from mkdir
    assert main(["demo", "--out", str(parent / "sub")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --out") and "cannot create the folder" in err


def test_bundled_rig_recordings_are_what_the_recipe_makes(tmp_path):
    """recordings/make_recordings.py regenerates the shipped files sample for sample."""
    write_examples(tmp_path)
    for name in ("rig_caliper_disc.csv", "rig_caliper_disc_imu.mcap",
                 "rig_caliper_disc_batched.mcap"):
        shipped, fresh = gl.read(ROOT / "recordings" / name), gl.read(tmp_path / name)
        assert shipped.names == fresh.names, name
        for a, b in zip(shipped, fresh):
            np.testing.assert_allclose(a.values, b.values, rtol=1e-12, atol=0, err_msg=name)
            np.testing.assert_allclose(a.t, b.t, rtol=0, atol=1e-9)
    for spec in SPECS:
        assert (tmp_path / spec).read_text() == (ROOT / "recordings" / spec).read_text()


def test_bundled_rig_recordings_come_from_the_test_bench_not_the_engine():
    """The recipe imports neither the engine nor its sensor view: the demo validates the
    engine against recordings it did not make."""
    import ast
    import inspect

    from groanlab.app import examples
    tree = ast.parse(inspect.getsource(examples))
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert "groanlab.testbench" in imported
    assert not any(m.startswith(("groanlab.engine", "groanlab.validate", "groanlab.models"))
                   for m in imported if m)
    rec = examples.rig_recording()
    assert rec.meta["made_by"] == "groanlab.testbench" and rec.meta["synthetic"] is True
