"""The campaign overview opened in headless Chromium with the network blocked."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from viz.chromium import headless_page

#: Drives a real browser (still run in CI).
pytestmark = pytest.mark.system

ROWS_JS = ("Array.from(document.querySelectorAll('#recordings tbody tr'))"
           ".sort((a, b) => a.getBoundingClientRect().top - b.getBoundingClientRect().top)"
           ".map(tr => tr.querySelector('td.c-{col}').textContent.trim())")


def _numbers(texts: list[str]) -> list[float]:
    return [float(t) for t in texts if t != "-"]


def test_overview_renders_offline_with_figures_and_sorts(small_store, tmp_path):
    out = small_store.out
    page_path = out / "overview.html"
    url = page_path.resolve().as_uri()
    with headless_page(tmp_path / "profile") as page:
        page.open(url, allowed_prefix=url, width=1400)
        figures = page.evaluate("Array.from(document.querySelectorAll('figure.plot > svg'))"
                                ".filter(s => s.getBoundingClientRect().width > 200"
                                " && s.querySelectorAll('path').length > 10)"
                                ".map(s => s.parentElement.id)")
        scripts = page.evaluate("document.scripts.length")
        n_rows = page.evaluate("document.querySelectorAll('#recordings tbody tr').length")
        first = page.evaluate(ROWS_JS.format(col="stop_index"))
        page.evaluate("document.querySelector('label[for=' + CSS.escape(document.querySelector("
                      "'th[data-column=groan_frequency_hz]').className.replace('c', 'sort-')"
                      " + '-a') + ']').click()")
        ascending = page.evaluate(ROWS_JS.format(col="groan_frequency_hz"))
        page.evaluate("document.querySelector('label[for=' + CSS.escape(document.querySelector("
                      "'th[data-column=path]').className.replace('c', 'sort-')"
                      " + '-d') + ']').click()")
        descending = page.evaluate(ROWS_JS.format(col="path"))
        links = page.evaluate("Array.from(document.querySelectorAll('td.c-path a'))"
                              ".map(a => a.getAttribute('href'))")
        requests, blocked = list(page.requests), list(page.blocked)
    assert scripts == 0
    # the heat maps are PNG inside their SVG (data: URLs, allowed by img-src data:);
    # nothing else was ever asked for
    assert requests and {r for r in requests if not r.startswith("data:")} == {url}
    assert blocked == []
    expected = {"fig-occurrence_temperature_forward", "fig-occurrence_temperature_reverse",
                "fig-groan_frequency_hz_vs_conditions", "fig-level_rms_m_s2_vs_conditions",
                "fig-trend"}
    assert set(figures) == expected
    assert n_rows == 13 and [int(v) for v in first] == list(range(13))
    values = _numbers(ascending)
    assert len(values) >= 6 and values == sorted(values)
    assert ascending[len(values):] == ["-"] * (13 - len(values))  # missing values last
    assert descending == sorted(descending, reverse=True)
    reports = [h for h in links if h.endswith("report.html")]
    assert len(reports) == 12 and all((out / h).is_file() for h in links)
    for suffix in ("png", "svg"):
        assert {p.stem for p in (out / "overview").glob(f"*.{suffix}")} == \
            {k.removeprefix("fig-") for k in expected}
    with open(out / "recordings.csv", encoding="utf-8") as fh:
        assert fh.readline().startswith("# groanlab")
        table = list(csv.DictReader(fh))
    assert len(table) == 13 and {"path", "groan", "pressure", "direction"} <= set(table[0])
    assert Path(out / "occurrence.csv").is_file()
