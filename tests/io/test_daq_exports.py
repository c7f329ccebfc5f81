"""DAQ exports as they come: NI, servo-drive, catman, Dewesoft, ``#`` preambles.

The files in ``tests/data/daq`` are written by ``tests/data/daq/make_daq.py`` in the
shapes the software writes (its docstring says which); every check here is against
the numbers written there (rates, units by their definitions), not against the reader.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import groanlab
from groanlab._util.units import STANDARD_GRAVITY, conversion
from groanlab.cli import main
from groanlab.errors import DataQualityWarning, FormatError, GroanlabError
from groanlab.io import csv as csv_format

DAQ = Path(__file__).resolve().parents[1] / "data" / "daq"


def _read(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # these files must read without any warning
        return groanlab.read(path, **kw)


def _csv_lines(name: str) -> list[str]:
    return (DAQ / name).read_bytes().decode("latin-1").splitlines()


def test_ni_export_metadata_rows():
    rec = _read(DAQ / "ni_export.csv")
    assert rec.names == ["Caliper accel X", "Disc accel X"]
    pad = rec["Caliper accel X"]
    assert pad.unit == "m/s^2" and pad.meta["unit_original"] == "g" and pad.meta["unit_si"]
    assert pad.fs == 2000.0 and pad.n == 200  # Interval,0.0005
    assert rec.start_ns == 1584378291 * 10**9  # Timestamp,2020-03-16 17:04:51 (UTC)
    first = float(_csv_lines("ni_export.csv")[4].split(",")[0])
    assert pad.values[0] == pytest.approx(first * STANDARD_GRAVITY, rel=1e-12)
    assert rec.roles == {"pad_accel": "Caliper accel X", "disc_accel": "Disc accel X"}
    assert rec.meta["preamble"]["interval"] == "0.0005"


def test_ni_export_without_interval_needs_fs(tmp_path):
    lines = [ln for ln in _csv_lines("ni_export.csv") if not ln.startswith("Interval")]
    path = tmp_path / "ni.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match="no time column"):
        _read(path)
    rec = _read(path, fs=2000.0)
    assert rec["Caliper accel X"].fs == 2000.0 and rec.start_ns == 1584378291 * 10**9


def test_servo_export_two_header_rows():
    rec = _read(DAQ / "servo_two_header_rows.csv")
    assert rec.names == ["n_wheel", "F_fric", "p_brake"]
    assert rec.meta["time_source"] == "column 'Time' (relative, ms)"
    n_wheel, force, pressure = rec["n_wheel"], rec["F_fric"], rec["p_brake"]
    assert n_wheel.fs == 4000.0 and n_wheel.n == 200
    assert (n_wheel.unit, force.unit, pressure.unit) == ("rad/s", "N", "Pa")
    row = _csv_lines("servo_two_header_rows.csv")[2].split(",")
    assert n_wheel.values[0] == pytest.approx(float(row[1]) * 2 * math.pi / 60, rel=1e-12)
    assert force.values[0] == pytest.approx(float(row[2]) * 1e3, rel=1e-12)
    assert pressure.values[0] == pytest.approx(float(row[3]) * 1e5, rel=1e-12)
    assert n_wheel.meta["description"] == "Wheel speed actual value (rpm)"
    assert rec.roles == {"wheel_speed": "n_wheel", "friction_force": "F_fric",
                         "brake_pressure": "p_brake"}


def test_catman_semicolon_decimal_comma_and_messrate():
    rec = _read(DAQ / "catman_semicolon.csv")
    assert rec.names == ["Belag Beschl. X", "Scheibe Beschl. X", "Bremsdruck"]
    assert all(s.fs == 25600.0 and s.n == 256 for s in rec)  # Messrate;25600 Hz
    assert rec["Belag Beschl. X"].unit == "m/s^2" and rec["Bremsdruck"].unit == "Pa"
    row = _csv_lines("catman_semicolon.csv")[7].split(";")
    assert rec["Bremsdruck"].values[0] == pytest.approx(
        float(row[2].replace(",", ".")) * 1e5, rel=1e-12)
    assert rec.meta["csv"]["decimal"] == "," and rec.meta["csv"]["delimiter"] == ";"
    assert rec.meta["preamble"]["messrate"] == "25600 Hz"
    assert rec.meta["preamble"]["kommentar"] == "Kriechgeräusch Versuch 12"


def test_dewesoft_times_in_ms_rounded_to_five_decimals_are_uniform():
    rec = _read(DAQ / "dewesoft_ms.csv")  # no warning: no resampling, no gap
    pad = rec["Caliper accel X"]
    assert pad.is_uniform and pad.fs == 25600.0 and pad.n == 2560  # every sample kept
    assert rec.start_ns == 1681291865250 * 10**6
    assert rec.roles == {"pad_accel": "Caliper accel X", "disc_accel": "Disc accel X",
                         "microphone": "Mic 01"}
    # the printed times really are off the grid (up to half of 1e-5 ms)
    printed = np.array([float(ln.split(",")[0]) for ln in _csv_lines("dewesoft_ms.csv")[4:]])
    jitter = np.abs(printed * 1e-3 - np.arange(printed.size) / 25600.0)
    assert 1e-9 < jitter.max() <= 0.5e-8 + 1e-15


def test_rounded_times_stay_non_uniform_when_they_are_not():
    t = np.arange(400) / 25600.0 * 1e3
    t[200:] += 0.01  # a real 10 us step, far beyond the 1e-5 ms digit
    text = "t [ms],a\n" + "".join(f"{x:.5f},{k % 5}\n" for k, x in enumerate(t))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataQualityWarning)
        rec = csv_format.read(_tmp(text))
    assert not rec["a"].is_uniform


def _tmp(text: str, name: str = "x.csv") -> Path:
    import tempfile

    folder = Path(tempfile.mkdtemp())
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def test_hash_preamble_with_data_rate():
    rec = _read(DAQ / "preamble_data_rate.csv")
    assert rec.names == ["Pad accel X", "p_brake", "T_disc"]
    assert all(s.fs == 2000.0 and s.n == 300 for s in rec)  # data_rate = 2000.0 Hz
    row = _csv_lines("preamble_data_rate.csv")[4].split(",")
    assert rec["T_disc"].unit == "K"
    assert rec["T_disc"].values[0] == pytest.approx(float(row[2]) + 273.15, rel=1e-12)
    assert rec.roles["temperature"] == "T_disc" and rec.roles["brake_pressure"] == "p_brake"


def test_given_fs_overrides_the_file_with_a_warning():
    with pytest.warns(DataQualityWarning, match=r"fs = 1000 Hz overrides 2000 Hz"):
        rec = groanlab.read(DAQ / "preamble_data_rate.csv", fs=1000.0)
    assert rec["Pad accel X"].fs == 1000.0 and rec["Pad accel X"].n == 300
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same rate as the time column: no warning
        rec = groanlab.read(DAQ / "servo_two_header_rows.csv", fs=4000.0)
    assert rec["F_fric"].fs == 4000.0
    with pytest.raises(GroanlabError, match=r"fs = -1\.0 must be a number > 0"):
        groanlab.read(DAQ / "servo_two_header_rows.csv", fs=-1.0)


@pytest.mark.parametrize("line, rate", [
    ("Sample rate;25600 Hz", 25600.0), ("Abtastrate: 25,6 kHz", 25600.0),
    ("dt = 0.5 ms", 2000.0), ("Delta_X\t0.0002", 5000.0),
    ("Sampling time interval(ms): 0.25", 4000.0), ("# fs = 10000", 10000.0),
    ("sampling rate = 1e4 Hz", 10000.0), ("Interval,0.001", 1000.0),
])
def test_rate_keys_with_units(line, rate):
    delimiter = "\t" if "\t" in line else (";" if ";" in line else ",")
    text = f"{line}\na{delimiter}b\n" + "".join(f"{k}{delimiter}{2 * k}\n" for k in range(5))
    rec = _read(_tmp(text))
    assert rec["a"].fs == pytest.approx(rate, rel=1e-12)


def test_repeated_time_columns():
    same = "Time,a,Time,b\n" + "".join(f"{k * 0.001},{k},{k * 0.001},{-k}\n" for k in range(6))
    rec = _read(_tmp(same))
    assert rec.names == ["a", "b"] and rec["b"].fs == pytest.approx(1000.0)
    rows = [f"{k * 0.001},{k},{k * 0.002},{-k}" if k < 3 else f"{k * 0.001},{k},,"
            for k in range(6)]
    rec = _read(_tmp("Time,a,Time,b\n" + "\n".join(rows) + "\n"))
    assert rec["a"].n == 6 and rec["a"].fs == pytest.approx(1000.0)
    assert rec["b"].n == 3 and rec["b"].fs == pytest.approx(500.0)


def test_time_column_by_name_csv():
    text = "t_NI,a\n" + "".join(f"{k * 0.01},{k}\n" for k in range(5))
    with pytest.raises(FormatError, match="no time column"):
        _read(_tmp(text))
    rec = _read(_tmp(text), time_column="t_NI")
    assert rec["a"].fs == pytest.approx(100.0) and rec.names == ["a"]


def test_time_column_by_name_mat(tmp_path):
    import scipy.io

    path = tmp_path / "ni.mat"
    scipy.io.savemat(path, {"t_NI": np.arange(50) / 200.0, "acc_pad": np.sin(np.arange(50.0))})
    with pytest.raises(FormatError, match="no time vector"):
        _read(path)
    rec = _read(path, time_column="t_NI")
    assert rec["acc_pad"].fs == pytest.approx(200.0) and "t_NI" not in rec.names
    with pytest.raises(FormatError, match=r"no vector 'nope'.*acc_pad"):
        _read(path, time_column="nope")
    rec = _read(path, time_column="t_NI", fs=200.0)
    assert rec["acc_pad"].fs == 200.0


def test_fs_does_not_apply_to_mcap(tmp_path):
    from groanlab.recording import Recording, Signal

    path = tmp_path / "r.mcap"
    groanlab.write(Recording([Signal("a", np.zeros(10), "m", fs=10.0)]), path)
    with pytest.raises(GroanlabError, match="--fs does not apply"):
        groanlab.read(path, fs=10.0)


# ------------------------------------------------------------------ units
@pytest.mark.parametrize("unit, si, factor", [
    ("g", "m/s^2", STANDARD_GRAVITY),  # standard gravity, not gram
    ("mg", "m/s^2", 1e-3 * STANDARD_GRAVITY),  # milli-g, not milligram
    ("Nm", "N m", 1.0),  # newton metre, not nanometre
    ("lb", "N", 0.45359237 * STANDARD_GRAVITY),  # pound-force on a rig, not mass
    ("mm/s²", "m/s^2", 1e-3), ("in/s^2", "m/s^2", 0.0254),
    ("kN", "N", 1e3), ("lbf", "N", 0.45359237 * STANDARD_GRAVITY),
    ("kip", "N", 1e3 * 0.45359237 * STANDARD_GRAVITY),
    ("kPa", "Pa", 1e3), ("bar", "Pa", 1e5), ("mbar", "Pa", 1e2),
    ("psi", "Pa", 0.45359237 * STANDARD_GRAVITY / 0.0254**2),
    ("mm/s", "m/s", 1e-3), ("in/s", "m/s", 0.0254), ("km/h", "m/s", 1 / 3.6),
    ("mph", "m/s", 1609.344 / 3600), ("rpm", "rad/s", 2 * math.pi / 60),
    ("rad/s", "rad/s", 1.0), ("in", "m", 0.0254), ("ft", "m", 0.3048),
    ("µm", "m", 1e-6), ("Pa", "Pa", 1.0), ("K", "K", 1.0),
    ("kgf", "N", STANDARD_GRAVITY),  # from the units library
])
def test_units_to_si(unit, si, factor):
    known = conversion(unit)
    assert known.unit == si and known.factor == pytest.approx(factor, rel=1e-12)
    assert known.offset == 0.0


@pytest.mark.parametrize("unit, values, kelvin", [
    ("°C", [0.0, 100.0], [273.15, 373.15]), ("degC", [-40.0], [233.15]),
    ("°F", [32.0, 212.0, -40.0], [273.15, 373.15, 233.15]), ("K", [300.0], [300.0]),
])
def test_temperatures_convert_with_their_offset(unit, values, kelvin):
    np.testing.assert_allclose(conversion(unit).apply(np.array(values)), kelvin, rtol=1e-13)


def test_unknown_unit_kept_with_a_warning_and_refused_by_analysis():
    text = "t [s],Pad accel X [counts],b [g]\n" + "".join(
        f"{k / 1000},{math.sin(k / 3)},{k % 7}\n" for k in range(200))
    path = _tmp(text)
    with pytest.warns(DataQualityWarning, match=r"unit 'counts' is not one groanlab can "):
        info = groanlab.inspect(path)
    pad, b = info.channels
    assert (pad.unit, pad.unit_original, pad.unit_si) == ("counts", "counts", False)
    assert (b.unit, b.unit_original, b.unit_si) == ("m/s^2", "g", True)
    from groanlab.analysis import analyze

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = groanlab.read(path)
    with pytest.raises(GroanlabError, match="'counts', which groanlab cannot convert"):
        analyze(rec, pad="Pad accel X")


def _stick_slip(n: int = 4000, fs: float = 2000.0):
    """Pad velocity, displacement and friction force of a 4 Hz stick-slip (SI)."""
    t = np.arange(n) / fs
    phase = (t * 4.0) % 1.0
    slip = phase > 0.6
    vel = np.where(slip, 0.02 * np.sin(np.pi * (phase - 0.6) / 0.4), 0.0)
    disp = np.cumsum(vel) / fs
    rng = np.random.default_rng(20)
    force = 1.4e4 * (0.9 + 0.1 * phase) + 5.0 * rng.standard_normal(n)  # loading, drops
    return t, vel, disp, force


def test_imperial_csv_analyses_to_the_numbers_of_its_si_copy(tmp_path):
    from groanlab.analysis import analyze

    t, vel, disp, force = _stick_slip()
    si = tmp_path / "si.csv"
    imperial = tmp_path / "imperial.csv"
    lbf = 0.45359237 * STANDARD_GRAVITY
    si.write_text("t [s],Pad vel [m/s],Pad disp [m],Friction force [N]\n" + "".join(
        f"{a!r},{b!r},{c!r},{d!r}\n" for a, b, c, d in zip(
            t.tolist(), vel.tolist(), disp.tolist(), force.tolist(), strict=True)))
    imperial.write_text("t [s],Pad vel [in/s],Pad disp [in],Friction force [kip]\n" + "".join(
        f"{a!r},{b / 0.0254!r},{c / 0.0254!r},{d / (1e3 * lbf)!r}\n"
        for a, b, c, d in zip(t.tolist(), vel.tolist(), disp.tolist(), force.tolist(),
                              strict=True)))
    info = groanlab.inspect(imperial)
    assert [c.unit_si for c in info.channels] == [True, True, True]
    assert [c.unit_original for c in info.channels] == ["in/s", "in", "kip"]
    results = []
    for path in (si, imperial):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rec = groanlab.read(path)
            results.append(analyze(rec, pad="Pad vel", force="Friction force").to_dict())
    a, b = results
    assert a["mean_force_drop"] == pytest.approx(1.4e3, rel=0.05)  # N, not kip
    for key in ("stick_slip_frequency_hz", "stick_fraction", "n_stick_phases",
                "mean_force_drop", "mean_force_period_s", "groan_frequency_hz"):
        assert a[key] is not None
        assert b[key] == pytest.approx(a[key], rel=1e-9), key


def test_channel_names_with_their_unit_are_accepted(tmp_path, capsys):
    from groanlab.analysis import analyze

    t, vel, _, force = _stick_slip()
    path = tmp_path / "rig.csv"
    path.write_text("t [s],Pad vel [m/s],Friction force [kN]\n" + "".join(
        f"{a!r},{b!r},{d / 1e3!r}\n" for a, b, d in zip(t.tolist(), vel.tolist(),
                                                         force.tolist(), strict=True)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = groanlab.read(path, channels=["Pad vel [m/s]", "Friction force [kN]"])
        assert rec.names == ["Pad vel", "Friction force"]
        assert rec["Friction force [kN]"] is rec["Friction force"]
        assert rec["Friction force [N]"] is rec["Friction force"]  # the SI unit too
        by_header = analyze(rec, pad="Pad vel [m/s]", force="Friction force [kN]")
        by_name = analyze(rec, pad="Pad vel", force="Friction force")
    assert by_header.to_dict()["mean_force_drop"] == by_name.to_dict()["mean_force_drop"]
    with pytest.raises(GroanlabError, match="no channel 'Pad vel \\(absent\\)'"):
        groanlab.read(path, channels=["Pad vel (absent)"])
    code = main(["analyze", str(path), "--pad", "Pad vel [m/s]", "--friction-force",
                 "Friction force [kN]", "--json"])
    assert code == 0


def test_cli_reading_verbs_take_fs_and_time_column(tmp_path, capsys):
    import json

    lines = [ln for ln in _csv_lines("ni_export.csv") if not ln.startswith("Interval")]
    path = tmp_path / "ni.csv"
    path.write_text("\n".join(lines) + "\n")
    assert main(["inspect", str(path)]) == 2
    assert "no time column" in capsys.readouterr().err
    assert main(["inspect", str(path), "--fs", "2000", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["channels"][0]["rate_hz"] == 2000.0
    assert info["time_source"] == "given sample rate (2000 Hz)"
    for verb in ("analyze", "view", "validate", "fit"):
        from groanlab.cli import build_parser

        parser = build_parser()
        extra = ["--fit", "k1=1:2"] if verb == "fit" else []
        args = parser.parse_args([verb, str(path), "--fs", "2000", "--time-column", "t",
                                  *extra])
        assert args.fs == 2000.0 and args.time_column == "t"
    with pytest.raises(SystemExit) as stop:
        main(["inspect", str(path), "--fs", "nan"])
    assert stop.value.code == 2
    assert "must be a finite rate > 0" in capsys.readouterr().err


def test_spec_keys_fs_and_time_column(tmp_path):
    from groanlab.validate.spec import load_spec

    spec = tmp_path / "s.toml"
    spec.write_text('recording = "r.csv"\nfs = 25600.0\ntime_column = "t_NI"\n'
                    '[model]\npreset = "caliper-disc-2dof"\n')
    loaded = load_spec(spec)
    assert loaded.fs == 25600.0 and loaded.time_column == "t_NI"
    from groanlab.validate.spec import command_line_overrides, spec_for_recording, with_overrides

    short = spec_for_recording("r.csv", command_line_overrides(
        model="caliper-disc-2dof", fs=2000.0, time_column="Zeit"))
    assert (short.fs, short.time_column) == (2000.0, "Zeit")
    assert with_overrides(loaded, command_line_overrides(fs=1000.0)).fs == 1000.0
    spec.write_text('recording = "r.csv"\nfs = -1\n[model]\npreset = "caliper-disc-2dof"\n')
    with pytest.raises(GroanlabError, match="fs must be > 0"):
        load_spec(spec)


@pytest.mark.slow  # compiles and runs the engine (6 min on the loaded 2-core machine)
def test_view_model_accepts_rounded_time_stamps(tmp_path, capsys):
    """``view --model`` needs a uniform pad channel: the Dewesoft ms times give one."""
    out = tmp_path / "dw.rrd"
    code = main(["view", str(DAQ / "dewesoft_ms.csv"), "--model", "caliper-disc-2dof",
                 "--rrd", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert out.stat().st_size > 0 and "give --pad" not in captured.err
    assert "resampled" not in captured.err


def test_day_first_start_time():
    text = "Start time: 17.03.2021 14:55:02.25\nTime [s],a\n0,1\n0.5,2\n1.0,3\n"
    rec = _read(_tmp(text))
    assert rec.start_ns == 1615992902250000000  # 2021-03-17T14:55:02.25Z


def test_catman_time_channel_name():
    rows = "".join(f"{k / 25600:.7f};{k % 3},5\n".replace(".", ",", 1) for k in range(50))
    text = "Messrate;25600 Hz\nZeit  1 - Standardmessrate;Kraft\ns;kN\n" + rows
    rec = _read(_tmp(text))
    assert rec.names == ["Kraft"] and rec["Kraft"].fs == 25600.0 and rec["Kraft"].n == 50
    assert rec["Kraft"].values[1] == pytest.approx(1.5e3)
    assert rec.meta["time_source"] == "column 'Zeit  1 - Standardmessrate [s]' (relative, s)"
