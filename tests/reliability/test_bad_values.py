"""Bad values of numeric parameters, deep nesting and huge models: exit 2, never 3."""

from __future__ import annotations

import resource
import time

import pytest

from groanlab.cli import main

DEEP = "x = " + "[" * 50_000 + "]" * 50_000 + "\n"


def _one_error(capsys, code: int, *, named: str) -> None:
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("error: ") and named in err[0], err


def _model(tmp_path, text: str):
    path = tmp_path / "model.toml"
    path.write_text(text, encoding="utf-8")
    return str(path)


@pytest.mark.parametrize("value", ['"heavy"', "{ a = 1 }", "[1, 2]"])
def test_a_string_or_table_for_a_numeric_model_parameter_is_exit_2(tmp_path, capsys, value):
    text = (f"name = \"m\"\n[params]\nm = {value}\n[[masses]]\nname = \"m\"\nmass = \"m\"\n")
    _one_error(capsys, main(["simulate", _model(tmp_path, text)]), named="model.toml")


@pytest.mark.parametrize("verb", ["simulate", "validate"])
def test_deeply_nested_toml_is_exit_2(tmp_path, capsys, verb):
    _one_error(capsys, main([verb, _model(tmp_path, DEEP)]), named="model.toml")


def test_deeply_nested_channel_map_is_exit_2(tmp_path, capsys):
    rec = tmp_path / "r.csv"
    rec.write_text("t,x\n0,1\n0.1,2\n0.2,3\n")
    path = _model(tmp_path, DEEP)
    _one_error(capsys, main(["analyze", str(rec), "--channels", path]), named="--channels")


def test_a_10000_dof_model_is_refused_before_any_matrix_is_built(tmp_path, capsys):
    n = 10_000
    rows = ",\n".join("[" + ", ".join("1.0" if i == j else "0.0" for j in range(n)) + "]"
                      for i in range(3))  # three rows are enough to claim the size
    names = ", ".join(f'"q{i}"' for i in range(n))
    text = f'name = "big"\ndof_names = [{names}]\nM = [{rows}]\n'

    path = _model(tmp_path, text)
    _one_error(capsys, main(["simulate", path]), named="256")
    from groanlab.errors import ParameterError
    from groanlab.models.toml import load_model

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = time.monotonic()
    with pytest.raises(ParameterError, match="10000 degrees of freedom"):
        load_model(path)
    assert time.monotonic() - start < 10
    grown_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert grown_kib < 200_000  # well under 1 GB


@pytest.mark.parametrize("args", [
    ["analyze", "REC", "--from", "nan"],
    ["analyze", "REC", "--to", "inf"],
    ["simulate", "minimal-1dof", "--duration", "nan"],
])
def test_non_finite_numbers_on_the_command_line_are_usage_errors(tmp_path, capsys, args):
    rec = tmp_path / "r.csv"
    rec.write_text("t,x\n0,1\n0.1,2\n0.2,3\n")
    with pytest.raises(SystemExit) as stop:
        main([str(rec) if a == "REC" else a for a in args])
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a finite number" in err[0], err


def test_a_simulation_too_long_to_hold_is_exit_2(capsys):
    code = main(["simulate", "minimal-1dof", "--duration", "1e9", "--fs", "1e9"])
    _one_error(capsys, code, named="samples")
