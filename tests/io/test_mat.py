"""MATLAB reader: v5 (scipy.io.savemat) and v7.3 (HDF5 written the way MATLAB does)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import scipy.io

import groanlab
from groanlab.errors import ChannelError, FormatError, RecoveryWarning
from groanlab.io import mat as mat_format

FS = 1000.0
N = 500
T = np.arange(N) / FS


def _save_v5(path, variables):
    scipy.io.savemat(path, variables)
    return path


def _save_v73(path, variables):
    """A MATLAB v7.3 file: 512-byte text header (userblock), then HDF5 with MATLAB_class."""
    with h5py.File(path, "w", userblock_size=512) as fh:
        for name, value in variables.items():
            if isinstance(value, dict):
                group = fh.create_group(name)
                group.attrs["MATLAB_class"] = np.bytes_("struct")
                for key, sub in value.items():
                    ds = group.create_dataset(key, data=np.atleast_2d(sub))
                    ds.attrs["MATLAB_class"] = np.bytes_("double")
            elif isinstance(value, str):
                ds = fh.create_dataset(name, data=np.frombuffer(value.encode("utf-16-le"),
                                                                dtype=np.uint16)[None, :])
                ds.attrs["MATLAB_class"] = np.bytes_("char")
            else:
                # MATLAB writes an N x 1 column as an HDF5 dataset of shape (1, N)
                ds = fh.create_dataset(name, data=np.atleast_2d(np.asarray(value)))
                ds.attrs["MATLAB_class"] = np.bytes_("double")
    with open(path, "r+b") as fh:
        fh.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Dec 14 2026 HDF5 "
                 b"schema 1.00 .".ljust(116, b" "))
    return path


@pytest.fixture(params=["v5", "v7.3"])
def save(request):
    return _save_v5 if request.param == "v5" else _save_v73


def test_sniff():
    assert mat_format.sniff(b"MATLAB 5.0 MAT-file, Platform: x" + b" " * 100)
    assert mat_format.sniff(b"\x00" * 512 + b"\x89HDF\r\n\x1a\n")
    assert not mat_format.sniff(b"t,a\n0,1\n")


def test_time_vector_and_channels(tmp_path, save):
    path = save(tmp_path / "r.mat", {"t": (T + 2.0)[:, None], "pad_accel": np.sin(T),
                                     "label": "rig 3", "short": np.arange(3.0)})
    rec = groanlab.read(path)
    assert rec.names == ["pad_accel"]
    sig = rec["pad_accel"]
    assert sig.n == N and sig.fs == pytest.approx(FS, rel=1e-9)
    np.testing.assert_array_equal(sig.values, np.sin(T))
    assert rec.meta["time_offset_s"] == 2.0
    assert "short" in rec.meta["skipped_variables"]
    assert rec.meta["mat_version"] == ("7.3" if save is _save_v73 else "5")


def test_struct_fields_flattened(tmp_path, save):
    path = save(tmp_path / "s.mat", {"rig": {"time": T, "force": 300 + T, "disc": -T}})
    rec = groanlab.read(path)
    assert sorted(rec.names) == ["rig.disc", "rig.force"]
    np.testing.assert_array_equal(rec["rig.force"].values, 300 + T)
    assert rec.meta["time_source"] == "variable 'rig.time' (relative, s)"


def test_declared_rate(tmp_path, save):
    path = save(tmp_path / "f.mat", {"fs": 2000.0, "x": np.arange(10.0), "y": np.ones(10)})
    rec = groanlab.read(path, channels=["x"])
    assert rec.names == ["x"] and rec["x"].fs == 2000.0
    with pytest.raises(ChannelError, match=r"f\.mat: no channel 'z'"):
        groanlab.read(path, channels=["z"])


def test_matrix_becomes_columns(tmp_path):
    path = _save_v5(tmp_path / "m.mat", {"t": T, "acc": np.column_stack([T, 2 * T, 3 * T])})
    rec = groanlab.read(path)
    assert rec.names == ["acc(1)", "acc(2)", "acc(3)"]
    np.testing.assert_array_equal(rec["acc(3)"].values, 3 * T)


def test_epoch_time_gives_start_ns(tmp_path):
    t = 1.7e9 + T
    rec = groanlab.read(_save_v5(tmp_path / "e.mat", {"t": t, "x": T}))
    assert rec.start_ns == 1_700_000_000 * 10**9
    assert rec["x"].rate == pytest.approx(FS, rel=1e-5)


def test_nan_time_samples_dropped_with_warning(tmp_path):
    t = T.copy()
    t[10] = np.nan
    with pytest.warns(RecoveryWarning, match="skipped 1 sample"):
        rec = groanlab.read(_save_v5(tmp_path / "n.mat", {"t": t, "x": T}))
    assert rec["x"].n == N - 1


def test_no_time_no_rate_and_garbage(tmp_path):
    with pytest.raises(FormatError, match="no time vector"):
        groanlab.read(_save_v5(tmp_path / "x.mat", {"x": T}))
    bad = tmp_path / "bad.mat"
    bad.write_bytes(b"MATLAB 5.0 MAT-file" + b"\x00" * 200 + b"\xff" * 100)
    with pytest.raises(FormatError, match=r"bad\.mat: (damaged|unreadable) MATLAB file"):
        groanlab.read(bad)
    h5 = tmp_path / "bad73.mat"
    h5.write_bytes(b"\x00" * 512 + b"\x89HDF\r\n\x1a\n" + b"\x00" * 64)
    with pytest.raises(FormatError, match=r"bad73\.mat: unreadable MATLAB v7\.3"):
        groanlab.read(h5)


@pytest.mark.parametrize("compress", [False, True])
def test_truncated_file_is_a_clear_error(tmp_path, compress):
    full = tmp_path / "full.mat"
    scipy.io.savemat(full, {"t": T, "x": np.sin(T)}, do_compression=compress)
    data = full.read_bytes()
    cut = tmp_path / "cut.mat"
    cut.write_bytes(data[: len(data) - 7])
    with pytest.raises(FormatError, match=r"cut\.mat: (damaged|unreadable) MATLAB file"):
        groanlab.read(cut)


def test_v73_sparse_and_empty_are_skipped(tmp_path):
    path = _save_v73(tmp_path / "sp.mat", {"t": T, "x": np.cos(T)})
    with h5py.File(path, "a") as fh:
        sparse = fh.create_group("S")
        sparse.attrs["MATLAB_class"] = np.bytes_("double")
        sparse.attrs["MATLAB_sparse"] = np.uint64(N)
        sparse.create_dataset("data", data=np.ones(N))
        sparse.create_dataset("ir", data=np.arange(N, dtype=np.uint64))
        empty = fh.create_dataset("E", data=np.array([0, 0], dtype=np.uint64))
        empty.attrs["MATLAB_class"] = np.bytes_("double")
        empty.attrs["MATLAB_empty"] = np.uint8(1)
    rec = groanlab.read(path)
    assert rec.names == ["x"]
    assert {"S", "E"} <= set(rec.meta["skipped_variables"])


def test_v73_decompression_bomb_refused_before_reading(tmp_path):
    path = _save_v73(tmp_path / "bomb.mat", {"t": T, "x": np.cos(T)})
    with h5py.File(path, "a") as fh:  # 2e9 zeros that compress to almost nothing
        ds = fh.create_dataset("huge", shape=(1, 2_000_000_000), dtype="f8",
                               chunks=(1, 1 << 20), compression="gzip")
        ds.attrs["MATLAB_class"] = np.bytes_("double")
    assert path.stat().st_size < 1 << 20
    with pytest.raises(FormatError, match=r"variable 'huge' claims 2e\+09 values .*refused"):
        groanlab.read(path)


def test_v5_size_claim_refused(tmp_path, monkeypatch):
    path = _save_v5(tmp_path / "big.mat", {"t": T, "x": np.cos(T)})
    monkeypatch.setattr(mat_format, "MAX_VALUES", N - 1)
    with pytest.raises(FormatError, match=r"variable '(t|x)' claims 500 values"):
        groanlab.read(path)
