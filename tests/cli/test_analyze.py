"""``groanlab analyze``: JSON keys, same answers on CSV and MCAP, errors, --rrd."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "signal"))
from rig_generator import rig_recording

import groanlab
from groanlab.cli import main
from groanlab.recording import Recording, Signal

KEYS = ("stick_slip_frequency_hz", "stick_fraction", "n_stick_phases", "mean_stick_s",
        "mean_slip_s", "groan_frequency_hz", "groan", "r200", "spectral_centroid_hz", "episodes",
        "channels", "settings", "warnings")


@pytest.fixture(scope="module")
def truth():
    return rig_recording(duration=3.0)


@pytest.fixture(scope="module")
def recordings(truth, tmp_path_factory):
    folder = tmp_path_factory.mktemp("analyze")
    rec = Recording([Signal("pad_accel", truth.pad, unit="m/s^2", fs=truth.fs),
                     Signal("disc_accel", truth.disc, unit="m/s^2", fs=truth.fs)])
    return {fmt: groanlab.write(rec, folder / f"rig.{fmt}") for fmt in ("csv", "mcap")}


def _json(args, capsys) -> dict:
    assert main([*args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_has_the_documented_keys(recordings, truth, capsys):
    data = _json(["analyze", str(recordings["csv"])], capsys)
    assert set(KEYS) <= set(data)
    rate = (truth.breakaways.size - 1) / (truth.breakaways[-1] - truth.breakaways[0])
    assert data["stick_slip_frequency_hz"] == pytest.approx(rate, rel=0.01)
    assert data["stick_fraction"] == pytest.approx(truth.stick.mean(), abs=0.02)
    assert data["channels"] == {"pad_accel": "pad_accel", "disc_accel": "disc_accel"}
    assert data["settings"]["highpass_hz"] == 2.0


def test_same_answers_on_csv_and_mcap(recordings, capsys):
    csv = _json(["analyze", str(recordings["csv"])], capsys)
    mcap = _json(["analyze", str(recordings["mcap"])], capsys)
    for key in KEYS[:8]:
        assert mcap[key] == pytest.approx(csv[key], rel=1e-9, abs=1e-12), key
    assert np.allclose(mcap["breakaways"], csv["breakaways"], atol=1e-9)
    assert [e["n_cycles"] for e in mcap["episodes"]] == [e["n_cycles"] for e in csv["episodes"]]


def test_options_window_and_human_output(recordings, capsys):
    data = _json(["analyze", str(recordings["csv"]), "--from", "1", "--to", "2.5",
                  "--highpass", "1.5", "--set", "exit_sigma=6", "min_cycles=2"], capsys)
    assert data["settings"]["t_from"] == 1.0 and data["settings"]["exit_sigma"] == 6.0
    assert data["settings"]["highpass_hz"] == 1.5 and data["settings"]["min_cycles"] == 2
    assert all(1.0 <= b <= 2.5 for b in data["breakaways"])
    assert main(["analyze", str(recordings["mcap"])]) == 0
    out = capsys.readouterr().out
    assert "stick-slip frequency" in out and "Hz" in out and "episodes" in out


@pytest.mark.parametrize("args,message", [
    (["--pad", "nope"], "no channel 'nope'"),
    (["--set", "bogus=1"], "unknown option"),
    (["--highpass", "abc"], "not a number"),
    (["--from", "2", "--to", "1"], "after --to"),
])
def test_bad_input_is_one_line_and_exit_2(recordings, capsys, args, message):
    assert main(["analyze", str(recordings["csv"]), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1


def test_channel_mapping_calibrates(truth, tmp_path, capsys):
    g = 9.80665
    volts = truth.pad / g * 10.2e-3  # a 10.2 mV/g accelerometer's output in V
    rec = Recording([Signal("Pad accel X", volts, unit="V", fs=truth.fs),
                     Signal("Disc accel X", -truth.disc, unit="m/s^2", fs=truth.fs)])
    path = groanlab.write(rec, tmp_path / "raw.csv")
    assert main(["analyze", str(path)]) == 2  # volts are not an acceleration
    assert "neither m/s^2 nor m/s" in capsys.readouterr().err
    mapping = tmp_path / "map.toml"
    mapping.write_text('[channels.pad_accel]\nsource = "Pad accel X"\nsensitivity = 10.2\n'
                       'sensitivity_unit = "mV/g"\n[channels.disc_accel]\n'
                       'source = "Disc accel X"\nsign = -1\n')
    data = _json(["analyze", str(path), "--channels", str(mapping)], capsys)
    assert data["stick_fraction"] == pytest.approx(truth.stick.mean(), abs=0.02)
    assert main(["analyze", str(path), "--channels", str(tmp_path / "none.toml")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_missing_file(tmp_path, capsys):
    assert main(["analyze", str(tmp_path / "none.csv")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_rrd_is_written(recordings, tmp_path, capsys):
    pytest.importorskip("rerun")
    out = tmp_path / "rig.rrd"
    data = _json(["analyze", str(recordings["csv"]), "--rrd", str(out)], capsys)
    assert data["rrd"] == str(out)
    assert out.stat().st_size > 1000
