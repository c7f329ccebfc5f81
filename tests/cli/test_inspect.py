"""``groanlab inspect``: human table, --json, errors as one line with exit code 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import groanlab
from groanlab.cli import main
from groanlab.recording import Recording, Signal

SHARED = Path(__file__).resolve().parents[2].parent / "shared" / "datasets"


@pytest.fixture
def rig_csv(tmp_path):
    fs = 2000.0
    t = np.arange(400) / fs
    rec = Recording([
        Signal("Pad accel X", np.sin(2 * np.pi * 40 * t), "m/s^2", fs=fs),
        Signal("brake pressure", np.full(t.size, 2e5) + t, "Pa", fs=fs),
    ], {"start_ns": 1714557600500000000})
    return groanlab.write(rec, tmp_path / "rig.csv")


def test_json_lists_every_channel(rig_csv, capsys):
    assert main(["inspect", str(rig_csv), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["format"] == "csv"
    assert info["start_ns"] == 1714557600500000000
    assert info["duration_s"] == pytest.approx(399 / 2000.0)
    assert [c["name"] for c in info["channels"]] == ["Pad accel X", "brake pressure"]
    pad, pressure = info["channels"]
    assert pad["samples"] == 400 and pad["rate_hz"] == 2000.0 and pad["uniform"] is True
    assert pad["unit"] == "m/s^2" and pad["role"] == "pad_accel" and pad["role_guessed"]
    assert pressure["role"] == "brake_pressure" and pressure["unit"] == "Pa"
    assert info["warnings"] == []


def test_human_table(rig_csv, capsys):
    assert main(["inspect", str(rig_csv)]) == 0
    out = capsys.readouterr().out
    assert "format       csv" in out
    assert "2024-05-01T10:00:00.5Z (1714557600500000000 ns)" in out
    assert "duration     0.1995 s" in out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("Pad accel X"))
    assert line.split()[3:] == ["400", "2000", "Hz", "m/s^2", "pad_accel?"]


def test_names_from_files_are_escaped(tmp_path, capsys):
    path = tmp_path / "evil.csv"
    path.write_text('t,"bell\x07\x1b[31mred"\n0,1\n1,2\n')
    assert main(["inspect", str(path)]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out
    assert "bell\\x07\\x1b[31mred" in out


def test_warnings_go_to_stderr_and_json(tmp_path, capsys):
    path = tmp_path / "gappy.csv"
    path.write_text("t,a\n" + "".join(f"{x},{x}\n" for x in (0, 1, 2, 3, 9, 10, 11)))
    assert main(["inspect", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    info = json.loads(captured.out)
    assert any("gap" in w for w in info["warnings"])
    assert captured.err.startswith("warning: ") and "gap" in captured.err
    assert main(["inspect", str(path)]) == 0
    assert "warnings     1 (printed above as 'warning:')" in capsys.readouterr().out


@pytest.mark.parametrize("make, message", [
    (lambda p: p, "no such file"),
    (lambda p: (p.mkdir(), p)[1], "is a directory"),
    (lambda p: (p.write_bytes(b""), p)[1], "file is empty"),
    (lambda p: (p.write_bytes(bytes(range(256)) * 8), p)[1], "not a recording"),
])
def test_bad_paths_fail_in_one_line(tmp_path, capsys, make, message):
    path = make(tmp_path / "x.csv")
    assert main(["inspect", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0]
    assert str(path) in err[0]


def test_strict_refuses_recovery(tmp_path, capsys):
    path = tmp_path / "ragged.csv"
    path.write_text("t,a,b\n0,1,2\n1,2\n2,3,4\n")
    assert main(["inspect", str(path)]) == 0
    assert "skipped 1 row" in capsys.readouterr().err
    assert main(["inspect", str(path), "--strict"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--strict" in err[0] and "line(s) 3" in err[0]


def test_forced_format(rig_csv, capsys):
    assert main(["inspect", str(rig_csv), "--format", "mat"]) == 2
    assert capsys.readouterr().err.startswith("error: ")


@pytest.mark.skipif(not (SHARED / "real-mcap").is_dir(), reason="shared data not found")
def test_every_real_mcap_lists_or_fails_cleanly(capsys):
    for path in sorted((SHARED / "real-mcap").glob("*.mcap")):
        code = main(["inspect", str(path), "--json"])
        captured = capsys.readouterr()
        assert code in (0, 2), path.name
        if code == 0:
            assert json.loads(captured.out)["channels"], path.name
        else:
            errors = [ln for ln in captured.err.splitlines() if ln.startswith("error: ")]
            assert len(errors) == 1 and path.name in errors[0], path.name
        assert "Traceback" not in captured.err
