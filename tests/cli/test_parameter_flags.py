"""Library errors name the library's arguments; the command line shows its own flags."""

from __future__ import annotations

import argparse
import pickle

import numpy as np
import pytest

import groanlab
from groanlab.cli import as_flags, build_parser, main
from groanlab.errors import ChannelError, GroanlabError, ParameterError


def _flags(verb: str) -> dict[str, str]:
    """The argument -> flag table of ``verb``'s parser."""
    verbs = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return verbs.choices[verb].get_default("_flags")


@pytest.fixture
def csv_file(tmp_path):
    t = np.arange(200) / 1000.0
    path = tmp_path / "rig.csv"
    lines = ["t [s],Pad accel [m/s^2]"] + [f"{a:.6f},{np.sin(50 * a):.6f}" for a in t]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_library_names_t_from_and_t_to(csv_file):
    with pytest.raises(ParameterError, match=r"^time window t_from 0\.3 s is after t_to 0\.1 s$"):
        groanlab.read(csv_file, t_from=0.3, t_to=0.1)
    rec = groanlab.read(csv_file)
    with pytest.raises(ParameterError, match=r"t_from 0\.2 s is after t_to 0\.1 s"):
        rec.window(0.2, 0.1)


def test_the_command_line_shows_its_flags(csv_file, capsys):
    assert main(["analyze", str(csv_file), "--from", "0.3", "--to", "0.1"]) == 2
    err = capsys.readouterr().err
    assert err == "error: time window --from 0.3 s is after --to 0.1 s\n"


def test_the_demo_names_out_and_the_command_line_shows_out(tmp_path, capsys):
    from groanlab.app.demo import run_demo

    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(GroanlabError, match=f"^out {target}: exists") as err:
        run_demo(target)
    assert err.value.parameters == ("out",)
    assert main(["demo", "--out", str(target)]) == 2
    assert capsys.readouterr().err == f"error: --out {target}: exists and is not a folder\n"


def test_a_report_folder_error_names_out_dir_and_validate_shows_report(tmp_path, csv_file):
    from groanlab.viz.report import write_report

    target = tmp_path / "file"
    target.write_text("x")
    rec = groanlab.read(csv_file)
    with pytest.raises(GroanlabError, match=f"^out_dir {target}: exists") as err:
        write_report(target, measured=rec)
    assert as_flags(err.value, _flags("validate")) == (
        f"--report {target}: exists and is not a folder")


def test_fit_errors_become_the_fit_flag():
    from groanlab.validate.calibrate import parse_fit

    with pytest.raises(GroanlabError) as err:
        parse_fit(["k1=5:1"])
    assert str(err.value) == "fit k1: need finite LOW < HIGH, got '5:1'"
    assert as_flags(err.value, _flags("fit")) == "--fit k1: need finite LOW < HIGH, got '5:1'"


def test_only_the_named_arguments_are_replaced():
    exc = GroanlabError("t_from 2 s: no sample after t_from; fit to the t_from_x rule",
                        parameters=("t_from",))
    flags = {"t_from": "--from", "fit": "--fit"}
    assert as_flags(exc, flags) == "--from 2 s: no sample after --from; fit to the t_from_x rule"
    assert as_flags(GroanlabError("t_from 2 s"), flags) == "t_from 2 s"  # names none


@pytest.mark.parametrize("cls", [GroanlabError, ParameterError, ChannelError])
def test_the_named_arguments_survive_a_worker_process(cls):
    exc = cls("t_from 3 s is after t_to 1 s", parameters=("t_from", "t_to"))
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is cls and back.parameters == ("t_from", "t_to")
    assert str(back) == str(exc)
