"""Real files from measurement software (tests/data/real-daq), read by ``groanlab inspect``.

The expected names, units and rates are those listed with the files (their source
projects' descriptions, tests/data/real-daq/README.md) and those the formats' own
libraries (npTDMS, asammdf, pyuff, lvm_read) report; the values are compared with the
libraries' reads sample for sample.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from daq_makers import DATA, REAL_DAQ

import groanlab
from groanlab.cli import main

#: file -> [(name, unit as read (SI), unit as written, samples, rate in Hz)] per channel.
EXPECTED = {
    "tdms/raw1.tdms": [(f"Layer Data/{n}", "V", "Volts", 2000, 50e3) for n in (
        "First  Channel", "Second Chan", "Third Chan", "Fourth Chan", "Fifth Chan",
        "Sixth Chan", "Seventh Cha")],
    "tdms/big_endian.tdms": [("Measured Data/Amplitude sweep", "", "", 3500, 1e3),
                             ("Measured Data/Phase sweep", "", "", 3500, 1e3)],
    "tdms/raw_timestamps.tdms": [("Untitled/Untitled", "", "", 128, 1e3)],
    "mf4/test_batch.mf4": [(n, "HBUNLOS", "HBUNLOS", 1051, 100.0) for n in (
        "BNXJPMAPAVZXPSX", "XMFJPKJRIVXIQNR", "JIYWKIEOINKVADJ")],
    "uff/Sample_UFF58_ascii.uff": [("Mic 01", "Pa", "Pa", 79292, 1 / 1.52588e-05)],
    "uff/Sample_UFF58b_bin.uff": [("Mic 01", "Pa", "Pa", 79292, 1 / 1.52588e-05)],
    "uff/binary8byte.uff": [("sine 5 Hz", "m/s^2", "g", 250, 100.0)],
    "uff/time-history-not-all-columns-filled.uff": [("1x", "m/s^2", "m/s²", 13, 20e3)],
    "lvm/short.lvm": [("Excitation (Trigger)", "N", "Newtons", 10, 25.6e3),
                      ("Response (Trigger)", "m/s^2", "m/s^2", 10, 25.6e3)],
    "lvm/no_decimal_separator.lvm": [(a, "m/s^2", "g", 4, 4e3) for a in ("ax", "ay", "az")],
}


def _inspect(path: Path, capsys) -> dict:
    assert main(["inspect", str(path), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_every_real_file_is_covered():
    files = {str(p.relative_to(REAL_DAQ)) for p in REAL_DAQ.rglob("*")
             if p.suffix in (".tdms", ".mf4", ".uff", ".lvm")}
    assert files == set(EXPECTED) | {"mf4/test_metadata.mf4", "lvm/with_comments.lvm"}
    for folder in ("tdms", "mf4", "uff", "lvm"):  # licences kept beside the data
        assert any((REAL_DAQ / folder / lic).is_file()
                   for lic in ("LICENSE", "COPYING", "COPYING.LESSER"))


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_inspect_names_units_rates(name, capsys):
    info = _inspect(REAL_DAQ / name, capsys)
    got = [(c["name"], c["unit"], c["unit_original"], c["samples"]) for c in info["channels"]]
    assert got == [e[:4] for e in EXPECTED[name]]
    for c, e in zip(info["channels"], EXPECTED[name], strict=True):
        assert c["uniform"] and c["rate_hz"] == pytest.approx(e[4], rel=1e-12)
    assert info["format"] == name.split("/")[0].replace("mf4", "mdf")
    # whole files, nothing recovered; a unit no library knows (asammdf's random test
    # names) is kept as written and said so
    assert [w for w in info["warnings"] if "groanlab can convert to SI" not in w] == []


def test_inspect_the_asam_conversion_test_file(capsys):
    info = _inspect(REAL_DAQ / "mf4/test_metadata.mf4", capsys)
    chans = info["channels"]
    assert len(chans) == 20  # 24 non-master channels, 4 of them texts (skipped)
    assert all(c["rate_hz"] == 1.0 and c["samples"] == 2 for c in chans)
    by_name = {c["name"]: c for c in chans}
    assert by_name["ASAM.M.SCALAR.UBYTE.HYPERBOLIC"]["unit_original"] == "km/h"
    assert by_name["ASAM.M.SCALAR.UBYTE.IDENTICAL.STATUS_STRING"]["unit"] == "m/s"
    assert by_name["ASAM.M.SCALAR.SLONG.IDENTICAL"]["unit"] == "s"  # from hours


def test_tdms_values_and_start_match_nptdms():
    from nptdms import TdmsFile

    path = REAL_DAQ / "tdms/raw1.tdms"
    rec = groanlab.read(path)
    theirs = TdmsFile.read(path)
    for ch in theirs["Layer Data"].channels():
        np.testing.assert_array_equal(rec[f"Layer Data/{ch.name}"].values, ch[:])
        assert rec[f"Layer Data/{ch.name}"].fs == 1 / ch.properties["wf_increment"]
    start = theirs["Layer Data"].channels()[0].properties["wf_start_time"]
    assert rec.start_ns // 1000 == start.astype("datetime64[us]").astype(np.int64)


def test_mdf_values_units_and_start_match_asammdf(recwarn):
    from asammdf import MDF

    path = REAL_DAQ / "mf4/test_metadata.mf4"
    rec = groanlab.read(path)
    with MDF(path) as mdf:
        speed = mdf.get("ASAM.M.SCALAR.UBYTE.HYPERBOLIC", raw=False)
        assert rec.start_ns == mdf.header.abs_time
    sig = rec["ASAM.M.SCALAR.UBYTE.HYPERBOLIC"]
    assert sig.meta["raw_unit"] == "km/h" and sig.unit == "m/s"
    np.testing.assert_allclose(sig.values, speed.samples / 3.6, rtol=1e-15)  # conversion applied
    # verbal (text) conversions are not numbers: skipped and listed
    assert "ASAM.M.SCALAR.UBYTE.VTAB_RANGE_NO_DEFAULT_VALUE" in rec.meta["skipped_channels"]


def test_uff_ascii_and_binary_agree_and_match_pyuff():
    import pyuff

    ascii_ = groanlab.read(REAL_DAQ / "uff/Sample_UFF58_ascii.uff")
    binary = groanlab.read(REAL_DAQ / "uff/Sample_UFF58b_bin.uff")
    theirs = pyuff.UFF(str(REAL_DAQ / "uff/Sample_UFF58b_bin.uff")).read_sets(0)
    np.testing.assert_array_equal(binary["Mic 01"].values, theirs["data"])
    np.testing.assert_allclose(ascii_["Mic 01"].values, binary["Mic 01"].values, atol=1e-6)
    g = groanlab.read(REAL_DAQ / "uff/binary8byte.uff")["sine 5 Hz"]
    raw = pyuff.UFF(str(REAL_DAQ / "uff/binary8byte.uff")).read_sets(0)["data"]
    np.testing.assert_array_equal(g.values, raw * 9.80665)  # g -> m/s^2


def test_ascii_uff_is_not_taken_for_csv(tmp_path):
    disguised = tmp_path / "export.txt"
    disguised.write_bytes((REAL_DAQ / "uff/time-history-not-all-columns-filled.uff").read_bytes())
    with pytest.warns(groanlab.RecoveryWarning, match="reading it as uff"):
        rec = groanlab.read(disguised)
    assert rec.meta["format"] == "uff" and rec.names == ["1x"]


@pytest.mark.parametrize("name", [*sorted(f for f in EXPECTED if f.startswith("lvm/")),
                                  "lvm/with_comments.lvm"])
def test_lvm_values_match_lvm_read(name, recwarn):
    import lvm_read

    rec = groanlab.read(REAL_DAQ / name)
    theirs = lvm_read.read(str(REAL_DAQ / name), read_from_pickle=False, dump_file=False)[0]
    cols = [n for n in theirs["Channel names"] if n not in ("X_Value", "Comment")]
    data = theirs["data"]
    y = [j for j, n in enumerate(theirs["Channel names"][:data.shape[1]])
         if n not in ("X_Value", "Comment")]
    assert len(rec.names) == len(cols)
    for sig, j in zip(rec, y, strict=True):
        factor, offset = {"g": (9.80665, 0.0), "MPa": (1e6, 0.0),
                          "°C": (1.0, 273.15)}.get(sig.meta["raw_unit"], (1.0, 0.0))
        np.testing.assert_allclose(sig.values, data[:, j] * factor + offset, rtol=1e-15)


def test_lvm_with_comments_keeps_names_units_and_x_column(recwarn):
    rec = groanlab.read(REAL_DAQ / "lvm/with_comments.lvm")
    assert rec.names == ["Pressão ABS. (MPa)", "Temperatura (°C)", "Volume (ml)"]
    assert [s.meta["raw_unit"] for s in rec] == ["MPa", "°C", "ml"]
    np.testing.assert_array_equal(rec.names and rec["Volume (ml)"].t[:3],
                                  [0.0, 0.328878, 1.208397])  # the X column, as logged


@pytest.mark.parametrize("name, message", [
    ("geometry_only.uff", "UFF datasets 151 (header), 164 (units), 15 (geometry), "
                          "82 (trace lines): no time history"),
    ("psd.uff", "UFF 58 function type 9 (PSD): not a time history"),
])
def test_uffs_without_time_history_are_refused_in_one_line(name, message, capsys):
    path = DATA / "uff" / name
    assert main(["inspect", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {path}: {message}"]


def test_importing_groanlab_io_loads_no_format_library():
    import subprocess
    import sys

    code = ("import sys, groanlab.io, groanlab.cli; "
            "print(sorted(m for m in ('nptdms', 'asammdf', 'pyuff', 'soundfile', 'h5py') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parents[2])
    assert out.stdout.strip() == "[]"
