"""``groanlab campaign --scheduler tcp://...`` on a real Dask LocalCluster on 127.0.0.1."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest

from .conftest import PATTERN, run_cli

NAMES = ["forward/p15_T20_run1.csv", "forward/p5_T20_run2.mcap", "reverse/p15_T20_run3.mat",
         "forward/p15_T20_run9.csv"]


@pytest.mark.system
def test_a_dask_cluster_gives_the_rows_local_processes_give(small_campaign, tmp_path):
    distributed = pytest.importorskip("distributed")
    listing = tmp_path / "stops.txt"
    listing.write_text("\n".join(str(small_campaign / n) for n in NAMES) + "\n",
                       encoding="utf-8")
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        code, text, err = run_cli("campaign", "--list", listing, "--pattern", PATTERN,
                                  "-o", out, "--scheduler", cluster.scheduler_address,
                                  "--json")
    summary = json.loads(text)
    assert code == 2 and summary["n_analysed"] == 4 and summary["n_error"] == 1, err
    code, _, err = run_cli("campaign", "--list", listing, "--pattern", PATTERN,
                           "-o", tmp_path / "local", "--workers", "2")
    assert code == 2, err
    local = {r["path"]: r for r in pq.read_table(tmp_path / "local" / "recordings.parquet")
             .to_pylist()}
    assert len(local) == 4
    for row in pq.read_table(out / "recordings.parquet").to_pylist():
        mine = local[row["path"]]
        for key in ("groan", "groan_confidence", "stick_slip_frequency_hz",
                    "level_rms_m_s2", "content_hash", "pressure", "direction", "error"):
            assert row[key] == mine[key], (row["path"], key)


def test_an_unreachable_scheduler_is_one_error_line(small_campaign, tmp_path):
    code, _, err = run_cli("campaign", small_campaign / "forward", "-o", tmp_path / "o",
                           "--scheduler", "tcp://127.0.0.1:9")
    assert code == 2 and err.strip().splitlines()[-1].startswith("error: cannot connect")
