"""``save_model`` writes valid TOML for any name: ``load_model`` reads it back exactly."""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from groanlab.models.presets import preset
from groanlab.models.toml import load_model, save_model

#: Any text a str can hold in a UTF-8 file (no lone surrogates), controls included.
NAMES = st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=40)
BASE = preset("minimal-1dof")


@settings(max_examples=300, deadline=None, derandomize=True)
@given(name=NAMES, sensor=NAMES)
def test_any_model_and_sensor_name_round_trips(name, sensor):
    sensors = {sensor: next(iter(BASE.sensors.values()))}
    model = dataclasses.replace(BASE, name=name, sensors=sensors, rebuild=None)
    with tempfile.TemporaryDirectory() as folder:
        path = save_model(model, Path(folder) / "model.toml")
        back = load_model(path)
    assert back.name == name
    assert list(back.sensors) == [sensor]


def test_every_control_character_is_escaped_in_the_file(tmp_path):
    name = "".join(chr(c) for c in (*range(0x20), 0x7F, 0x85, 0x9F)) + '"\\end'
    model = dataclasses.replace(BASE, name=name, rebuild=None)
    text = save_model(model, tmp_path / "m.toml").read_text(encoding="utf-8")
    assert all(ch == "\n" or ch.isprintable() for ch in text)
    assert load_model(tmp_path / "m.toml").name == name
