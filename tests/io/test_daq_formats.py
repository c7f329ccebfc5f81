"""Format details of the TDMS, LVM, WAV and HDF5 readers, on files made by the formats'
own tools (npTDMS, h5py, soundfile) or written out by hand in the documented layout,
against values known in closed form."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import groanlab
from groanlab.errors import FormatError, GroanlabError, RecoveryWarning
from groanlab.recording import Recording, Signal


# ----------------------------------------------------------------------------- TDMS
def test_tdms_channels_without_waveform_take_their_group_time_channel(tmp_path):
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    t = np.array([0.0, 0.1, 0.2, 0.35, 0.5])
    force = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    path = tmp_path / "logger.tdms"
    with TdmsWriter(str(path)) as writer:
        writer.write_segment([RootObject(), GroupObject("slow"),
                              ChannelObject("slow", "Time", t),
                              ChannelObject("slow", "Force", force, {"unit_string": "kN"})])
    rec = groanlab.read(path)
    assert rec.names == ["slow/Force"]
    sig = rec["slow/Force"]
    np.testing.assert_array_equal(sig.t, t)
    np.testing.assert_array_equal(sig.values, force * 1e3)  # kN -> N
    assert sig.unit == "N" and sig.meta["raw_unit"] == "kN"


def test_tdms_start_offset_and_two_groups(tmp_path):
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    start = np.datetime64("2026-05-01T10:00:00.250", "ns")
    path = tmp_path / "two.tdms"
    with TdmsWriter(str(path)) as writer:
        writer.write_segment([
            RootObject(), GroupObject("fast"), GroupObject("slow"),
            ChannelObject("fast", "a", np.arange(100.0), {"wf_increment": 1e-3,
                                                          "wf_start_time": start}),
            ChannelObject("slow", "a", np.arange(10.0), {"wf_increment": 0.1,
                                                         "wf_start_time": start,
                                                         "wf_start_offset": 0.5})])
    rec = groanlab.read(path)
    assert rec.names == ["fast/a", "slow/a"]
    assert rec.start_ns == start.astype(np.int64)
    assert rec["fast/a"].fs == 1e3 and rec["fast/a"].t0 == 0.0
    assert rec["slow/a"].fs == 10.0 and rec["slow/a"].t0 == 0.5


# ----------------------------------------------------------------------------- LVM
_LVM_HEAD = ("LabVIEW Measurement{s}\nWriter_Version{s}2\nReader_Version{s}2\nSeparator{s}{sep}\n"
             "Decimal_Separator{s}{dec}\nMulti_Headings{s}No\nX_Columns{s}No\n"
             "Time_Pref{s}Absolute\nDate{s}2026/05/01\nTime{s}10:00:00{dec}0\n"
             "***End_of_Header***{s}\n\n")


def _segment(s: str, dec: str, start: str, values: list[float]) -> str:
    head = (f"Channels{s}1{s}\nSamples{s}{len(values)}{s}\nDate{s}2026/05/01{s}\n"
            f"Time{s}{start}{s}\nY_Unit_Label{s}bar{s}\nX_Dimension{s}Time{s}\n"
            f"X0{s}0{dec}0{s}\nDelta_X{s}0{dec}001{s}\n***End_of_Header***{s}\n"
            f"X_Value{s}Brake pressure{s}Comment\n")
    rows = "".join(f"{s}{str(v).replace('.', dec)}\n" for v in values)
    return head + rows + "\n"


@pytest.mark.parametrize("sep, s, dec", [("Tab", "\t", ","), ("Comma", ",", ".")])
def test_lvm_segments_continue_a_channel_at_their_own_start(tmp_path, sep, s, dec):
    first, second = [1.0, 1.5, 2.0, 2.5], [3.0, 3.25, 3.5]
    text = (_LVM_HEAD.format(s=s, sep=sep, dec=dec)
            + _segment(s, dec, f"10:00:00{dec}5", first)
            + _segment(s, dec, f"10:00:02{dec}5", second))
    path = tmp_path / "run.lvm"
    path.write_text(text, encoding="utf-8")
    with warnings.catch_warnings(record=True):  # the 2 s between segments is a gap
        warnings.simplefilter("always")
        rec = groanlab.read(path)
    sig = rec["Brake pressure"]
    np.testing.assert_array_equal(sig.values, np.array(first + second) * 1e5)  # bar -> Pa
    np.testing.assert_allclose(sig.t, [0, 0.001, 0.002, 0.003, 2.0, 2.001, 2.002], atol=1e-12)
    assert sig.unit == "Pa" and sig.meta["segments"] == 2
    assert rec.meta["lvm_start_local"] == "2026-05-01T10:00:00.500000"


# ----------------------------------------------------------------------------- WAV
def test_wav_24_bit_pcm_is_scaled_to_full_scale(tmp_path):
    import soundfile

    codes = np.array([0, 1, -1, 2**23 - 1, -(2**23), 4096] * 10, dtype=np.int32)
    path = tmp_path / "card24.wav"
    soundfile.write(str(path), codes << 8, 51200, subtype="PCM_24")  # int32 full scale
    sig = groanlab.read(path)["ch1"]
    np.testing.assert_array_equal(sig.values, codes / 2.0**23)
    assert sig.fs == 51200.0 and sig.unit == ""


def test_a_truncated_wav_is_read_up_to_the_cut_or_refused_with_strict(tmp_path):
    rec = Recording([Signal("mic", np.linspace(-0.5, 0.5, 1000), "Pa", fs=8000.0)])
    whole = groanlab.write(rec, tmp_path / "mic.wav").read_bytes()
    cut = tmp_path / "cut.wav"
    data = whole.index(b"data") + 8
    cut.write_bytes(whole[:data + 8 * 400 + 3])  # 400 float64 frames and part of one
    with pytest.warns(RecoveryWarning, match="truncated"):
        part = groanlab.read(cut)
    np.testing.assert_array_equal(part["ch1"].values, rec["mic"].values[:400])
    with pytest.raises(FormatError, match=r"truncated.*\(strict\)"):
        groanlab.read(cut, strict=True)


# ----------------------------------------------------------------------------- HDF5
def _mat73(path, t, x):
    import h5py

    with h5py.File(path, "w", userblock_size=512) as fh:
        for name, values in (("t", t), ("pad_accel", x)):
            fh.create_dataset(name, data=values[None, :]).attrs["MATLAB_class"] = b"double"
    with open(path, "r+b") as fh:
        fh.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Fri May  1 10:00:00 "
                 b"2026 HDF5 schema 1.00 .".ljust(116))


def test_hdf5_layout_and_mat_v73_are_told_apart_by_content(tmp_path):
    t = np.arange(50) / 100.0
    x = np.sin(t)
    mat = tmp_path / "run.h5"
    _mat73(mat, t, x)
    with pytest.warns(RecoveryWarning, match="content is mat"):
        rec = groanlab.read(mat)
    np.testing.assert_array_equal(rec["pad_accel"].values, x)
    layout = groanlab.write(Recording([Signal("pad", x, "m/s^2", fs=100.0)]),
                            tmp_path / "layout.h5")
    disguised = tmp_path / "layout.mat"
    disguised.write_bytes(layout.read_bytes())
    with pytest.warns(RecoveryWarning, match="content is hdf5"):
        assert groanlab.read(disguised).meta["format"] == "hdf5"


def test_hdf5_writer_refuses_what_the_layout_cannot_hold(tmp_path):
    uneven = Signal("pad", [1.0, 2.0, 3.0], "m/s^2", time=[0.0, 0.1, 0.3])
    with pytest.raises(GroanlabError, match="not uniformly sampled"):
        groanlab.write(Recording([uneven]), tmp_path / "x.h5")
    with pytest.raises(GroanlabError, match="cannot be an HDF5 dataset name"):
        groanlab.write(Recording([Signal("a/b", [1.0, 2.0], fs=1.0)]), tmp_path / "y.h5")


def test_hdf5_soft_link_inside_the_file_is_followed(tmp_path):
    import h5py

    path = tmp_path / "linked.h5"
    with h5py.File(path, "w") as fh:
        dset = fh.create_dataset("raw/pad", data=np.arange(8.0))
        dset.attrs["unit"], dset.attrs["rate_hz"] = "mm/s", 4.0
        fh.create_group("channels")["pad"] = h5py.SoftLink("/raw/pad")
    sig = groanlab.read(path)["pad"]
    np.testing.assert_array_equal(sig.values, np.arange(8.0) * 1e-3)
    assert sig.unit == "m/s" and sig.fs == 4.0


# ----------------------------------------------------------------------------- MDF
def test_mdf_3_files_are_read_too(tmp_path):
    from asammdf import MDF
    from asammdf import Signal as MdfSignal

    t = np.arange(100) / 100.0
    mdf = MDF(version="3.30")
    mdf.append([MdfSignal(np.sin(t), t, name="Pad accel X", unit="g")])
    mdf.save(str(tmp_path / "old.mdf"), overwrite=True)
    mdf.close()
    sig = groanlab.read(tmp_path / "old.mdf")["Pad accel X"]
    assert sig.fs == pytest.approx(100.0, rel=1e-12) and sig.unit == "m/s^2"
    np.testing.assert_array_equal(sig.values, np.sin(t) * 9.80665)  # g -> m/s^2
