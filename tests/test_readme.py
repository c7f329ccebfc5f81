"""The README: its first commands, and its tables generated from the registries."""

from __future__ import annotations

from pathlib import Path

from groanlab.app.reference import TABLES, render

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_starts_with_setup_plus_demo_then_the_tests():
    text = README.read_text(encoding="utf-8")
    block = text.split("```bash\n", 1)[1].split("```", 1)[0].strip().splitlines()
    assert block == ['pip install -e ".[dev]" && groanlab demo', "pytest"]


def test_readme_tables_match_the_registries():
    text = README.read_text(encoding="utf-8")
    for name in TABLES:
        assert f"<!-- begin: {name} -->" in text, name
    assert render(text) == text, "run: python -m groanlab.app.reference README.md"


def test_ci_runs_the_readme_test_command():
    ci = (README.parent / ".ci" / "run").read_text(encoding="utf-8")
    assert ci.rstrip().splitlines()[-1] == "pytest"


def test_readme_python_api_example_runs(tmp_path, monkeypatch):
    text = README.read_text(encoding="utf-8")
    code = text.split("## The Python API in ten lines", 1)[1].split("```python\n", 1)[1]
    code = code.split("```", 1)[0]
    (tmp_path / "recordings").symlink_to(README.parent / "recordings")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "sim.mcap").stat().st_size > 0
