"""Validation against a rig-like recording of caliper-disc-2dof: the metrics discriminate."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from validate_rig import PISTON_AREA, PRESSURE_BAR, STRUCTURE

from groanlab.validate.compare import groan_frequency_pair, groan_lines, validate_model
from groanlab.validate.metrics import METRICS
from groanlab.validate.spec import load_spec, with_overrides


@pytest.fixture(scope="module")
def outcomes(rig_dir):
    spec = load_spec(rig_dir / "spec.toml")
    delta = STRUCTURE["mu_s"] - STRUCTURE["mu_k"]
    cases = {"own": {}, "k1_halved": {"k1": STRUCTURE["k1"] / 2},
             "delta_mu_doubled": {"mu_s": STRUCTURE["mu_k"] + 2 * delta}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {name: validate_model(with_overrides(spec, {"model": {"params": p}}))
                for name, p in cases.items()}


def test_own_model_passes_every_metric(outcomes):
    result = outcomes["own"].result
    assert result["verdict"] == "pass", result["failed"]
    assert set(result["metrics"]) == set(METRICS)
    metrics = result["metrics"]
    # the same trajectory seen through other sensors: features agree far inside tolerance
    assert abs(metrics["stick_slip_frequency_error"]["value"]) < 0.01
    assert abs(metrics["stick_fraction_difference"]["value"]) < 0.01
    assert metrics["rms_ratio_pad_accel"]["value"] == pytest.approx(1.0, abs=0.01)
    assert metrics["nrmse_aligned"]["value"] < 0.05
    for row in metrics.values():
        assert set(row) >= {"value", "tolerance", "pass", "uncertainty", "unit",
                            "description"}


def test_the_model_is_detected_with_the_measurements_smoothing(outcomes):
    own = outcomes["own"]
    measured, simulated = own.analyses["measured"].stick, own.analyses["simulated"].stick
    detection = own.result["settings"]["conditioning"]["detection"]
    assert detection["lowpass_hz"] == measured.lowpass_hz
    assert simulated.lowpass_hz == measured.lowpass_hz
    assert simulated.resonance_hz == measured.resonance_hz


def test_limit_cycle_segments_come_from_the_whole_windows_cycles(outcomes):
    from groanlab.validate.compare import cycle_segment_values, observe
    from groanlab.validate.metrics import segment_bounds

    own = outcomes["own"]
    meas = observe(own.analyses["measured"], own.measured)
    sim = observe(own.analyses["simulated"], own.simulated)
    pad = own.measured.by_role("pad_accel")
    values = cycle_segment_values(meas, sim, segment_bounds(pad.t0, pad.t_end, 4))
    # the same motion seen through other sensors: every segment's mean cycle agrees
    assert len(values) == 4 and max(values) < 0.05
    row = own.result["metrics"]["limit_cycle_distance"]
    assert row["uncertainty"] < 0.1 * row["tolerance"]


def test_conditions_come_from_recorded_pressure_and_wheel_speed(outcomes):
    model = outcomes["own"].result["model"]
    assert model["conditions"]["normal_force"] == pytest.approx(
        PRESSURE_BAR * 1e5 * PISTON_AREA, rel=2e-3)
    assert model["conditions"]["sliding_speed"] == pytest.approx(0.02, rel=2e-3)
    assert "brake_pressure" in model["condition_sources"]["normal_force"]
    assert "wheel_speed" in model["condition_sources"]["sliding_speed"]


def test_k1_halved_fails_on_frequency_and_amplitude(outcomes):
    result = outcomes["k1_halved"].result
    assert result["verdict"] == "fail"
    failed = set(result["failed"])
    assert {"stick_slip_frequency_error", "groan_frequency_error", "mean_stick_error",
            "mean_slip_error", "rms_ratio_pad_accel", "psd_log_spectral_distance",
            "limit_cycle_distance", "nrmse_aligned"} <= failed
    assert "r200_difference" not in failed  # all energy below 200 Hz either way


def test_delta_mu_doubled_fails_on_stick_and_amplitude(outcomes):
    result = outcomes["delta_mu_doubled"].result
    assert result["verdict"] == "fail"
    failed = set(result["failed"])
    assert {"stick_slip_frequency_error", "mean_stick_error", "stick_fraction_difference",
            "rms_ratio_pad_accel", "rms_ratio_disc_accel", "limit_cycle_distance"} <= failed
    # the slips last about as long: this is not a stiffness error
    assert "mean_slip_error" not in failed


def test_result_is_json_in_the_design_shape(outcomes):
    result = outcomes["own"].result
    text = json.dumps(result, allow_nan=True)
    back = json.loads(text)
    assert back["verdict"] in ("pass", "fail")
    assert back["model"]["name"] == "caliper-disc-2dof"
    assert back["model"]["friction"] == "coulomb"
    assert back["recording"]["fs_hz"] == 4000.0
    assert set(back["software"]) >= {"groanlab", "numpy", "scipy"}


def test_disabled_metrics_are_left_out_and_tolerances_apply(rig_dir):
    spec = with_overrides(load_spec(rig_dir / "spec.toml"), {"metrics": {
        "psd_log_spectral_distance": {"enabled": False},
        "mean_stick_error": 1e-12}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = validate_model(spec).result
    assert "psd_log_spectral_distance" not in result["metrics"]
    assert result["metrics"]["mean_stick_error"]["tolerance"] == 1e-12
    # the stick phases' edges are interpolated: the sensor noise moves them a little
    assert result["metrics"]["mean_stick_error"]["status"] != "pass"
    assert result["failed"] + result["undecided"] == ["mean_stick_error"]
    assert result["verdict"] == result["metrics"]["mean_stick_error"]["status"]


def test_two_lines_within_a_decibel_are_either_the_groan_frequency():
    f = np.arange(0.0, 1000.0, 1.0)
    lines = {518.0: 1.0, 645.0: 10 ** (-0.4 / 10), 771.0: 10 ** (-3 / 10)}
    S = np.full(f.size, 1e-6)
    for line, level in lines.items():
        S[f == line] = level
    assert groan_lines(f, S) == [518.0, 645.0]  # 771 Hz is 3 dB down
    measured = {"groan_frequency_hz": 645.0, "groan_lines_hz": [645.0, 518.0]}
    model = {"groan_frequency_hz": 518.0, "groan_lines_hz": [518.0, 645.0]}
    assert groan_frequency_pair(measured, model) == (645.0, 645.0)
    # a model whose only line is elsewhere is compared with the nearest measured one
    assert groan_frequency_pair(measured, {"groan_frequency_hz": 700.0}) == (645.0, 700.0)


def test_a_window_too_short_for_r200_leaves_it_out_with_the_reason(rig_dir):
    # 0.8 s at the 2 Hz high-pass: one piece of 0.5 s, none to take its spread over
    spec = with_overrides(load_spec(rig_dir / "spec.toml"),
                          {"analysis": {"from": 1.0, "to": 1.8}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = validate_model(spec).result
    assert "r200_difference" not in result["metrics"]
    assert "0.5 s" in result["not_applicable"]["r200_difference"]
    assert set(result["metrics"]) == set(METRICS) - {"r200_difference"}
    # the whole 4 s window gives it, over four pieces of 1 s
    assert "r200_difference" in validate_model(rig_dir / "spec.toml").result["metrics"]
