"""Outputs never escape their folder and never destroy a file that is not groanlab's.

- A spec's ``[outputs]`` resolve relative to the spec and must stay inside its folder;
  paths on the command line are the user's choice.
- Suffixes: ``rrd`` ends in ``.rrd``, ``report``/``results`` are folders.
- An existing file without groanlab's mark is replaced only with ``--force``.
- ``fit -o`` keeps the fitted spec's outputs inside its folder or leaves them out.
"""

from __future__ import annotations

import json

import pytest

from groanlab._util.atomic import FORCE_ENV, atomic_open
from groanlab._util.output_marks import is_groanlab_output, replaceable
from groanlab.cli import main
from groanlab.errors import GroanlabError, GroanlabWarning
from groanlab.validate.spec import command_line_overrides, load_spec, with_overrides

SPEC_HEAD = 'recording = "run.csv"\n[model]\npreset = "minimal-1dof"\n'


@pytest.fixture(autouse=True)
def _not_forced(monkeypatch):
    monkeypatch.delenv(FORCE_ENV, raising=False)


def _spec(folder, outputs: str):
    (folder / "spec").mkdir(exist_ok=True)
    path = folder / "spec" / "spec.toml"
    path.write_text(SPEC_HEAD + "[outputs]\n" + outputs, encoding="utf-8")
    return path


@pytest.mark.parametrize(("outputs", "message"), [
    ('rrd = "../victim.rrd"\n', "leaves the spec's folder"),
    ('report = "/tmp/anywhere"\n', "leaves the spec's folder"),
    ('results = "sub/../../x"\n', "leaves the spec's folder"),
    ('rrd = "victim.txt"\n', "must end in .rrd"),
    ('report = "out.html"\n', "must be a folder"),
    ('results = "spec.toml"\n', "must be a folder"),
])
def test_a_spec_output_outside_its_folder_or_of_the_wrong_kind_is_refused(
        tmp_path, outputs, message):
    with pytest.raises(GroanlabError, match=message) as err:
        load_spec(_spec(tmp_path, outputs))
    assert "line 5" in str(err.value)  # names the line of [outputs]


def test_spec_outputs_resolve_relative_to_the_spec_and_the_command_line_may_go_anywhere(
        tmp_path):
    spec = load_spec(_spec(tmp_path, 'rrd = "out/run.rrd"\nreport = "out/report"\n'))
    assert spec.rrd == tmp_path / "spec" / "out" / "run.rrd"
    outside = tmp_path / "elsewhere" / "run.rrd"
    moved = with_overrides(spec, command_line_overrides(rrd=str(outside)))
    assert moved.rrd == outside and moved.report == spec.report


def test_main_refuses_a_spec_that_writes_outside_its_folder(tmp_path, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text("my notes\n")
    code = main(["validate", str(_spec(tmp_path, 'rrd = "../victim.rrd"\n'))])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "leaves the spec's folder" in err[0]
    assert victim.read_text() == "my notes\n"


def _mark_cases(tmp_path):
    """(file, is groanlab output) for each kind of mark, written here by hand."""
    cases = {
        "a.csv": ("# groanlab {\"format\": \"groanlab-csv\"}\nt [s]\n0\n", True),
        "b.csv": ("t,x\n0,1\n", False),
        "c.json": (json.dumps({"verdict": "pass", "software": {"groanlab": "0.1.0"}}), True),
        "d.json": (json.dumps({"software": {"other": "1"}}), False),
        "e.html": ('<head><meta name="generator" content="groanlab 0.1.0"></head>', True),
        "f.html": ("<html><body>mine</body></html>", False),
        "g.xml": ('<?xml version="1.0"?><testsuites name="groanlab validate" tests="1">', True),
        "h.toml": ("# groanlab fitted spec\nrecording = 'x'\n", True),
        "i.toml": ("recording = 'x'\n", False),
        "j.rrd": ("RRF2 but not ours", False),
        "k.txt": ("victim", False),
    }
    for name, (text, _) in cases.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    return {tmp_path / name: ours for name, (_, ours) in cases.items()}


def test_groanlab_output_is_recognised_by_its_marks(tmp_path):
    for path, ours in _mark_cases(tmp_path).items():
        assert is_groanlab_output(path) == ours, path
    (tmp_path / "empty.rrd").write_bytes(b"")
    assert replaceable(tmp_path / "empty.rrd") and replaceable(tmp_path / "missing.rrd")


def test_a_foreign_file_is_replaced_only_when_forced(tmp_path, monkeypatch):
    for path, ours in _mark_cases(tmp_path).items():
        before = path.read_bytes()
        if ours:
            with atomic_open(path, "w") as fh:
                fh.write("# groanlab new\n")
            continue
        with pytest.raises(GroanlabError, match="not groanlab output"), \
                atomic_open(path, "w") as fh:
            fh.write("replaced")
        assert path.read_bytes() == before
        assert not list(tmp_path.glob(f".{path.name}.*"))  # no temporary left
    monkeypatch.setenv(FORCE_ENV, "1")
    with atomic_open(tmp_path / "k.txt", "w") as fh:
        fh.write("replaced")
    assert (tmp_path / "k.txt").read_text() == "replaced"


def test_a_real_rrd_of_groanlab_is_recognised(tmp_path):
    import numpy as np

    from groanlab.recording import Recording, Signal
    from groanlab.viz import write_rrd

    rec = Recording([Signal("x", np.sin(np.arange(200) / 7), "m/s^2", fs=100.0)],
                    meta={"source": "x.csv"})
    path = tmp_path / "x.rrd"
    write_rrd(path, measured=rec)
    assert is_groanlab_output(path)
    write_rrd(path, measured=rec)  # its own output: replaced
    with pytest.raises(GroanlabError, match=r"must end in \.rrd"):
        write_rrd(tmp_path / "x.txt", measured=rec)


def test_every_writing_verb_keeps_a_foreign_file_without_force(tmp_path, capsys):
    victim = tmp_path / "victim.csv"
    victim.write_text("time,x\n0,1\n")
    args = ["simulate", "minimal-1dof", "--duration", "1", "-o", str(victim)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not groanlab output" in err[0] and "--force" in err[0], err
    assert victim.read_text() == "time,x\n0,1\n"
    assert main([*args, "--force"]) == 0
    assert victim.read_text().startswith("# groanlab")


def test_fit_output_keeps_outputs_inside_its_folder(tmp_path):
    from groanlab.validate.calibrate import write_fitted_spec

    (tmp_path / "run.csv").write_text("t,x\n0,1\n")
    spec = load_spec(_spec(tmp_path, 'rrd = "out/run.rrd"\n'))
    spec = with_overrides(spec, command_line_overrides(report=str(tmp_path / "report")))
    inside = tmp_path / "spec" / "fitted.toml"
    with pytest.warns(GroanlabWarning, match="report .* outside the spec's folder"):
        write_fitted_spec(spec, inside)
    fitted = inside.read_text()
    assert fitted.startswith("# groanlab") and 'rrd = "out/run.rrd"' in fitted
    assert "report" not in fitted
    again = load_spec(inside)  # and it loads as a spec (confined outputs)
    assert again.rrd == spec.rrd and again.report is None
