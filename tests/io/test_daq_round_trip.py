"""One rig recording written by each format's own library, read back by groanlab.

The signals of recordings/rig_caliper_disc.csv (3 channels at 10 kHz, in V, m/s² and
Pa) are written by npTDMS, asammdf, pyuff (58b, float64), LabVIEW's LVM text layout,
scipy.io.wavfile (float32), h5py (groanlab's HDF5 layout), scipy.io.savemat, and
groanlab's own WAV, HDF5 and MCAP writers. Read back, they must be float64-identical
(WAV float32: identical to the float32 values), with their names, units and rates, and
``groanlab analyze`` must find the same stick phases and stick-slip frequency in every
format.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from daq_makers import (
    make_hdf5,
    make_lvm,
    make_mat,
    make_mdf,
    make_tdms,
    make_uff,
    make_wav_float32,
)

import groanlab
from groanlab.cli import main
from groanlab.recording import Recording

RIG = Path(__file__).resolve().parents[2] / "recordings" / "rig_caliper_disc.csv"
NAMES = ("Pad accel X", "Disc accel X", "Brake pressure")


def _groanlab_writer(suffix: str, **options):
    def make(rec: Recording, path: Path) -> Path:
        return groanlab.write(rec, path.with_suffix(suffix), **options)
    return make


#: label -> (maker, suffix, float32 storage, units kept)
WRITERS = {
    "tdms (npTDMS)": (make_tdms, ".tdms", False, True),
    "mdf (asammdf)": (make_mdf, ".mf4", False, True),
    "uff 58b (pyuff)": (make_uff, ".uff", False, True),
    "lvm (text)": (make_lvm, ".lvm", False, True),
    "hdf5 (h5py)": (make_hdf5, ".h5", False, True),
    "mat (scipy.io.savemat)": (make_mat, ".mat", False, False),
    "wav float32 (scipy.io.wavfile)": (make_wav_float32, ".wav", True, False),
    "wav (groanlab)": (_groanlab_writer(".wav"), ".wav", False, True),
    "hdf5 (groanlab)": (_groanlab_writer(".h5"), ".h5", False, True),
    "mcap (groanlab)": (_groanlab_writer(".mcap"), ".mcap", False, True),
}


@pytest.fixture(scope="module")
def rig() -> Recording:
    rec = groanlab.read(RIG)
    return Recording([s.derive(s.values, "as recorded", meta={}) for s in rec],
                     {"start_ns": rec.start_ns})


def _find(rec: Recording, name: str, index: int) -> str:
    """The channel of ``rec`` holding ``name``: as is, behind a group or topic prefix, with
    MATLAB's underscores, cut to UFF's 10-character entity name, or (WAV without names)
    the index-th channel."""
    plain = "".join(c if c.isalnum() else "_" for c in name)
    for n in rec.names:
        if n in (name, plain, name[:10].rstrip()) or n.endswith(("/" + name, ":" + name)):
            return n
    return f"ch{index + 1}"


@pytest.fixture(scope="module")
def written(rig, tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("rig-formats")
    return {label: maker(rig, folder / f"rig{k}{suffix}")
            for k, (label, (maker, suffix, _, _)) in enumerate(WRITERS.items())}


@pytest.mark.parametrize("label", list(WRITERS))
def test_read_back_identical_with_names_units_rates(label, rig, written):
    _, _, float32, units_kept = WRITERS[label]
    rec = groanlab.read(written[label])
    assert len(rec.names) == len(NAMES)
    for k, name in enumerate(NAMES):
        ours, ref = rec[_find(rec, name, k)], rig[name]
        want = ref.values.astype(np.float32).astype(np.float64) if float32 else ref.values
        np.testing.assert_array_equal(ours.values, want, err_msg=label)
        assert ours.fs == pytest.approx(ref.fs, rel=1e-12) and ours.t0 == 0.0
        if units_kept:
            assert ours.unit == ref.unit, label


def test_a_pcm_wav_is_scaled_to_full_scale_and_calibrated_by_the_mapping(tmp_path):
    import scipy.io.wavfile

    path = tmp_path / "card.wav"
    raw = np.array([0, 16384, -16384, 32767, -32768] * 40, dtype=np.int16)
    scipy.io.wavfile.write(path, 48000, np.column_stack([raw, raw // 2]))
    rec = groanlab.read(path)
    assert rec.names == ["ch1", "ch2"] and rec["ch1"].fs == 48000.0
    np.testing.assert_array_equal(rec["ch1"].values, raw / 32768.0)  # PCM_16 -> +-1
    cal = groanlab.read(path, channels={
        "pad_accel": {"source": "ch1", "unit": "g"},  # full scale = 1 g
        "brake_pressure": {"source": "ch2", "factor": 2.0e6}})  # Pa per full scale
    np.testing.assert_array_equal(cal["ch1"].values, raw / 32768.0 * 9.80665)
    assert cal["ch1"].unit == "m/s^2" and cal["ch2"].unit == "Pa"
    np.testing.assert_array_equal(cal["ch2"].values, (raw // 2) / 32768.0 * 2.0e6)


def _mapping(rec_path: Path, folder: Path, label: str) -> Path:
    rec = groanlab.read(rec_path)
    pad, disc = _find(rec, "Pad accel X", 0), _find(rec, "Disc accel X", 1)
    toml = folder / f"map-{abs(hash(label))}.toml"
    # 10.2 mV/g as V/g: MAT files carry no unit, and a V/g sensitivity takes raw values as V
    toml.write_text(f'[channels.pad_accel]\nsource = "{pad}"\nsensitivity = 0.0102\n'
                    f'sensitivity_unit = "V/g"\n\n[channels.disc_accel]\nsource = "{disc}"\n'
                    "sign = -1\n")
    return toml


def test_analyze_finds_the_same_stick_phases_in_every_format(written, tmp_path, capsys):
    def analyze(path: Path, label: str) -> dict:
        code = main(["analyze", str(path), "--channels", str(_mapping(path, tmp_path, label)),
                     "--json"])
        out = capsys.readouterr().out
        assert code == 0, label
        return json.loads(out)

    ref = analyze(RIG, "csv")
    assert ref["n_stick_phases"] > 10 and ref["stick_slip_frequency_hz"] > 0
    for label, path in written.items():
        if WRITERS[label][2]:  # float32 storage changes the samples
            continue
        got = analyze(path, label)
        assert got["stick_intervals"] == ref["stick_intervals"], label
        assert got["stick_slip_frequency_hz"] == pytest.approx(
            ref["stick_slip_frequency_hz"], rel=1e-9), label
