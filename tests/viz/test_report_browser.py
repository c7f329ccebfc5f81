"""The report opened in headless Chromium with the network blocked and every request logged."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from PIL import Image

from groanlab.analysis import analyze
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
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        analyses = {"measured": analyze(measured), "simulated": analyze(simulated)}
    written = write_report(out, measured=measured, simulated=simulated, analyses=analyses,
                           validation=validation_result(passed=False), pdf=False)
    url = written.report.resolve().as_uri()
    with headless_page(tmp_path / "profile") as page:
        page.open(url, allowed_prefix=url)
        figures = page.evaluate("document.querySelectorAll('figure.plot').length")
        svgs = page.evaluate("document.querySelectorAll('figure.plot > svg').length")
        drawn = page.evaluate("Array.from(document.querySelectorAll('figure.plot > svg'))"
                              ".filter(s => s.getBoundingClientRect().width > 300"
                              " && s.querySelectorAll('path').length > 10).length")
        order = page.evaluate("[document.querySelector('#metrics').getBoundingClientRect()"
                              ".bottom, document.querySelector('#verdict')"
                              ".getBoundingClientRect().bottom, document.querySelector("
                              "'figure.plot').getBoundingClientRect().top]")
        closed = page.evaluate("[document.querySelector('#full-band').open, document."
                               "querySelectorAll('#full-band figure.plot').length]")
        scripts = page.evaluate("document.scripts.length")
        dialogs = page.evaluate("window.__dialogs")
        text = page.evaluate("document.body.innerText")
        names = page.evaluate("Array.from(document.querySelectorAll('tr.channel td.name'))"
                              ".map(td => td.textContent)")
        failed = page.evaluate("document.querySelectorAll('tr.metric.fail').length")
        shot = page.screenshot(tmp_path / "report.png")
        requests, blocked = list(page.requests), list(page.blocked)
    # overview, zoomed traces, two PSDs, third octaves, spectrograms, phase portrait;
    # the full-band PSDs of pad and disc wait, closed, in <details>
    assert figures == svgs == drawn == 9
    assert closed == [False, 2]
    metrics_bottom, verdict_bottom, first_figure_top = order
    assert verdict_bottom < metrics_bottom < first_figure_top
    assert scripts == 0 and dialogs == []
    for name in HOSTILE:
        assert name in names
        assert name in text
    assert failed == 1 and "FAIL (1 passed / 1 failed / 0 undecided)" in text
    # no request left the file: only the page itself was ever asked for
    # (and the spectrograms' pixels, data: URLs inside the file)
    assert requests and {r for r in requests if not r.startswith("data:image/png;")} == {url}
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
