"""The report opened in headless Chromium with the network blocked and every request logged."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from groanlab.viz.report import write_report

from .chromium import headless_page
from .conftest import stick_slip_recording, validation_result

#: Drives a real browser, viewer or kernel (still run in CI).
pytestmark = pytest.mark.system

HOSTILE = ("<script>alert(1)</script>", "../../x")


def test_report_renders_offline_with_every_figure_and_no_script(tmp_path):
    measured = stick_slip_recording(synthetic=False, extra_names=HOSTILE)
    simulated = stick_slip_recording(synthetic=True)
    out = tmp_path / "out"
    written = write_report(out, measured=measured, simulated=simulated,
                           validation=validation_result(passed=False))
    url = written["report"].resolve().as_uri()
    with headless_page(tmp_path / "profile") as page:
        page.open(url, allowed_prefix=url)
        figures = page.evaluate("document.querySelectorAll('figure.plot').length")
        svgs = page.evaluate("document.querySelectorAll('figure.plot > svg').length")
        drawn = page.evaluate("Array.from(document.querySelectorAll('figure.plot > svg'))"
                              ".filter(s => s.getBoundingClientRect().width > 300"
                              " && s.querySelectorAll('path').length > 10).length")
        scripts = page.evaluate("document.scripts.length")
        dialogs = page.evaluate("window.__dialogs")
        text = page.evaluate("document.body.innerText")
        names = page.evaluate("Array.from(document.querySelectorAll('tr.channel td.name'))"
                              ".map(td => td.textContent)")
        failed = page.evaluate("document.querySelectorAll('tr.metric.fail').length")
        shot = page.screenshot(tmp_path / "report.png")
        requests, blocked = list(page.requests), list(page.blocked)
    # every figure the report promises: traces, two PSDs, stick timeline, phase portrait
    assert figures == svgs == drawn == 5
    assert scripts == 0 and dialogs == []
    for name in HOSTILE:
        assert name in names
        assert name in text
    assert failed == 1 and "FAIL (1 passed / 1 failed / 0 undecided)" in text
    # no request left the file: only the page itself was ever asked for
    assert requests and set(requests) == {url}, requests
    assert blocked == []
    pixels = np.asarray(Image.open(shot).convert("RGB"))
    assert pixels.shape[0] > 2000 and pixels.shape[1] >= 1200
    assert np.unique(pixels.reshape(-1, 3)[::11], axis=0).shape[0] > 100
    print(f"report screenshot: {shot}")
    # nothing was written next to or above the output folder
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "profile", "report.png"]


def test_the_request_log_sees_and_blocks_external_requests(tmp_path):
    """Control for the test above: a page that does fetch from the network is caught."""
    page_file = tmp_path / "leaky.html"
    page_file.write_text('<!DOCTYPE html><html><body><img src="http://example.com/x.png">'
                         '<link rel="stylesheet" href="https://cdn.example.org/a.css">'
                         "</body></html>")
    url = page_file.resolve().as_uri()
    with headless_page(tmp_path / "profile") as page:
        page.open(url, allowed_prefix=url)
        blocked = set(page.blocked)
    assert blocked == {"http://example.com/x.png", "https://cdn.example.org/a.css"}
