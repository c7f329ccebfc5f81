"""CSV/TSV reader and writer: layouts, units, time bases, problems, round trip."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import groanlab
from groanlab._util.units import STANDARD_GRAVITY
from groanlab.errors import (
    ChannelError,
    DataQualityWarning,
    FormatError,
    GroanlabError,
    RecoveryWarning,
)
from groanlab.io import csv as csv_format
from groanlab.io.csv.layout import split_unit
from groanlab.recording import Recording, Signal


def _write(tmp_path, text, name="rec.csv", encoding="utf-8"):
    path = tmp_path / name
    path.write_bytes(text.encode(encoding))
    return path


def _read_quiet(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return groanlab.read(path, **kw)


@pytest.mark.parametrize("header, name, unit", [
    ("Pad accel X [m/s^2]", "Pad accel X", "m/s^2"),
    ("t (ms)", "t", "ms"),
    ("force/N", "force", "N"),
    ("accel/m/s^2", "accel", "m/s^2"),
    ("/pad/imu:linear_acceleration.x", "/pad/imu:linear_acceleration.x", ""),
    ("plain", "plain", ""),
    ("Temp [degC]", "Temp", "degC"),
])
def test_split_unit(header, name, unit):
    assert split_unit(header) == (name, unit)


@pytest.mark.parametrize("delimiter", [",", ";", "\t", " ", "   "])
def test_delimiters_and_units_converted_to_si(tmp_path, delimiter):
    names = ["t[ms]", "pad[g]", "force/kN"] if delimiter.startswith(" ") else \
        ["t [ms]", "Pad accel X [g]", "force/kN"]
    rows = [delimiter.join(names)] + [delimiter.join(f"{v:g}" for v in (i * 0.5, i, 2 * i))
                                      for i in range(5)]
    path = _write(tmp_path, "\n".join(rows) + "\n")
    rec = groanlab.read(path)
    pad, force = list(rec)
    assert pad.unit == "m/s^2" and force.unit == "N"
    np.testing.assert_allclose(pad.values, np.arange(5) * STANDARD_GRAVITY)
    np.testing.assert_allclose(force.values, np.arange(5) * 2e3)
    # t in ms, 0.5 ms apart: 2 kHz
    assert pad.fs == pytest.approx(2000.0, rel=1e-12)
    assert rec.meta["format"] == "csv"


def test_header_kept_and_roles_guessed(tmp_path):
    path = _write(tmp_path, "t [s],Pad accel X [g],Disc accel [m/s^2]\n0,1,2\n0.1,2,3\n0.2,3,4\n")
    rec = groanlab.read(path)
    assert rec.names == ["Pad accel X", "Disc accel"]
    assert rec["Pad accel X"].meta["header"] == "Pad accel X [g]"
    assert rec["Pad accel X"].meta["raw_unit"] == "g"
    assert rec.roles == {"pad_accel": "Pad accel X", "disc_accel": "Disc accel"}


def test_decimal_commas_with_semicolons_and_preamble(tmp_path):
    text = ("Messdaten Prüfstand 3\nDatum: 2024-05-01\n# comment line\n"
            "Zeit [s];Kraft [N];Druck [bar]\n0,000;1,5;2,25\n0,001;2,5;3,25\n0,002;-3,5e1;4\n")
    path = _write(tmp_path, text, encoding="latin-1")
    rec = groanlab.read(path)
    np.testing.assert_allclose(rec["Kraft"].values, [1.5, 2.5, -35.0])
    np.testing.assert_allclose(rec["Druck"].values, [2.25e5, 3.25e5, 4e5])
    assert rec["Kraft"].fs == pytest.approx(1000.0)
    assert rec.meta["csv"]["decimal"] == ","
    assert rec.meta["preamble"]["datum"] == "2024-05-01"


def test_no_header_first_column_is_time(tmp_path):
    path = _write(tmp_path, "0.0 1 2\n0.5 3 4\n1.0 5 6\n")
    rec = groanlab.read(path)
    assert rec.names == ["column 2", "column 3"]
    assert rec["column 3"].fs == pytest.approx(2.0)
    assert rec.meta["csv"]["header"] is False


@pytest.mark.parametrize("line", ["# fs = 10000", "sample_rate: 10 kHz",
                                  "# Sampling rate = 1e4 Hz"])
def test_declared_rate_without_time_column(tmp_path, line):
    path = _write(tmp_path, f"{line}\nPad accel [g],b\n1,2\n3,4\n5,6\n")
    rec = groanlab.read(path)
    assert rec["Pad accel"].fs == 10000.0
    assert rec["Pad accel"].t0 == 0.0 and rec.duration == pytest.approx(2e-4)
    assert rec.meta["time_source"].startswith("declared sample rate (")


def test_rate_keyword_of_the_csv_module(tmp_path):
    path = _write(tmp_path, "a,b\n1,2\n3,4\n")
    rec = csv_format.read(path, fs=50.0)
    assert rec["a"].fs == 50.0


def test_no_time_and_no_rate_is_an_error(tmp_path):
    path = _write(tmp_path, "a,b\n1,2\n3,4\n")
    with pytest.raises(FormatError, match=r"rec\.csv: no time column .*# fs = 10000"):
        groanlab.read(path)


def test_bad_rate_and_bad_time_unit(tmp_path):
    with pytest.raises(FormatError, match="not a rate in Hz"):
        groanlab.read(_write(tmp_path, "# fs = fast\na\n1\n"))
    with pytest.raises(FormatError, match=r"time column 't \[kg\]'"):
        groanlab.read(_write(tmp_path, "t [kg],a\n1,2\n", name="u.csv"))


def test_iso_timestamps_give_start_ns(tmp_path):
    text = ("time,x\n2024-05-01T10:00:00Z,1\n2024-05-01T10:00:00.25Z,2\n"
            "2024-05-01T12:00:00.5+02:00,3\n")
    rec = groanlab.read(_write(tmp_path, text))
    assert rec.start_ns == 1714557600 * 10**9
    assert rec["x"].fs == pytest.approx(4.0)
    assert "ISO 8601" in rec.meta["time_source"]


def test_epoch_ns_keeps_nanoseconds(tmp_path):
    start = 1714557600123456789
    rows = "\n".join(f"{start + i * 100_000},{i}" for i in range(4))  # 10 kHz
    rec = groanlab.read(_write(tmp_path, f"timestamp,x\n{rows}\n"))
    assert rec.start_ns == start
    assert rec["x"].fs == pytest.approx(1e4, rel=1e-9)


def test_epoch_seconds_with_unit(tmp_path):
    rows = "\n".join(f"{1714557600 + i * 0.01:.2f},{i}" for i in range(4))
    rec = groanlab.read(_write(tmp_path, f"t [s],x\n{rows}\n"))
    assert rec.start_ns == 1714557600 * 10**9
    assert rec["x"].rate == pytest.approx(100.0, rel=1e-5)


def test_relative_time_shifted_to_zero(tmp_path):
    rec = groanlab.read(_write(tmp_path, "t,x\n5.0,1\n5.5,2\n6.0,3\n"))
    assert rec["x"].t0 == 0.0
    assert rec.meta["time_offset_s"] == 5.0


def test_ragged_row_skipped_with_line_number(tmp_path):
    path = _write(tmp_path, "t,a,b\n0,1,2\n1,2\n2,3,4\n3,4,5,6\n4,5,6\n")
    with pytest.warns(RecoveryWarning, match=r"skipped 2 row\(s\).*line\(s\) 3, 5"):
        rec = groanlab.read(path)
    np.testing.assert_array_equal(rec["a"].values, [1, 3, 5])
    assert any("skipped 2 row" in w for w in rec.meta["warnings"])
    with pytest.raises(FormatError, match=r"\(strict\)"):
        groanlab.read(path, strict=True)


def test_text_in_numeric_column_names_line_and_column(tmp_path):
    path = _write(tmp_path, "t,a,b\n0,1,2\n1,2,3\n2,oops,4\n")
    with pytest.raises(FormatError, match=r"rec\.csv:4: column 2 \('a'\): 'oops' is not a number"):
        groanlab.read(path)


def test_text_far_into_a_large_file_is_located(tmp_path):
    n = 300_000
    lines = [f"{i},{i % 7}" for i in range(n)]
    lines[250_000] = "250000,bad"
    path = _write(tmp_path, "t,a\n" + "\n".join(lines) + "\n")
    with pytest.raises(FormatError, match=r":250002: column 2 \('a'\): 'bad'"):
        groanlab.read(path)


def test_text_column_is_skipped(tmp_path):
    rec = groanlab.read(_write(tmp_path, "t,a,note\n0,1,ok\n1,2,fine\n"))
    assert rec.names == ["a"]


def test_nan_inf_runs_reported_and_kept(tmp_path):
    rows = ["t,a"] + [f"{i},{v}" for i, v in enumerate(
        ["1", "nan", "NaN", "", "5", "inf", "-inf", "8", "9", "10"])]
    with pytest.warns(DataQualityWarning) as record:
        rec = groanlab.read(_write(tmp_path, "\n".join(rows) + "\n"))
    text = " ".join(str(w.message) for w in record)
    assert "3 NaN sample(s), longest run 3 at t=1 s" in text
    assert "2 inf sample(s), longest run 2 at t=5 s" in text
    assert np.isnan(rec["a"].values).sum() == 3 and np.isinf(rec["a"].values).sum() == 2


def test_duplicates_and_gaps_reported_not_interpolated(tmp_path):
    t = [0, 1, 2, 2, 3, 4, 10, 11, 12]
    rows = "\n".join(f"{x},{i}" for i, x in enumerate(t))
    with pytest.warns(DataQualityWarning) as record:
        rec = groanlab.read(_write(tmp_path, f"t,a\n{rows}\n"))
    text = " ".join(str(w.message) for w in record)
    assert "1 duplicated timestamp(s), first at t=2 s" in text
    assert "1 gap(s) in time, longest 6 s after t=4 s" in text
    np.testing.assert_array_equal(rec["a"].t, t)
    assert rec["a"].n == len(t)


def test_locally_unsorted_time_is_sorted_with_warning(tmp_path):
    t = [0, 1, 3, 2, 4, 5]
    rows = "\n".join(f"{x},{10 * x}" for x in t)
    with pytest.warns(RecoveryWarning, match="1 sample\\(s\\) out of time order"):
        rec = groanlab.read(_write(tmp_path, f"t,a\n{rows}\n"))
    np.testing.assert_array_equal(rec["a"].values, [0, 10, 20, 30, 40, 50])
    assert rec["a"].fs == pytest.approx(1.0)


def test_time_reset_is_an_error_naming_the_line(tmp_path):
    t = list(range(20)) + list(range(5))
    rows = "\n".join(f"{x},{i}" for i, x in enumerate(t))
    with pytest.raises(GroanlabError, match=r"time goes back by 19 s at line 22"):
        groanlab.read(_write(tmp_path, f"t,a\n{rows}\n"))


def test_channels_and_window(tmp_path):
    rows = "\n".join(f"{i / 100},{i},{-i}" for i in range(101))
    path = _write(tmp_path, f"t,a,b\n{rows}\n")
    rec = groanlab.read(path, channels=["b"], t_from=0.25, t_to=0.5)
    assert rec.names == ["b"]
    np.testing.assert_array_equal(rec["b"].values, -np.arange(25, 51))
    with pytest.raises(ChannelError, match=r"no channel 'c' .*channels: a, b"):
        groanlab.read(path, channels=["c"])


def test_duplicate_names_renamed(tmp_path):
    with pytest.warns(DataQualityWarning, match="repeats the name 'a'"):
        rec = groanlab.read(_write(tmp_path, "t,a [g],a [m/s^2]\n0,1,2\n1,2,3\n"))
    assert rec.names == ["a", "a (column 3)"]


def test_binary_and_comment_only_files(tmp_path):
    with pytest.raises(FormatError):
        groanlab.read(_write(tmp_path, "\x00\x01\x02garbage", name="g.csv"))
    with pytest.raises(FormatError, match="no data lines"):
        groanlab.read(_write(tmp_path, "# only\n# comments\n", name="c.csv"))


def _rig_recording():
    fs = 5000.0
    n = 2000
    t = np.arange(n) / fs
    pad = Signal("Pad accel X", np.sin(2 * np.pi * 80 * t), "m/s^2", fs=fs,
                 meta={"role": "pad_accel"})
    force = Signal("friction, N \"quoted\"", 300 + np.cos(2 * np.pi * 80 * t), "N", fs=fs)
    return Recording([pad, force], {"start_ns": 1714557600123456789,
                                    "conditions": {"brake_pressure": 2e5}})


def test_write_read_round_trip_is_exact(tmp_path):
    rec = _rig_recording()
    path = groanlab.write(rec, tmp_path / "out.csv")
    assert path.read_text().startswith("# groanlab {")
    back = groanlab.read(path)
    assert back.names == rec.names
    assert back.start_ns == rec.start_ns
    assert back.meta["conditions"] == {"brake_pressure": 2e5}
    for a, b in zip(rec, back, strict=True):
        np.testing.assert_array_equal(a.values, b.values)
        assert b.fs == a.fs and b.unit == a.unit
    assert back["Pad accel X"].role == "pad_accel"
    info = json.loads(path.read_text().splitlines()[0][len("# groanlab "):])
    assert info["fs"] == 5000.0


def test_write_refuses_mixed_time_bases(tmp_path):
    a = Signal("a", np.zeros(10), fs=10.0)
    b = Signal("b", np.zeros(5), fs=5.0)
    with pytest.raises(GroanlabError, match="different time bases"):
        groanlab.write(Recording([a, b]), tmp_path / "x.csv")
    assert not (tmp_path / "x.csv").exists()


def test_write_non_uniform_round_trip(tmp_path):
    t = np.cumsum(np.r_[0.0, np.full(9, 0.01), 0.05, np.full(9, 0.01)])
    sig = Signal("a", np.arange(t.size, dtype=float), "m", time=t)
    with pytest.warns(DataQualityWarning, match="gap"):
        back = groanlab.read(groanlab.write(Recording([sig]), tmp_path / "n.csv"))
    np.testing.assert_array_equal(back["a"].t, t)


@pytest.mark.parametrize("text", [
    "t [ms],Pad accel X [g],force/kN\n0,1,2\n0.5,2,3\n1,3,4\n",
    "Zeit [s];Kraft [N]\n0,000;1,5\n0,001;2,5\n0,002;3,5\n",
    "0.0 1 2\n0.5 3 4\n1.0 5 6\n",
    "time,x\n2024-05-01T10:00:00Z,1\n2024-05-01T10:00:00.25Z,2\n,3\n2024-05-01T10:00:00.5Z,4\n",
    "timestamp,x\n1714557600123456789,1\n1714557600123556789,2\n1714557600123656789,3\n",
    "t,a,b\n0,1,2\n1,2,3,4\n2,3,4\n3,nan,inf\n",
])
def test_pandas_engine_agrees_with_pyarrow(tmp_path, text):
    path = _write(tmp_path, text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = csv_format.read(path)
        slow = csv_format.read(path, engine="pandas")
    assert fast.meta["csv"]["engine"] == "pyarrow" and slow.meta["csv"]["engine"] == "pandas"
    assert fast.names == slow.names and fast.start_ns == slow.start_ns
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(a.values, b.values)
        np.testing.assert_array_equal(a.t, b.t)
        assert a.unit == b.unit
    assert fast.meta["warnings"] == slow.meta["warnings"]


def test_pandas_engine_text_cell_and_unknown_engine(tmp_path):
    path = _write(tmp_path, "t,a\n0,1\n1,oops\n")
    with pytest.raises(FormatError, match="'oops' is not a number"):
        csv_format.read(path, engine="pandas")
    with pytest.raises(FormatError, match="engine must be one of"):
        csv_format.read(path, engine="polars")


def test_unterminated_quote_falls_back_to_pandas(tmp_path):
    path = _write(tmp_path, 't,a\n0,1\n1,2\n2,"3\n')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            rec = csv_format.read(path)
        except FormatError as exc:  # a one-line error is also an acceptable outcome
            assert "rec.csv" in str(exc) and "\n" not in str(exc)
            return
    assert rec.meta["csv"]["engine"] == "pandas"
    assert rec["a"].values[:2].tolist() == [1.0, 2.0]


def test_declared_start_time_in_preamble(tmp_path):
    rec = groanlab.read(_write(tmp_path, "# start = 2024-05-01T10:00:00.5Z\nt,a\n0,1\n1,2\n"))
    assert rec.start_ns == 1714557600500000000
    with pytest.warns(DataQualityWarning, match="start = 'button pressed' is not an ISO 8601"):
        rec = groanlab.read(_write(tmp_path, "start: button pressed\nt,a\n0,1\n1,2\n", "b.csv"))
    assert rec.start_ns is None


_NAME_CHARS = st.characters(codec="utf-8", exclude_categories=("Cc", "Cs", "Zl", "Zp"))


@settings(max_examples=40, deadline=None)
@given(names=st.lists(st.text(_NAME_CHARS, min_size=1, max_size=12).map(str.strip).filter(
           lambda s: s and not s.startswith(("#", "%", "//"))), min_size=1, max_size=4,
           unique=True),
       unit=st.sampled_from(["", "m/s^2", "N", "Pa", "rad/s", "1"]),
       values=st.lists(st.floats(-1e300, 1e300, allow_nan=False, width=64),
                       min_size=3, max_size=30))
def test_round_trip_property(tmp_path_factory, names, unit, values):
    v = np.asarray(values)
    sigs = [Signal(n, v * (k + 1), unit, fs=100.0) for k, n in enumerate(names)]
    path = tmp_path_factory.mktemp("rt") / "p.csv"
    groanlab.write(Recording(sigs, {"start_ns": 10**18}), path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataQualityWarning)  # constant/clipped values
        back = csv_format.read(path)
    assert back.names == names and back.start_ns == 10**18
    for a, b in zip(sigs, back, strict=True):
        np.testing.assert_array_equal(a.values, b.values)
        assert b.unit == a.unit and b.fs == 100.0


def test_units_on_their_own_row(tmp_path):
    text = "Time;Pad accel;Pressure\n[ms];[g];[bar]\n0;1,0;2\n1;2,0;3\n2;3,0;4\n"
    rec = groanlab.read(_write(tmp_path, text))
    assert rec.names == ["Pad accel", "Pressure"]
    np.testing.assert_allclose(rec["Pad accel"].values, np.array([1, 2, 3]) * STANDARD_GRAVITY)
    np.testing.assert_allclose(rec["Pressure"].values, [2e5, 3e5, 4e5])
    assert rec["Pad accel"].fs == pytest.approx(1000.0)
    assert rec["Pad accel"].meta["header"] == "Pad accel [g]"


def test_text_that_is_not_a_table_under_another_suffix_is_not_taken_for_csv(tmp_path):
    notes = tmp_path / "NOTES.md"
    notes.write_text("# Rig notes\n\nRun 3 had a loose sensor, see the log.\n"
                     "Pad 2, disc 1; 40 km/h, 3 bar.\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"not a recording groanlab can read \(suffix '.md'"):
        groanlab.read(notes)
    table = tmp_path / "run.dat"
    table.write_text("t [s],a [g]\n0.000,0.10\n0.001,0.20\n0.002,0.15\n", encoding="utf-8")
    with pytest.warns(RecoveryWarning, match="suffix '.dat' but the content is csv"):
        rec = groanlab.read(table)
    assert rec["a"].values.size == 3
    assert csv_format.sniff_content(b"1;2,5\n3;4,5\n") and not csv_format.sniff_content(b"a b\n")
