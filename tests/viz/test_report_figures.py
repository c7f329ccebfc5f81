"""The report an NVH engineer reads: summary first, figures that say what they show, a
bursty-groan recording of the independent test bench, and report.pdf."""

from __future__ import annotations

import dataclasses
import html as html_lib
import re
import shutil
import warnings

import numpy as np
import pytest

from groanlab.analysis import analyze
from groanlab.recording import Recording, Signal
from groanlab.signal.octave import band_edges
from groanlab.viz import nvh_figures
from groanlab.viz.report import write_report
from groanlab.viz.report.render import SECTIONS
from groanlab.viz.zoom import choose_zoom

from .conftest import stick_slip_recording, validation_result

GROAN_HZ, BURST_HZ = 110.0, 9.0


@pytest.fixture(scope="module")
def bursty():
    """A test-bench recording (its own equations and measurement chain, not groanlab's
    engine): rig stick-slip scaled to 110 Hz, normal force modulated at 9 Hz."""
    from groanlab.testbench.make import make_case
    from groanlab.testbench.matrix import DESIGNS, _scaled, matrix

    case = next(c for c in matrix(0) if c.design == "rig-bursty" and c.chain_name == "lab-24bit")
    params, coefficients = _scaled(DESIGNS[case.design], GROAN_HZ, case.level_m_s2)
    case = dataclasses.replace(case, params=params, coefficients=coefficients,
                               target_hz=GROAN_HZ, burst_rate_hz=BURST_HZ, duration_s=1.0)
    data = make_case(case)
    rec = Recording([Signal(role, m.values, m.unit, fs=m.fs, meta={"role": role})
                     for role, m in data.channels.items()], {"source": "bench_bursty.csv"})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        analysis = analyze(rec)
    return rec, analysis, data.truth


def test_bursty_zoom_holds_3_to_10_true_cycles(bursty):
    rec, analysis, truth = bursty
    zoom = choose_zoom(rec, analysis)
    breakaways = np.array([end for _, end in truth["stick_intervals"]])
    inside = breakaways[(breakaways >= zoom.t_from) & (breakaways <= zoom.t_to)]
    assert 3 <= inside.size <= 10 + 1, (zoom, inside)
    assert truth["burst_rate_hz"] == pytest.approx(BURST_HZ, rel=1e-3)


def test_bursty_overview_shows_the_bursts(bursty):
    """The drawn envelope, resampled on a uniform grid, is modulated at the burst rate."""
    rec, analysis, _ = bursty
    drawn = nvh_figures.overview({"measured": rec}, choose_zoom(rec, analysis))
    (ax,) = drawn.panel_axes
    upper = ax.collections[0].get_paths()[0].vertices
    t, top = upper[:, 0], upper[:, 1]
    half = t.size // 2  # fill_between: the upper edge forwards, the lower one back
    grid = np.linspace(t[:half].min(), t[:half].max(), 2048)
    env = np.interp(grid, *zip(*sorted(zip(t[:half], top[:half]))))
    spec = np.abs(np.fft.rfft(env - env.mean()))
    f = np.fft.rfftfreq(grid.size, grid[1] - grid[0])
    assert f[np.argmax(spec)] == pytest.approx(BURST_HZ, abs=1.5)


