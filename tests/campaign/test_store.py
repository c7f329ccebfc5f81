"""The results store: documented columns, schema version, groanlab's mark, refusals."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from groanlab._util.output_marks import is_groanlab_output
from groanlab.campaign.store import (
    EPISODE_COLUMNS,
    RECORDING_COLUMNS,
    SCHEMA_VERSION,
    read_store,
    write_store,
)
from groanlab.errors import GroanlabError

DOC = Path(__file__).resolve().parents[2] / "docs" / "campaign.md"


def test_every_column_is_documented():
    text = DOC.read_text(encoding="utf-8")
    for name in (*RECORDING_COLUMNS, *EPISODE_COLUMNS):
        assert f"| `{name}` |" in text, name


def test_store_round_trip_with_conditions_and_mark(tmp_path):
    rows = [{"path": "a.csv", "groan": True, "pressure": 5, "operator": "anna",
             "warnings": ["w"]},
            {"path": "b.csv", "groan": None, "pressure": 7.5, "operator": None,
             "error": "b.csv: broken", "warnings": []}]
    files = write_store(tmp_path, rows, [{"path": "a.csv", "episode_index": 0,
                                          "start_s": 0.1, "end_s": 0.5, "n_cycles": 9}])
    table = pq.read_table(files["recordings"])
    assert table.schema.field("pressure").type == pa.float64()
    assert table.schema.field("operator").type == pa.string()
    assert table.schema.field("groan").type == pa.bool_()
    assert table.column("schema_version").to_pylist() == [SCHEMA_VERSION] * 2
    got, episodes = read_store(tmp_path)
    assert [r["pressure"] for r in got] == [5.0, 7.5] and episodes[0]["n_cycles"] == 9
    assert all(is_groanlab_output(p) for p in files.values())
    other = tmp_path / "other.parquet"
    pq.write_table(pa.table({"x": [1]}), other)
    assert not is_groanlab_output(other)


def test_a_store_of_another_version_is_refused(tmp_path):
    table = pa.table({"x": [1]}).replace_schema_metadata({"schema_version": "0"})
    pq.write_table(table, tmp_path / "recordings.parquet")
    with pytest.raises(GroanlabError, match="schema version 0"):
        read_store(tmp_path)
