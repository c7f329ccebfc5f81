"""No terminal escape sequence read from a file or an argument reaches the terminal.

Every line groanlab prints (names, paths, units, warnings, errors) escapes control
characters as ``inspect`` documents (``groanlab.cli.common.safe_text``): ESC becomes
the four characters ``\\x1b``, BEL ``\\x07``.
"""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.cli import main
from groanlab.cli.common import safe_lines, safe_text

OSC8 = "\x1b]8;;https://evil.example/\x07click\x1b]8;;\x07"
CLEAR = "\x1b[2J"
CONTROLS = [chr(c) for c in (*range(0x20), 0x7F, *range(0x80, 0xA0))]


def _no_controls(text: str) -> None:
    bad = {hex(ord(ch)) for ch in text if ch in CONTROLS and ch != "\n"}
    assert not bad, f"control characters printed: {sorted(bad)}"


def test_safe_text_escapes_every_control_character():
    for ch in CONTROLS:
        assert safe_text(f"a{ch}b").isprintable(), repr(ch)
    assert safe_text(OSC8) == "\\x1b]8;;https://evil.example/\\x07click\\x1b]8;;\\x07"
    assert safe_lines(f"one {CLEAR}\ntwo\x07") == "one \\x1b[2J\ntwo\\x07"
    assert safe_text("µm/s² Ω ü") == "µm/s² Ω ü"  # printable text is untouched


def test_a_missing_file_with_escapes_in_its_path_is_one_escaped_error(tmp_path, capsys):
    path = tmp_path / f"no{CLEAR}such{OSC8}.csv"
    assert main(["inspect", str(path)]) == 2
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "\\x1b[2J" in lines[0]
    _no_controls(out.err + out.out)


def test_an_unknown_argument_with_escapes_is_escaped(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["inspect", "--bogus" + CLEAR])
    assert stop.value.code == 2
    _no_controls(capsys.readouterr().err)


def test_names_and_units_read_from_a_file_are_escaped(tmp_path, capsys):
    t = np.arange(2000) / 1000.0
    lines = [f"time [s],pad{OSC8} [m/s^2],disc [V{CLEAR}]"]
    lines += [f"{x:.3f},{np.sin(40 * x):.5f},{np.cos(40 * x):.5f}" for x in t]
    path = tmp_path / "hostile.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    for verb in (["inspect", str(path)], ["analyze", str(path)]):
        main(verb)
        out = capsys.readouterr()
        _no_controls(out.out + out.err)
        assert "\\x1b" in out.out + out.err


def test_the_model_name_printed_by_simulate_is_escaped(tmp_path, capsys):
    from groanlab.models.presets import preset
    from groanlab.models.toml import save_model

    path = tmp_path / "model.toml"
    save_model(preset("minimal-1dof"), path)
    text = path.read_text(encoding="utf-8").replace(
        'name = "minimal-1dof"', 'name = "m\\u001b]8;;https://evil.example/\\u0007x\\u001b[2J"')
    path.write_text(text.replace('preset = "minimal-1dof"\n', ""), encoding="utf-8")
    assert main(["simulate", str(path), "--duration", "1"]) == 0
    out = capsys.readouterr()
    _no_controls(out.out + out.err)
    assert "m\\x1b]8;;https://evil.example/\\x07x\\x1b[2J" in out.out