def test_bursty_psd_marker_and_third_octave_peak_at_the_groan_frequency(bursty):
    rec, analysis, truth = bursty
    band = tuple(analysis.features["groan_band_hz"])
    f0 = analysis.features["groan_frequency_hz"]
    assert f0 == pytest.approx(truth["groan_frequency_hz"], abs=2 * truth[
        "spectrum_resolution_hz"] + analysis.settings["spectral_resolution_hz"])
    psd = nvh_figures.psd_db({"measured": rec}, {"measured": analysis}, band_hz=band,
                             marker_hz={"measured": f0})
    (ax,) = psd.panel_axes
    marks = [line.get_xdata()[0] for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert marks == [f0]
    assert ax.get_xscale() == "log" and ax.get_xlim() == pytest.approx(band)
    octaves = nvh_figures.third_octaves({"measured": rec}, {"measured": analysis},
                                        band_hz=band)
    heights = [bar.get_height() for bar in octaves.panel_axes[0].patches]
    _, lower, upper = band_edges(*band)
    peak = int(np.argmax(heights))
    assert lower[peak] <= truth["groan_frequency_hz"] < upper[peak]


@pytest.fixture(scope="module")
def pair_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("pair")
    measured = stick_slip_recording(synthetic=False)
    simulated = stick_slip_recording(synthetic=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        analyses = {"measured": analyze(measured), "simulated": analyze(simulated)}
    validation = validation_result(passed=False)
    validation["metrics"]["r200"].update(status="undecided")
    written = write_report(out, measured=measured, simulated=simulated, analyses=analyses,
                           validation=validation, pdf=shutil.which("chromium") is not None)
    return written, measured, simulated


def test_verdict_counts_and_metrics_come_before_the_first_figure(pair_report):
    written, _, _ = pair_report
    page = written.report.read_text(encoding="utf-8")
    assert "FAIL (1 passed / 0 failed / 1 undecided)" in page
    assert page.index('id="verdict"') < page.index('id="metrics"') < page.index("<figure")
    assert page.index('id="rule"') < page.index("<figure")
    headings = re.findall(r"<h2>([^<]+)</h2>", page)
    assert headings == [title for _, title in SECTIONS]


def test_each_figure_says_what_it_draws(pair_report):
    """data-panels and data-channels match the caption, the SVG's panel groups and the
    recordings' channel names."""
    written, measured, simulated = pair_report
    page = written.report.read_text(encoding="utf-8")
    names = {"measured": set(measured.names), "simulated": set(simulated.names)}
    figures = re.findall(r'<figure class="plot" id="figure-([a-z_]+)" data-figure="\1"\s+'
                         r'data-panels="([^"]*)" data-channels="([^"]*)">(.*?)</figure>',
                         page, flags=re.S)
    assert {key for key, *_ in figures} >= {"overview", "traces", "psd_pad", "third_octave",
                                            "spectrogram", "phase"}
    for key, panels, channels, body in figures:
        panels = html_lib.unescape(panels).split("|")
        channels = html_lib.unescape(channels).split("|")
        caption = html_lib.unescape(re.search(r"<figcaption>(.*?)</figcaption>", body,
                                              flags=re.S).group(1))
        assert caption.count("Panels: ") == 1 and "; ".join(panels) in caption, key
        assert "; ".join(channels) in caption, key
        groups = re.findall(rf'<g id="{key}-panel-(\d+)"', body)
        assert sorted(map(int, groups)) == list(range(len(panels))), key
        for entry in channels:
            kind, name = entry.split(": ", 1)
            assert name in names[kind] or name in ("rel_vel", "stick"), (key, entry)
    traces = next(f for f in figures if f[0] == "traces")
    assert "stick intervals" in traces[1] and "pad acceleration" in traces[1]
    spectrogram = next(f for f in figures if f[0] == "spectrogram")
    assert spectrogram[1].split("|") == ["measured pad acceleration",
                                         "simulated pad acceleration"]


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Chromium not on PATH")
def test_pdf_has_the_same_section_headings(pair_report):
    """Chromium's document outline (from the headings) lists the report's sections."""
    written, _, _ = pair_report
    pdf = written.pdf.read_bytes()
    assert pdf.startswith(b"%PDF-")
    titles = [t.decode() for t in re.findall(rb"/Title\s*\(([^)]*)\)", pdf)]
    for _, heading in SECTIONS:
        assert heading in titles
    from groanlab._util.output_marks import replaceable

    assert replaceable(written.pdf)  # a later report may replace it
