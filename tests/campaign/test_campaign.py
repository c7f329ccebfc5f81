"""``groanlab campaign`` end to end on a small bench campaign: store, query, resume, exits."""

from __future__ import annotations

import json
import os
import time

import pyarrow.parquet as pq

from groanlab.cli import main
from groanlab.io import read, write

from .conftest import BROKEN_NAME, PATTERN, truth_of


def _campaign(capsys, *argv) -> tuple[int, dict]:
    code = main(["campaign", *map(str, argv), "--json", "--workers", "2"])
    captured = capsys.readouterr()
    assert captured.out, f"exit {code}: {captured.err[-2000:]}"
    return code, json.loads(captured.out), captured.err


def test_store_rows_conditions_errors_and_query(small_campaign, small_store, capsys):
    code, summary, err, out = small_store.code, small_store.summary, small_store.err, \
        small_store.out
    assert code == 2  # one recording could not be analysed: bad input, store written anyway
    assert f"error: 1 of 13 recordings could not be analysed (first: {BROKEN_NAME}" in err
    assert "warning: forward/p5_T20_run1.csv: " in err  # warnings carry their file
    assert summary["n_recordings"] == 13 and summary["n_analysed"] == 13
    assert [e["path"] for e in summary["errors"]] == [BROKEN_NAME]
    table = pq.read_table(out / "recordings.parquet")
    assert table.schema.metadata[b"schema_version"] == b"1"
    rows = {r["path"]: r for r in table.to_pylist()}
    broken = rows.pop(BROKEN_NAME)
    assert broken["error"] and broken["groan"] is None and broken["content_hash"]
    truth = {r["path"]: r for r in truth_of(small_campaign)["recordings"]}
    assert set(rows) == set(truth)
    for name, row in rows.items():
        t = truth[name]
        assert row["error"] is None and row["schema_version"] == 1 and row["verdict"] is None
        assert (out / row["report"]).is_file() and (out / row["rrd"]).stat().st_size > 0
        assert (row["direction"], row["pressure"], row["temperature"], row["n"]) == \
            (t["direction"], t["pressure"], t["temperature"], t["n"])
        assert row["pressure_source"] == "pattern" and row["direction_source"] == "pattern"
        assert row["groan"] == t["groan"], name
        if t["format"] != "mat":  # MAT files carry no units: no channel conditions
            assert abs(row["brake_pressure_pa"] - t["pressure"] * 1e5) < 1e3
            assert abs(row["disc_temperature_k"] - (t["temperature"] + 273.15)) < 0.1
            assert row["brake_pressure_pa_source"] == "channels"
            assert (row["wheel_speed_rad_s"] > 0) == (t["direction"] == "forward")
        if t["groan"]:
            assert abs(row["stick_slip_frequency_hz"] / t["stick_slip_frequency_hz"] - 1) < 0.01
    episodes = pq.read_table(out / "episodes.parquet").to_pylist()
    assert {e["path"] for e in episodes} == {n for n, r in rows.items() if r["groan"]}
    assert all(rows[e["path"]]["n_episodes"] > e["episode_index"] for e in episodes)

    code, result, _ = _campaign(capsys, out, "--query",
                                "SELECT direction, pressure, avg(groan::INT) AS rate, count(*) "
                                "AS n FROM recordings WHERE error IS NULL GROUP BY ALL "
                                "ORDER BY ALL")
    assert code == 0
    assert [(r["direction"], r["pressure"], r["rate"], r["n"]) for r in result["rows"]] == [
        ("forward", 5, 0.0, 3), ("forward", 15, 1.0, 3),
        ("reverse", 5, 0.0, 3), ("reverse", 15, 1.0, 3)]
    assert main(["campaign", str(out), "--query", "SELECT nope FROM recordings"]) == 2
    assert "error: --query: " in capsys.readouterr().err


def _change_samples(path):
    rec = read(path)
    pad = rec.by_role("pad_accel")
    changed = rec.replace([s.derive(s.values * 1.01, "scaled") if s.name == pad.name else s
                           for s in rec])
    os.remove(path)
    if path.suffix == ".mcap":
        write(changed, path, schema="batched")
    else:
        write(changed, path)


def test_only_changed_recordings_are_analysed_again(campaign_copy, tmp_path, capsys):
    out = tmp_path / "out"
    _campaign(capsys, campaign_copy, "--pattern", PATTERN, "-o", out)
    before = {r["path"]: r for r in pq.read_table(out / "recordings.parquet").to_pylist()}
    changed = ["forward/p15_T20_run1.csv", "reverse/p5_T20_run2.mcap",
               "reverse/p15_T20_run1.csv"]
    touched = ["forward/p5_T20_run1.csv", "forward/p15_T20_run3.mat",
               "reverse/p15_T20_run2.mcap"]
    for name in changed:
        _change_samples(campaign_copy / name)
    later = time.time() + 60
    for name in touched:
        os.utime(campaign_copy / name, (later, later))
    (campaign_copy / "reverse/p5_T20_run3.mat").unlink()
    time.sleep(1.1)  # analysed_at has a resolution of one second
    code, summary, _ = _campaign(capsys, campaign_copy, "--pattern", PATTERN, "-o", out)
    assert sorted(summary["analysed"]) == sorted(changed)  # the broken file: unchanged bytes
    assert summary["removed"] == ["reverse/p5_T20_run3.mat"]
    assert summary["n_unchanged"] == 13 - 3 - 1 and code == 2
    after = {r["path"]: r for r in pq.read_table(out / "recordings.parquet").to_pylist()}
    assert set(after) == set(before) - {"reverse/p5_T20_run3.mat"}
    for name, row in after.items():
        same = name not in changed
        assert (row["analysed_at"] == before[name]["analysed_at"]) == same, name
        assert (row["content_hash"] == before[name]["content_hash"]) == same, name
    level = [r["forward/p15_T20_run1.csv"]["level_rms_m_s2"] for r in (before, after)]
    assert abs(level[1] / level[0] - 1.01) < 1e-3  # the new samples were analysed
    (campaign_copy / BROKEN_NAME).unlink()
    code, summary, _ = _campaign(capsys, campaign_copy, "--pattern", PATTERN, "-o", out)
    assert code == 0 and summary["n_analysed"] == 0 and summary["n_error"] == 0


def test_bad_input_is_one_error_line(tmp_path, capsys):
    assert main(["campaign", str(tmp_path / "nowhere"), "-o", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.startswith("error: ")
    (tmp_path / "empty").mkdir()
    assert main(["campaign", str(tmp_path / "empty"), "-o", str(tmp_path / "o")]) == 2
    assert "no recordings found" in capsys.readouterr().err
    assert main(["campaign", str(tmp_path), "--pattern", "{groan}", "-o",
                 str(tmp_path / "o")]) == 2
    assert main(["campaign", str(tmp_path / "empty"), "--query", "SELECT 1"]) == 2
    assert "no campaign store" in capsys.readouterr().err
