"""Reader conformance: every format in ``groanlab.io.FORMATS`` passes the same checks.

In the spirit of MNE's ``_test_raw_reader``: read, write + read round trip (formats with
a writer), time window, channel selection, missing-channel error, unknown keywords,
inputs not modified. A new format joins by being in ``FORMATS``; one without a writer
needs an entry in :data:`MAKERS` (how to produce a test file of it), else its test
fails and says so.

The second half checks that ``inspect`` and ``read`` agree on CSV, MCAP (batched and
per-sample Imu) and MAT versions of one recording, sample for sample.
"""

from __future__ import annotations

import hashlib
import inspect as pyinspect
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from daq_makers import make_lvm, make_mdf, make_tdms, make_uff

import groanlab
from groanlab.errors import ChannelError
from groanlab.io import FORMATS
from groanlab.recording import Recording, Signal

FS = 1000.0
N = 600
START_NS = 1714557600123456789


def reference() -> Recording:
    """Two uniformly sampled channels with roles, units and an absolute start."""
    t = np.arange(N) / FS
    pad = Signal("Pad accel X", 3.0 * np.sin(2 * np.pi * 55 * t) + 0.25, "m/s^2", fs=FS,
                 meta={"role": "pad_accel"})
    disc = Signal("Disc accel X", -np.cos(2 * np.pi * 55 * t) * np.exp(-t), "m/s^2", fs=FS,
                  meta={"role": "disc_accel"})
    return Recording([pad, disc], {"start_ns": START_NS})


def _make_mat(rec: Recording, path: Path) -> Path:
    first = next(iter(rec))
    variables = {"t": first.t}
    variables.update({s.role: s.values for s in rec})  # pad_accel, disc_accel
    scipy.io.savemat(path, variables)
    return path


#: Formats without a writer: how to make a file holding :func:`reference`.
#: TDMS, MDF and UFF files are written by npTDMS, asammdf and pyuff themselves.
MAKERS: dict[str, Callable[[Recording, Path], Path]] = {
    "mat": _make_mat, "tdms": make_tdms, "mdf": make_mdf, "uff": make_uff, "lvm": make_lvm}


def make_file(name: str, tmp_path: Path) -> Path:
    mod = FORMATS[name]
    path = tmp_path / f"reference{mod.SUFFIXES[0]}"
    if hasattr(mod, "write"):
        groanlab.write(reference(), path, format=name)
        return path
    if name not in MAKERS:
        pytest.fail(f"format {name!r} has no writer and no entry in MAKERS of {__file__}")
    return MAKERS[name](reference(), path)


def _fingerprint(path: Path) -> tuple[str, int]:
    return hashlib.sha256(path.read_bytes()).hexdigest(), path.stat().st_mtime_ns


