"""MAT v7.3 (HDF5): external links refused, hard-link loops read once, within budgets."""

from __future__ import annotations

import contextlib
import resource
import time

import numpy as np
import pytest

import groanlab
from groanlab.cli import main
from groanlab.errors import FormatError

h5py = pytest.importorskip("h5py")


@contextlib.contextmanager
def _base(path):
    """A MAT v7.3 file as MATLAB writes it (512-byte text header, then HDF5) with ``t``
    and ``x``; the caller adds to it."""
    with h5py.File(path, "w", userblock_size=512) as fh:
        t = np.arange(1000) / 1000.0
        fh["t"] = t
        fh["x"] = np.sin(2 * np.pi * 20 * t)
        yield fh
    with open(path, "r+b") as raw:
        raw.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Fri Dec 18 2026 "
                  b"HDF5 schema 1.00 .".ljust(116) + b"\x00" * 8 + b"\x00\x02IM")


def test_an_external_link_is_refused_and_names_it(tmp_path, capsys):
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as fh:
        fh["data"] = np.arange(1000.0)
    for target in (other.name, "missing.h5"):  # a real and a dangling link
        path = tmp_path / f"rec_{target}.mat"
        with _base(path) as fh:
            fh["pulled"] = h5py.ExternalLink(target, "/data")
        with pytest.raises(FormatError, match="external link"):
            groanlab.read(path)
        assert main(["inspect", str(path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "external link" in err[0] and target in err[0], err


def test_groups_hard_linked_in_a_loop_are_read_once_quickly(tmp_path):
    path = tmp_path / "loop.mat"
    with _base(path) as fh:
        groups = [fh.create_group(f"g{i}") for i in range(30)]
        for i, g in enumerate(groups):  # every group links to every other: 870 links
            for j, h in enumerate(groups):
                if i != j:
                    g[f"to{j}"] = h
        groups[0]["back"] = fh["/"]
    assert path.stat().st_size < 1 << 20
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = time.monotonic()
    rec = groanlab.read(path)
    assert time.monotonic() - start < 10
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 500_000  # KiB
    assert "x" in rec.signals


def test_groups_nested_too_deep_are_refused(tmp_path):
    path = tmp_path / "deep.mat"
    with _base(path) as fh:
        g = fh
        for i in range(80):
            g = g.create_group(f"d{i}")
    with pytest.raises(FormatError, match="deeper than"):
        groanlab.read(path)
