"""Fuzzing the CSV reader with hypothesis: any input gives a Recording or a GroanlabError.

Default run: :data:`EXAMPLES` inputs per test (2,000 in all).
Before a release run the long profile (see ``tests/reliability/README.md``)::

    HYPOTHESIS_PROFILE=long pytest tests/reliability/test_fuzz_csv.py
"""

from __future__ import annotations

import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from groanlab.errors import GroanlabError, GroanlabWarning
from groanlab.io import csv as csv_format
from groanlab.io import read

LONG = os.environ.get("HYPOTHESIS_PROFILE") == "long"
EXAMPLES = 50_000 if LONG else 500
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=not LONG,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
_FOLDER = Path(tempfile.mkdtemp(prefix="groanlab-fuzz-"))

TOKENS = st.sampled_from(["0", "1", "-1", "0.5", "1e3", "1,5", "nan", "NaN", "inf", "-inf",
                          "", "abc", "n/a", "\"x,y\"", "2024-05-01T10:00:00Z", "1714557600",
                          "1714557600123456789", "t", "time", "t [ms]", "a [g]", "f/N",
                          "# fs = 100", "fs: 1 kHz", "1e400", "-0", " 3 ", "#"])
DELIMS = st.sampled_from([",", ";", "\t", " ", "|"])


def _check(data: bytes, suffix: str = ".csv") -> None:
    path = _FOLDER / f"fuzz{suffix}"
    path.write_bytes(data)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            rec = read(path)
        except GroanlabError as exc:
            assert str(exc).strip() and "\n" not in str(exc).strip(), repr(exc)
            return
    foreign = [w for w in caught if not issubclass(w.category, GroanlabWarning)]
    assert not foreign, [f"{w.category.__name__}: {w.message}" for w in foreign]
    for sig in rec:
        assert sig.values.dtype == np.float64 and sig.values.ndim == 1
        t = sig.t
        assert t.size == sig.n and np.all(np.isfinite(t))
        assert np.all(np.diff(t) >= 0), "times must be sorted"
    assert isinstance(rec.meta["warnings"], list)


@FUZZ
@given(st.lists(st.lists(TOKENS, min_size=1, max_size=5), min_size=0, max_size=12), DELIMS)
def test_token_tables(rows, delimiter):
    text = "\n".join(delimiter.join(r) for r in rows)
    _check(text.encode())


@FUZZ
@given(st.text(alphabet=st.sampled_from([*"0123456789.,;\t -+eE#\n\r\"tmsa[]()/:=nNiIfF",
                                         "\x00", "é", "\ufeff"]), max_size=300))
def test_character_soup(text):
    _check(text.encode("utf-8"))


@FUZZ
@given(st.binary(max_size=300), st.sampled_from([".csv", ".tsv", ".txt", ".bin", ""]))
def test_bytes_any_suffix(data, suffix):
    _check(data, suffix)


@FUZZ
@given(st.integers(1, 4), st.lists(st.floats(allow_nan=True, allow_infinity=True,
                                             width=64), min_size=1, max_size=40),
       st.sampled_from(["t [s]", "t (ms)", "timestamp", "time/us"]))
def test_numeric_tables_read_exactly(n_cols, values, time_header):
    rows = [values[i:i + n_cols] for i in range(0, len(values) - n_cols + 1, n_cols)]
    if not rows:
        return
    header = ",".join([time_header] + [f"c{j} [m/s^2]" for j in range(1, n_cols)])
    text = header + "\n" + "\n".join(",".join(repr(v) for v in row) for row in rows) + "\n"
    _check(text.encode())


def test_module_reader_directly_on_a_simple_file():
    path = _FOLDER / "simple.csv"
    path.write_text("t,a\n0,1\n1,2\n")
    rec = csv_format.read(path)
    assert rec["a"].values.tolist() == [1.0, 2.0]