def _quiet_read(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a clean file must read without any warning
        return groanlab.read(path, **kw)


@pytest.fixture(params=sorted(FORMATS))
def made(request, tmp_path):
    return request.param, make_file(request.param, tmp_path)


def test_module_contract(made):
    name, _ = made
    mod = FORMATS[name]
    assert mod.NAME == name
    assert mod.SUFFIXES and all(s.startswith(".") and s == s.lower() for s in mod.SUFFIXES)
    params = pyinspect.signature(mod.read).parameters
    for kw in ("channels", "t_from", "t_to", "strict"):
        assert params[kw].kind is pyinspect.Parameter.KEYWORD_ONLY


def test_read_matches_reference(made):
    name, path = made
    rec = _quiet_read(path)
    ref = reference()
    assert rec.meta["format"] == name
    assert len(rec.names) == len(ref.names) >= 2
    for ours, theirs in zip(rec, ref, strict=True):
        assert ours.n == N
        assert ours.fs == pytest.approx(FS, rel=1e-9)
        assert ours.t0 == 0.0
        np.testing.assert_array_equal(ours.values, theirs.values)
        assert ours.role == theirs.role
    assert rec.meta["warnings"] == []


def test_round_trip(made, tmp_path):
    name, path = made
    if not hasattr(FORMATS[name], "write"):
        pytest.skip(f"{name} has no writer")
    first = _quiet_read(path)
    again = tmp_path / f"again{FORMATS[name].SUFFIXES[0]}"
    groanlab.write(first, again, format=name)
    second = _quiet_read(again)
    assert first.start_ns == second.start_ns == START_NS
    ref = reference()
    for a, b, r in zip(first, second, ref, strict=True):
        np.testing.assert_array_equal(a.values, b.values)
        np.testing.assert_array_equal(a.values, r.values)
        assert a.unit == b.unit == r.unit
        assert a.fs == pytest.approx(b.fs, rel=1e-12)
        assert a.role == b.role == r.role


def test_time_window(made):
    _, path = made
    whole = _quiet_read(path)
    part = _quiet_read(path, t_from=0.1, t_to=0.2)
    for w, p in zip(whole, part, strict=True):
        expect = w.window(0.1, 0.2)
        assert p.n == expect.n == 101  # 0.100 .. 0.200 s inclusive at 1 kHz
        np.testing.assert_array_equal(p.values, expect.values)
        assert p.t0 == pytest.approx(0.1, abs=1e-9)


def test_channel_selection_and_missing_channel(made):
    _, path = made
    names = _quiet_read(path).names
    one = _quiet_read(path, channels=[names[1]])
    assert one.names == [names[1]]
    np.testing.assert_array_equal(one[names[1]].values, reference().signals["Disc accel X"].values)
    absent = names[0] + " (absent)"
    with pytest.raises(ChannelError, match="no channel"):
        groanlab.read(path, channels=[absent])
    with pytest.raises(ChannelError, match="no channel 'no such channel'"):
        groanlab.read(path, channels=["no such channel"])


def test_unknown_keyword_is_refused(made):
    name, path = made
    with pytest.raises(TypeError):
        FORMATS[name].read(path, chanels=["typo"])


def test_inputs_not_modified(made):
    _, path = made
    before = _fingerprint(path)
    _quiet_read(path)
    _quiet_read(path, t_from=0.1, t_to=0.3)
    groanlab.inspect(path)
    assert _fingerprint(path) == before


def test_sniff_recognises_own_files(made):
    name, path = made
    head = path.read_bytes()[:4096]
    assert FORMATS[name].sniff(head)


def test_wrong_suffix_is_read_by_content(made, tmp_path):
    name, path = made
    disguised = tmp_path / "disguised.bin"
    disguised.write_bytes(path.read_bytes())
    with pytest.warns(groanlab.RecoveryWarning, match=f"reading it as {name}"):
        rec = groanlab.read(disguised)
    assert rec.meta["format"] == name


def test_a_window_ending_before_it_starts_is_refused_for_every_format(made):
    _name, path = made
    with pytest.raises(groanlab.ParameterError,
                       match=r"t_from 0\.3 s is after t_to 0\.1 s") as err:
        groanlab.read(path, t_from=0.3, t_to=0.1)
    assert err.value.parameters == ("t_from", "t_to")


def test_a_spec_toml_given_as_recording_says_so(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text('recording = "rig.csv"\n[model]\npreset = "minimal-1dof"\n')
    with pytest.raises(groanlab.FormatError, match=r"spec\.toml: a TOML file .*not a recording"):
        groanlab.read(spec)


# ----------------------------------------------------------------- inspect == read
def _versions(tmp_path: Path) -> dict[str, Path]:
    if "mcap" not in FORMATS or not hasattr(FORMATS["mcap"], "write"):
        pytest.skip("the MCAP module or its writer is absent")
    rec = reference()
    out = {"csv": groanlab.write(rec, tmp_path / "v.csv"),
           "mcap-batched": groanlab.write(rec, tmp_path / "b.mcap", schema="batched"),
           "mcap-imu": groanlab.write(rec, tmp_path / "i.mcap", schema="imu"),
           "mat": _make_mat(rec, tmp_path / "v.mat")}
    return out


def test_inspect_and_read_agree_across_formats(tmp_path):
    ref = reference()
    for label, path in _versions(tmp_path).items():
        info = groanlab.inspect(path)
        rec = groanlab.read(path)
        by_name = {c.name: c for c in info.channels}
        assert list(by_name) == rec.names, label
        for role in ("pad_accel", "disc_accel"):
            sig = rec.by_role(role)
            entry = by_name[sig.name]
            want = ref.by_role(role)
            # read: sample for sample the recording that was written
            np.testing.assert_array_equal(sig.values, want.values, err_msg=label)
            np.testing.assert_allclose(sig.t, want.t, rtol=0, atol=1e-9, err_msg=label)
            # inspect: the same numbers as read
            assert entry.samples == sig.n == N, label
            assert entry.rate_hz == sig.rate and entry.rate_hz == pytest.approx(FS)
            assert entry.role == role, label
            assert entry.t_start_s == sig.t0 == 0.0
            assert entry.t_end_s == sig.t_end == pytest.approx((N - 1) / FS)
        assert info.duration_s == rec.duration == pytest.approx((N - 1) / FS)
        if label != "mat":  # MAT holds relative times only
            assert info.start_ns == rec.start_ns == START_NS, label
