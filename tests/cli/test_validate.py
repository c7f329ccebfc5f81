"""``groanlab validate`` and ``groanlab fit`` on rig-like recordings: exit codes, JSON, files."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import pytest

from groanlab.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validate"))
from validate_rig import STRUCTURE, rig_recording, spec_text


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli_rig")
    rig_recording(folder / "rig.csv", seed=3)
    rig_recording(folder / "si.csv", seed=4, raw=False)
    (folder / "spec.toml").write_text(spec_text("rig.csv"), encoding="utf-8")
    return folder


def run(argv, capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_spec_passes_with_exit_0_and_json(rig, capsys):
    code, out, err = run(["validate", str(rig / "spec.toml"), "--json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["verdict"] == "pass" and data["failed"] == []
    assert data["metrics"]["stick_slip_frequency_error"]["tolerance"] == 0.05


def test_an_undecided_verdict_exits_1_and_is_listed(rig, capsys, tmp_path):
    _, out, _ = run(["validate", str(rig / "spec.toml"), "--json"], capsys)
    rows = json.loads(out)["metrics"]
    name, row = next((n, r) for n, r in rows.items()
                     if r["rule"] == "abs" and r["uncertainty"] and r["uncertainty"] > 0)
    # a tolerance inside |v| +- 2u: the data cannot tell
    tolerance = abs(row["value"]) + row["uncertainty"]
    spec = tmp_path / "undecided.toml"
    spec.write_text(spec_text(str(rig / "rig.csv"), extra=f"[metrics]\n{name} = {tolerance!r}\n"),
                    encoding="utf-8")
    code, out, _ = run(["validate", str(spec), "--json"], capsys)
    data = json.loads(out)
    assert code == 1
    assert data["verdict"] == "undecided" and data["failed"] == []
    assert data["undecided"] == [name] and data["metrics"][name]["status"] == "undecided"
    code, out, _ = run(["validate", str(spec)], capsys)
    assert code == 1 and f"0 failed / 1 undecided; undecided: {name}" in out


def test_set_overrides_the_spec_and_fails_with_exit_1(rig, capsys):
    code, out, _ = run(["validate", str(rig / "spec.toml"), "--set", "k1=5000"], capsys)
    assert code == 1
    assert "verdict: FAIL" in out and "stick_slip_frequency_error" in out


def test_short_form_with_channels_and_window(rig, capsys):
    code, out, err = run(["validate", str(rig / "si.csv"), "--model", "caliper-disc-2dof",
                          "--set", *(f"{k}={v}" for k, v in STRUCTURE.items()), "F=10",
                          "v_belt=0.02", "--pad", "a_caliper", "--disc", "a_rotor",
                          "--from", "0.5", "--to", "3.5", "--json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["recording"]["t_from_s"] == pytest.approx(0.5)
    assert data["recording"]["t_to_s"] == pytest.approx(3.5)
    assert data["model"]["condition_sources"] == {}
    assert data["model"]["conditions"]["normal_force"] == 10.0


def test_human_output_is_a_metric_table(rig, capsys):
    code, out, _ = run(["validate", str(rig / "si.csv"), "--model", "caliper-disc-2dof",
                        "--set", "F=10", "v_belt=0.02", "k1=20000",
                        *(f"{k}={v}" for k, v in STRUCTURE.items() if k != "k1"),
                        "--pad", "a_caliper", "--disc", "a_rotor"], capsys)
    assert code == 1
    lines = out.splitlines()
    assert lines[0].startswith("recording: ") and "4 s at 4000 Hz" in lines[0]
    assert any(ln.startswith("stick_slip_frequency_error") and ln.endswith("FAIL")
               for ln in lines)
    assert lines[-1].startswith("verdict: FAIL (") and "failed: stick_slip" in lines[-1]


@pytest.mark.parametrize(("args", "message"), [
    (["validate", "{d}/missing.csv", "--model", "caliper-disc-2dof"], "no such file"),
    (["validate", "{d}/si.csv", "--model", "no-such-preset"], "no-such-preset"),
    (["validate", "{d}/spec.toml", "--set", "bogus=1"], "bogus"),
    (["validate", "{d}/spec.toml", "--pad", "nope"], "nope"),
    (["validate", "{d}/rig.csv"], "--model"),
    (["validate", "{d}/spec.toml", "--set", "k1=abc"], "k1"),
    (["fit", "{d}/spec.toml", "--fit", "k9=1:2"], "k9"),
    (["fit", "{d}/spec.toml", "--fit", "k1=2:1"], "LOW < HIGH"),
])
def test_bad_input_exits_2_with_one_error_line(rig, capsys, args, message):
    code, _out, err = run([a.format(d=rig) for a in args], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len([ln for ln in lines if ln.startswith("error:")]) == 1, err
    assert message in lines[-1] and "Traceback" not in err


def test_spec_error_names_the_line(rig, capsys):
    bad = rig / "bad.toml"
    bad.write_text(spec_text("rig.csv", extra="transient_s = 'long'\n"), encoding="utf-8")
    code, _, err = run(["validate", str(bad)], capsys)
    assert code == 2
    line = spec_text("rig.csv", extra="transient_s = 'long'\n").splitlines().index(
        "transient_s = 'long'") + 1
    assert f"bad.toml line {line}: [model] transient_s must be a number" in err


def test_report_and_rrd_are_written(rig, capsys, tmp_path):
    code, _out, err = run(["validate", str(rig / "spec.toml"), "--report",
                          str(tmp_path / "rep"), "--rrd", str(tmp_path / "v.rrd")], capsys)
    assert code == 0, err
    assert (tmp_path / "v.rrd").stat().st_size > 0
    for name in ("report.html", "results.json", "junit.xml"):
        assert (tmp_path / "rep" / name).is_file()
    assert json.loads((tmp_path / "rep" / "results.json").read_text())["verdict"] == "pass"


def test_fit_recovers_k1_and_writes_a_spec_that_validates(rig, capsys, tmp_path):
    fitted = tmp_path / "sub" / "fitted.toml"
    start = 1.3 * STRUCTURE["k1"]
    code, out, err = run(["fit", str(rig / "spec.toml"), "--set", f"k1={start}",
                          "--fit", "k1=5000:20000", "--global-points", "4", "--workers", "2",
                          "-o", str(fitted), "--json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    k1 = data["params"]["k1"]
    assert k1["start"] == start
    assert k1["value"] == pytest.approx(STRUCTURE["k1"], rel=0.05)
    assert k1["identifiable"] and 0 < k1["uncertainty"] < 0.05 * k1["value"]
    assert data["spec_written"] == str(fitted)
    code, out, err = run(["validate", str(fitted), "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["model"]["params"]["k1"] == pytest.approx(k1["value"])
    assert data["validation"] == {"verdict": "pass", "failed": [], "undecided": []}
    assert data["fitted"] == ["k1"] and data["warnings"] == []


def test_a_user_model_toml_validates_like_its_preset(rig, capsys, tmp_path):
    from groanlab.models.presets import preset
    from groanlab.models.toml import save_model

    model_file = tmp_path / "my_caliper.toml"
    save_model(preset("caliper-disc-2dof", F=10.0, v_belt=0.02, **STRUCTURE), model_file)
    code, out, err = run(["validate", str(rig / "si.csv"), "--model", str(model_file),
                          "--pad", "a_caliper", "--disc", "a_rotor", "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["model"]["params"]["k1"] == STRUCTURE["k1"]


def test_batch_from_a_glob_with_reports_index_and_resume(capsys, tmp_path):
    runs = tmp_path / "runs"
    runs.mkdir()
    for i in range(2):
        rig_recording(runs / f"run{i}.csv", seed=30 + i, raw=False, duration=2.0, fs=2000.0)
    args = ["validate", str(runs / "*.csv"), "--model", "caliper-disc-2dof",
            "--set", *(f"{k}={v}" for k, v in STRUCTURE.items()), "F=10", "v_belt=0.02",
            "--pad", "a_caliper", "--disc", "a_rotor", "--report", str(tmp_path / "rep"),
            "--workers", "1"]
    code, out, err = run(args, capsys)
    assert code == 0, err
    assert out.splitlines()[-1] == "2/2 pass, 0 fail, 0 undecided, 0 error; verdict: PASS"
    index = (tmp_path / "rep" / "index.html").read_text(encoding="utf-8")
    reports = sorted((tmp_path / "rep").glob("runs_run*/report.html"))
    assert len(reports) == 2
    for report in reports:
        assert report.parent.name in index
    code, out, err = run([*args, "--json"], capsys)
    data = json.loads(out)
    assert code == 0 and data["n_resumed"] == 2 and data["n_pass"] == 2


def test_a_batch_where_no_recording_can_be_read_exits_2_and_keeps_the_index(capsys, tmp_path):
    runs = tmp_path / "runs"
    runs.mkdir()
    for i in range(2):
        (runs / f"broken{i}.csv").write_bytes(b"\x00\x01 not a csv \xff" * 20)
    args = ["validate", str(runs / "*.csv"), "--model", "caliper-disc-2dof",
            "--pad", "a_caliper", "--disc", "a_rotor", "--report", str(tmp_path / "rep"),
            "--workers", "1"]
    code, out, err = run(args, capsys)
    assert code == 2
    assert err.startswith("error: ") and len(err.strip().splitlines()) == 1
    assert "no recording of the batch could be validated (2 errors; first: " in err
    assert "broken0.csv" in err
    assert (tmp_path / "rep" / "index.html").exists()
    assert "0/2 pass, 0 fail, 0 undecided, 2 error" in out
