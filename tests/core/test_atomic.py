"""groanlab._util.atomic: outputs appear whole or not at all; folders that cannot be made."""

from __future__ import annotations

import pytest

from groanlab._util.atomic import atomic_open, make_folder
from groanlab.cli import main
from groanlab.errors import GroanlabError


def test_atomic_open_creates_the_folder_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "new" / "out.txt"
    with atomic_open(target, "w") as fh:
        fh.write("done")
    assert target.read_text() == "done" and sorted(target.parent.iterdir()) == [target]


def test_a_failed_write_leaves_nothing_under_the_final_name(tmp_path):
    target = tmp_path / "out.txt"
    with pytest.raises(RuntimeError), atomic_open(target, "w") as fh:
        fh.write("half")
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []


def test_a_file_in_the_way_of_the_output_folder_is_a_groanlab_error(tmp_path):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(GroanlabError, match=r"out\.csv: cannot create the folder .*afile "
                                            r"\(a file is in the way\)"):
        with atomic_open(tmp_path / "afile" / "out.csv"):
            pass
    with pytest.raises(GroanlabError, match=r"^--report: .*a file is in the way"):
        make_folder(tmp_path / "afile" / "sub", output="--report")


def test_cli_output_under_a_file_is_a_one_line_error(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    out = tmp_path / "afile" / "x.csv"
    assert main(["simulate", "minimal-1dof", "--duration", "1", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "a file is in the way" in err and err.count("\n") == 1
