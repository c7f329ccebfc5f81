"""report.pdf printed in the background: the caller goes on, the block's end waits."""

from __future__ import annotations

import shutil
import time

import pytest

from groanlab.viz.report import pdf
from groanlab.viz.report.pdf import PDF_MARK, print_pdf, prints_in_background

PAGE = "<html><body><h1>groan</h1><details><summary>s</summary>x</details></body></html>"


def _fake_chromium(folder, body: str) -> str:
    exe = folder / "chromium"
    exe.write_text(f"#!/bin/sh\n{body}\n")
    exe.chmod(0o755)
    return str(exe)


def _leftovers(folder) -> list:
    return [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.system
@pytest.mark.skipif(shutil.which("chromium") is None, reason="needs Chromium on PATH")
def test_background_prints_are_whole_pdfs_at_the_blocks_end(tmp_path):
    outs = [tmp_path / f"r{i}" / "report.pdf" for i in range(2)]
    with prints_in_background() as failed:
        for out in outs:
            assert print_pdf(PAGE, out) == out  # returns once Chromium has started
    assert failed == []
    for out in outs:
        data = out.read_bytes()
        assert data.startswith(b"%PDF-") and data.endswith(PDF_MARK)
        assert _leftovers(out.parent) == []


def test_a_failed_background_print_is_reported_and_writes_nothing(tmp_path, monkeypatch):
    exe = _fake_chromium(tmp_path, 'echo "no display here" >&2; exit 3')
    monkeypatch.setattr(pdf, "chromium_path", lambda: exe)
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    out = tmp_path / "r" / "report.pdf"
    with prints_in_background() as failed:
        print_pdf(PAGE, out)
    assert failed == [(out, "report.pdf: Chromium failed (no display here)")]
    assert not out.exists() and _leftovers(out.parent) == []
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".groanlab-print")]


def test_an_interrupted_block_stops_its_prints_and_writes_nothing(tmp_path, monkeypatch):
    exe = _fake_chromium(tmp_path, "sleep 30")
    monkeypatch.setattr(pdf, "chromium_path", lambda: exe)
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    out = tmp_path / "r" / "report.pdf"
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt), prints_in_background():
        print_pdf(PAGE, out)
        raise KeyboardInterrupt
    assert time.monotonic() - start < 10  # Chromium killed, not waited for
    assert not out.exists() and _leftovers(out.parent) == []
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".groanlab-print")]


def test_outside_a_block_the_print_is_waited_for(tmp_path, monkeypatch):
    exe = _fake_chromium(tmp_path, 'for a; do case "$a" in --print-to-pdf=*) '
                                   'printf "%%PDF-1.4 x" > "${a#--print-to-pdf=}";; esac; done')
    monkeypatch.setattr(pdf, "chromium_path", lambda: exe)
    out = tmp_path / "r" / "report.pdf"
    assert print_pdf(PAGE, out) == out
    assert out.read_bytes() == b"%PDF-1.4 x" + PDF_MARK
