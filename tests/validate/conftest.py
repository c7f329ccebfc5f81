"""Fixtures of the validation tests: a rig-like recording and its spec."""

from __future__ import annotations

from pathlib import Path

import pytest
from validate_rig import rig_recording, spec_text


@pytest.fixture(scope="session")
def rig_dir(tmp_path_factory) -> Path:
    """A folder with rig.csv (seed 1) and its spec.toml."""
    folder = tmp_path_factory.mktemp("rig")
    rig_recording(folder / "rig.csv", seed=1)
    (folder / "spec.toml").write_text(spec_text("rig.csv"), encoding="utf-8")
    return folder
