"""Conditions of a campaign: pattern fields, side table, metadata, channels; precedence."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.campaign.conditions import (
    channel_conditions,
    compile_pattern,
    merge_conditions,
    metadata_conditions,
    side_row,
    side_table,
    written_value,
)
from groanlab.errors import GroanlabError
from groanlab.recording import Recording, Signal


def test_pattern_fields_are_kept_as_written():
    p = compile_pattern("p{pressure}_T{temperature}_run{n}")
    assert p.fields == ("pressure", "temperature", "n")
    assert p.match("rig/p12.5_T80_run3.csv") == {"pressure": 12.5, "temperature": 80, "n": 3}
    assert p.match("p12_Tcold_run3.mcap") == {"pressure": 12, "temperature": "cold", "n": 3}
    assert p.match("other_name.csv") is None


def test_pattern_with_a_slash_matches_the_relative_path():
    p = compile_pattern("{direction}/p{pressure}_run{n}")
    assert p.match("reverse/p5_run2.mat") == {"direction": "reverse", "pressure": 5, "n": 2}
    assert p.match("p5_run2.mat") is None


@pytest.mark.parametrize("text", ["no_fields", "{a}_{a}", "{groan}_{n}"])
def test_bad_patterns_are_refused(text):
    with pytest.raises(GroanlabError, match="--pattern"):
        compile_pattern(text, reserved=("groan",))


def test_written_values():
    assert written_value("2,5") == 2.5 and written_value("-3") == -3
    assert written_value("1e5") == 1e5 and written_value("") is None
    assert written_value("fwd") == "fwd" and written_value(float("nan")) is None


def test_precedence_side_then_pattern_then_metadata_then_channels(tmp_path):
    side = tmp_path / "side.csv"
    side.write_text("path,pressure,operator\nrun1.csv,7,anna\n", encoding="utf-8")
    table = side_table(str(side))
    merged = merge_conditions([
        ("side", side_row(table, "folder/run1.csv")),
        ("pattern", {"pressure": 5, "temperature": 80}),
        ("metadata", {"brake_pressure_pa": 2e5}),
        ("channels", {"brake_pressure_pa": 3e5, "disc_temperature_k": 350.0}),
    ])
    assert merged["pressure"] == 7 and merged["pressure_source"] == "side"
    assert merged["operator"] == "anna"
    assert merged["temperature"] == 80 and merged["temperature_source"] == "pattern"
    assert merged["brake_pressure_pa"] == 2e5 and merged["brake_pressure_pa_source"] == "metadata"
    assert merged["disc_temperature_k"] == 350.0
    assert merged["disc_temperature_k_source"] == "channels"


def test_side_table_without_a_key_column_is_refused(tmp_path):
    side = tmp_path / "side.csv"
    side.write_text("pressure,temperature\n5,20\n", encoding="utf-8")
    with pytest.raises(GroanlabError, match="no key column"):
        side_table(str(side))


def test_direction_from_a_field_or_the_sign_of_wheel_speed():
    assert merge_conditions([("pattern", {"direction": "rev"})])["direction"] == "reverse"
    got = merge_conditions([("channels", {"wheel_speed_rad_s": -0.4})])
    assert got["direction"] == "reverse" and got["direction_source"] == "wheel_speed_rad_s sign"
    assert merge_conditions([("channels", {"wheel_speed_rad_s": 0.4})])["direction"] == "forward"


def test_channel_conditions_are_medians_in_si_only():
    n = 1000
    rec = Recording([
        Signal("Pad accel X", np.zeros(n), unit="m/s^2", fs=1000.0, meta={"role": "pad_accel"}),
        Signal("Brake pressure", np.full(n, 2.0e5), unit="Pa", fs=1000.0,
               meta={"role": "brake_pressure"}),
        Signal("Disc temperature", np.full(n, 3.2), unit="V", fs=1000.0,
               meta={"role": "temperature"}),
        Signal("Wheel speed", np.r_[np.full(n - 1, -0.5), np.nan], unit="rad/s", fs=1000.0,
               meta={"role": "wheel_speed"}),
    ])
    assert channel_conditions(rec) == {"brake_pressure_pa": 2.0e5, "wheel_speed_rad_s": -0.5}
    assert metadata_conditions({"sliding_speed": 0.01, "brake_pressure": "3e5", "x": 1}) == \
        {"sliding_speed_m_s": 0.01, "brake_pressure_pa": 3e5}
