"""Legal CSVs whose preamble or header is longer than the first 64 KiB read (issue 18, 8).

Inputs are generated here (each a few hundred KB): a comment block of 100 KB, a header
of 20,000 columns, a channel name of 100,000 characters, and a free-text preamble of
3,000 lines. Each must read with every sample, no "no data lines" error.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest

import groanlab
from groanlab.cli import main
from groanlab.io.csv.layout import HEAD_BYTES


def _rows(n_rows: int, n_cols: int) -> str:
    return "".join(",".join([f"{k / 1000:.3f}"] + [f"{(k + j) % 9}" for j in range(n_cols)])
                   + "\n" for k in range(n_rows))


def _read(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return groanlab.read(path)


def test_long_comment_block(tmp_path):
    path = tmp_path / "comments.csv"
    block = "".join(f"# note {i}: {'x' * 80}\n" for i in range(1200))
    path.write_text(block + "# fs = 1000\nt [s],a,b\n" + _rows(50, 2))
    assert len(block) > HEAD_BYTES
    rec = _read(path)
    assert rec.names == ["a", "b"] and rec["a"].n == 50
    assert rec["a"].fs == pytest.approx(1000.0)


def test_twenty_thousand_columns(tmp_path):
    n_cols = 20_000
    path = tmp_path / "wide.csv"
    header = "t [s]," + ",".join(f"channel {j:05d}" for j in range(n_cols)) + "\n"
    path.write_text(header + _rows(30, n_cols))
    assert len(header) > HEAD_BYTES
    start = time.perf_counter()
    rec = _read(path)
    elapsed = time.perf_counter() - start
    assert len(rec) == n_cols and rec["channel 19999"].n == 30
    np.testing.assert_array_equal(rec["channel 00003"].values, [(k + 3) % 9 for k in range(30)])
    assert elapsed < 120  # measured 8.9 s on the shared 2-core machine (load average 10)


def test_hundred_thousand_character_name(tmp_path, capsys):
    name = "n" * 100_000
    path = tmp_path / "long_name.csv"
    path.write_text(f"t [s],{name},b\n" + _rows(40, 2))
    rec = _read(path)
    assert rec.names == [name, "b"] and rec[name].n == 40
    assert main(["inspect", str(path), "--json"]) == 0
    assert name in capsys.readouterr().out


def test_long_free_text_preamble(tmp_path):
    path = tmp_path / "text.csv"
    text = "".join(f"Operator remark line {i} without any numbers here at all\n"
                   for i in range(3000))
    path.write_text(text + "t [s];a\n" + "".join(f"{k / 100:.2f};{k}\n" for k in range(60)))
    assert len(text) > HEAD_BYTES
    rec = _read(path)
    assert rec.names == ["a"] and rec["a"].n == 60
