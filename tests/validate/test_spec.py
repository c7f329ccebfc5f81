"""Validation spec parsing: schema, defaults, and errors that name the line."""

from __future__ import annotations

from pathlib import Path

import pytest

from groanlab.errors import GroanlabError
from groanlab.validate.metrics import METRICS
from groanlab.validate.spec import DEFAULT_TRANSIENT_S, load_spec, spec_from_dict
from groanlab.validate.tomlcheck import key_line

GOOD = """\
recording = "runs/run1.csv"

[channels.pad_accel]
source = "pad_acc"
sensitivity = 100
sensitivity_unit = "mV/g"
sign = -1

[channels]
disc_accel = { source = "disc_acc", unit = "g" }

[analysis]
from = 0.5
to = 4.5
highpass_hz = 5

[model]
preset = "caliper-disc-2dof"
friction = "coulomb"
params = { k1 = 12000, F = 10 }

[conditions]
piston_area = 1.2e-3

[metrics]
stick_slip_frequency_error = 0.02
psd_log_spectral_distance = { tolerance = 4.0, band_hz = [5, 300] }
nrmse_aligned = { enabled = false }

[outputs]
report = "out/report"
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_a_good_spec_is_read_with_defaults(tmp_path):
    spec = load_spec(write(tmp_path, GOOD))
    assert spec.recordings == (str(tmp_path / "runs/run1.csv"),)
    pad = spec.channels["pad_accel"]
    assert pad.sensitivity == 100 and pad.sign == -1 and pad.source == "pad_acc"
    assert spec.channels["disc_accel"].unit == "g"
    assert (spec.t_from, spec.t_to, spec.highpass_hz) == (0.5, 4.5, 5.0)
    assert spec.model.preset == "caliper-disc-2dof" and spec.model.params == {"k1": 12000.0,
                                                                             "F": 10.0}
    assert spec.model.transient_s == DEFAULT_TRANSIENT_S
    assert spec.conditions == {"piston_area": 1.2e-3}
    assert spec.metrics["stick_slip_frequency_error"].tolerance == 0.02
    assert spec.metrics["psd_log_spectral_distance"].band_hz == (5.0, 300.0)
    assert not spec.metrics["nrmse_aligned"].enabled
    assert spec.metrics["nrmse_aligned"].tolerance == METRICS["nrmse_aligned"].tolerance
    assert spec.metrics["mean_stick_error"].tolerance == METRICS["mean_stick_error"].tolerance
    assert spec.report == tmp_path / "out/report" and spec.rrd is None


@pytest.mark.parametrize(("old", "new", "line", "match"), [
    ("sign = -1", "sgn = -1", 7, "unknown key 'sgn'"),
    ("highpass_hz = 5", 'highpass_hz = "5"', 15, "highpass_hz must be a number"),
    ("preset = \"caliper-disc-2dof\"", "preset = 3", 18, "preset must be a non-empty string"),
    ("params = { k1 = 12000, F = 10 }", "params = { k1 = 12000, F = true }", 20,
     "F must be a number"),
    ("piston_area = 1.2e-3", "piston_aera = 1.2e-3", 23, "unknown key 'piston_aera'"),
    ("nrmse_aligned = { enabled = false }", "nrmse = 0.3", 28, "unknown key 'nrmse'"),
    ("band_hz = [5, 300]", "band_hz = [300, 5]", 27, "band_hz"),
    ("to = 4.5", "to = 0.1", 14, "must be after from"),
    ("sensitivity_unit = \"mV/g\"", "sensitivity_unit = \"mV/furlong\"", 6,
     "unknown sensitivity unit"),
    ('report = "out/report"', 'reprot = "out/report"', 31, "unknown key 'reprot'"),
])
def test_spec_errors_name_the_line(tmp_path, old, new, line, match):
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(GroanlabError, match=match) as err:
        load_spec(path)
    assert f"spec.toml line {line}:" in str(err.value)
    assert "\n" not in str(err.value)


def test_top_level_unknown_key_and_syntax_errors(tmp_path):
    with pytest.raises(GroanlabError, match=r"line 2: unknown key 'modle'"):
        load_spec(write(tmp_path, 'recording = "a.csv"\n[modle]\npreset = "x"\n'))
    with pytest.raises(GroanlabError, match=r"not valid TOML.*line 2"):
        load_spec(write(tmp_path, 'recording = "a.csv"\n[model\n'))
    with pytest.raises(GroanlabError, match="'recording' is required"):
        load_spec(write(tmp_path, '[model]\npreset = "x"\n'))
    with pytest.raises(GroanlabError, match=r"exactly one of model\.preset or model\.file"):
        load_spec(write(tmp_path, 'recording = "a.csv"\n[model]\nfriction = "coulomb"\n'))
    with pytest.raises(GroanlabError, match="no such file"):
        load_spec(tmp_path / "missing.toml")


def test_key_line_finds_headers_dotted_and_inline_keys():
    text = GOOD + '\n[model.params]\n"k 2" = 3\nsensor.noise_rms = 0.1\n'
    assert key_line(text, ("channels", "pad_accel", "sign")) == 7
    assert key_line(text, ("channels", "disc_accel", "unit")) == 10
    assert key_line(text, ("model", "params", "F")) == 20
    assert key_line(text, ("model", "params", "k 2")) == 34
    assert key_line(text, ("model", "params", "sensor", "noise_rms")) == 35
    assert key_line(text, ("nothing",)) is None


def test_spec_from_dict_checks_the_same_schema(tmp_path):
    spec = spec_from_dict({"recording": "r.csv", "model": {"preset": "minimal-1dof"}},
                          base_dir=tmp_path)
    assert spec.recordings == (str(tmp_path / "r.csv"),)
    with pytest.raises(GroanlabError, match=r"^command line: \[model\] unknown key 'bogus'"):
        spec_from_dict({"recording": "r.csv", "model": {"preset": "x", "bogus": 1}},
                       name="command line")


def test_globs_and_folders_expand(tmp_path):
    for name in ("b.csv", "a.csv", ".hidden"):
        (tmp_path / name).write_text("t,x\n0,1\n")
    spec = spec_from_dict({"recording": str(tmp_path / "*.csv"), "model": {"preset": "x"}})
    assert [p.name for p in spec.recording_paths()] == ["a.csv", "b.csv"]
    spec = spec_from_dict({"recording": str(tmp_path), "model": {"preset": "x"}})
    assert [p.name for p in spec.recording_paths()] == ["a.csv", "b.csv"]
    spec = spec_from_dict({"recording": str(tmp_path / "*.mcap"), "model": {"preset": "x"}})
    with pytest.raises(GroanlabError, match="matches no file"):
        spec.recording_paths()


def test_with_params_updates_model_and_raw():
    spec = spec_from_dict({"recording": "r.csv", "model": {"preset": "x",
                                                           "params": {"k1": 1.0}}})
    fitted = spec.with_params({"k1": 2.0, "F": 3.0})
    assert fitted.model.params == {"k1": 2.0, "F": 3.0}
    assert fitted.raw["model"]["params"] == {"k1": 2.0, "F": 3.0}
    assert spec.model.params == {"k1": 1.0}


def test_metrics_option_scores_exactly_the_named_metrics_with_the_spec_tolerances():
    from groanlab.validate.calibrate import chosen_metrics, metric_residuals
    from groanlab.validate.spec import parse_metric_names, select_metrics

    spec = spec_from_dict({"recording": "r.csv", "model": {"preset": "caliper-disc-2dof"},
                           "metrics": {"stick_fraction_difference": 0.02,
                                       "nrmse_aligned": {"enabled": False}}})
    names = parse_metric_names(["stick_fraction_difference,rms_ratio_pad_accel",
                                "nrmse_aligned"])
    assert names == ("stick_fraction_difference", "rms_ratio_pad_accel", "nrmse_aligned")
    chosen = select_metrics(spec, names)
    assert {n for n, m in chosen.metrics.items() if m.enabled} == set(names)
    assert chosen.metrics["stick_fraction_difference"].tolerance == 0.02
    assert chosen.raw["metrics"]["psd_log_spectral_distance"]["enabled"] is False
    assert select_metrics(spec, None) is spec
    # the fit's cost: exactly the enabled metrics, each deviation over its tolerance
    assert "nrmse_aligned" not in chosen_metrics(spec)
    values = {"stick_fraction_difference": (-0.01, 0, 0), "rms_ratio_pad_accel": (1.6, 0, 0),
              "nrmse_aligned": (float("nan"), 0, 0)}
    r = metric_residuals(values, names, [0.02, 0.3, 0.6])
    assert r[:2] == pytest.approx([-0.5, 2.0]) and r[2] == 1e3
    for bad in (["no_such_metric"], [" , "]):
        with pytest.raises(GroanlabError, match=r"^metrics: "):
            parse_metric_names(bad)
