"""The report's figures draw what a screen can show and nothing less: spectra through a
min/max envelope on the log-frequency axis keep every peak and trough, plain tick
labels, and fixed margins that hold every label inside the figure without overlaps."""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from groanlab.analysis import analyze
from groanlab.errors import GroanlabError
from groanlab.viz import content
from groanlab.viz.content import LOG_ENVELOPE_POINTS, log_envelope
from groanlab.viz.report.render import figure_makers
from groanlab.viz.zoom import choose_zoom

from .conftest import stick_slip_recording
from .test_report_figures import bursty  # noqa: F401  (the fixture)

F0_HZ, DF_HZ, FS_HZ = 60.75, 1 / 3, 10_000.0


def comb_psd(seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A one-sided PSD of 1/3 Hz bins up to 5 kHz (15,000 bins): a noise floor of
    1e-6 (m/s²)²/Hz with +-50 % scatter and a line of 1e-2 / k² at each harmonic
    k f0 below the Nyquist frequency; returns ``(f, S, bins of the lines)``."""
    rng = np.random.default_rng(seed)
    f = np.arange(1, int(FS_HZ / 2 / DF_HZ) + 1) * DF_HZ
    S = 1e-6 * (1 + 0.5 * rng.uniform(-1, 1, f.size))
    k = np.arange(1, int(f[-1] / F0_HZ) + 1)
    lines = np.rint(k * F0_HZ / DF_HZ).astype(int) - 1
    S[lines] = 1e-2 / k**2
    return f, S, lines


def test_log_envelope_keeps_every_harmonic_line_at_its_frequency_and_level():
    f, S, lines = comb_psd()
    fe, Se = log_envelope(f, S)
    assert f.size == 15_000 and fe.size <= LOG_ENVELOPE_POINTS
    assert np.all(np.diff(fe) > 0)
    kept = dict(zip(fe.tolist(), Se.tolist()))
    for i in lines:  # every line, at 60.75 Hz to 4.98 kHz, where 7 to 120 bins share a bucket
        assert kept.get(f[i]) == S[i], f[i]
    assert Se.max() == S.max() and Se.min() == S.min()
    low = f < 20  # below about 20 Hz a bucket holds at most two bins: all are kept
    np.testing.assert_array_equal(fe[fe < 20], f[low])


def test_log_envelope_keeps_the_extremes_of_every_pixel_column():
    """Cut the log axis into 600 columns (a 680 px figure): in each, the drawn minimum and
    maximum are the spectrum's."""
    f, S, _ = comb_psd(seed=3)
    fe, Se = log_envelope(f, S)
    edges = np.geomspace(f[0], f[-1] * (1 + 1e-12), 601)
    for a, b in itertools.pairwise(edges):
        inside = (f >= a) & (f < b)
        if inside.any():  # a bucket may straddle the column's edge: up to the drawn
            lo = fe[fe < a].max(initial=f[0])  # points next outside it
            hi = fe[fe >= b].min(initial=f[-1])
            covering = (fe >= lo) & (fe <= hi)
            assert Se[covering].max() >= S[inside].max()
            assert Se[covering].min() <= S[inside].min()


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, st.integers(1, 6000), elements=st.floats(-300, 300)),
       st.integers(4, 2000))
def test_log_envelope_bound_order_and_samples(y, max_points):
    f = np.arange(1, y.size + 1) * 0.5
    fe, ye = log_envelope(f, y, max_points=max_points)
    assert fe.size == ye.size <= max_points
    assert ye.max() == y.max() and ye.min() == y.min()
    assert np.all(np.diff(fe) > 0)
    np.testing.assert_array_equal(ye, y[np.rint(fe / 0.5).astype(int) - 1])


def drawn_figures(recordings, analyses):
    """Every report figure of ``recordings`` that can be drawn, drawn (Agg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    main = recordings.get("measured") or recordings["simulated"]
    zoom = choose_zoom(main, analyses.get("measured"))
    drawn = {}
    for key, _, _, make in figure_makers(recordings, analyses, zoom):
        try:
            drawn[key] = make()
        except GroanlabError:  # no channel for it: left out, as in the page
            continue
        FigureCanvasAgg(drawn[key].figure).draw()
    return drawn


@pytest.fixture(scope="module")
def figures():
    """Every report figure of a measured/simulated pair."""
    measured = stick_slip_recording(synthetic=False)
    simulated = stick_slip_recording(synthetic=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        analyses = {"measured": analyze(measured), "simulated": analyze(simulated)}
    recordings = {"measured": measured, "simulated": simulated}
    return drawn_figures(recordings, analyses), recordings, analyses


def test_psd_figure_draws_the_spectrum_maximum_and_plain_tick_labels(figures):
    drawn, recordings, analyses = figures
    for key in ("psd_pad", "psd_pad_full"):
        (ax,) = drawn[key].panel_axes
        line = next(ln for ln in ax.get_lines() if ln.get_label() == "measured")
        f, S, unit = content.spectrum(recordings["measured"], "pad_accel",
                                      analyses["measured"])
        keep = (f > 0) & (S > 0)
        lo, hi = ax.get_xlim()
        keep &= (f >= lo) & (f <= hi)
        db = content.to_db(S[keep], content.level_reference(unit)[0])
        assert line.get_ydata().max() == db.max()
        assert line.get_xdata()[np.argmax(line.get_ydata())] == f[keep][np.argmax(db)]
        assert line.get_xdata().size <= LOG_ENVELOPE_POINTS
        labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
        assert labels and not any("$" in text for text in labels), labels


def _tick_labels(axis):
    """The tick labels the axis draws (those of ticks inside its view interval)."""
    lo, hi = sorted(axis.get_view_interval())
    span = (hi - lo) * 1e-10
    return [label for tick in (*axis.get_major_ticks(), *axis.get_minor_ticks())
            if lo - span <= tick.get_loc() <= hi + span
            for label in (tick.label1, tick.label2)]


def _texts(fig):
    """Every visible, non-empty text of the figure's axes, with its axes."""
    found = []
    for ax in fig.axes:
        texts = [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label,
                 ax.xaxis.get_offset_text(), ax.yaxis.get_offset_text(),
                 *_tick_labels(ax.xaxis), *_tick_labels(ax.yaxis)]
        found += [(ax, t) for t in texts if t.get_visible() and t.get_text()]
    return found


def test_every_label_inside_its_figure_and_clear_of_other_panels(figures):
    drawn, _, _ = figures
    assert {"overview", "traces", "psd_pad", "spectrogram", "phase"} <= set(drawn)
    _assert_labels_clear(drawn)


def test_labels_clear_on_a_test_bench_recording(bursty):  # noqa: F811
    """The same on a recording of the independent test bench (110 Hz stick-slip in
    bursts, its own measurement chain), measured side only."""
    rec, analysis, _ = bursty
    drawn = drawn_figures({"measured": rec, "simulated": None}, {"measured": analysis})
    assert {"overview", "traces", "psd_pad", "third_octave", "spectrogram"} <= set(drawn)
    _assert_labels_clear(drawn)


def _assert_labels_clear(drawn):
    """Every label inside its figure, clear of the other panels and their labels, and
    the tick labels of one axis clear of each other."""
    for key, d in drawn.items():
        renderer = d.figure.canvas.get_renderer()
        for ax in d.figure.axes:
            for axis in (ax.xaxis, ax.yaxis):
                boxes = [t.get_window_extent(renderer) for t in _tick_labels(axis)
                         if t.get_visible() and t.get_text()]
                for i, a in enumerate(boxes):
                    for b in boxes[i + 1:]:
                        overlap = a.intersection(a, b)
                        assert overlap is None or overlap.width * overlap.height < 1.0, (
                            key, [t.get_text() for t in _tick_labels(axis)])
        fig = d.figure
        renderer = fig.canvas.get_renderer()
        box = fig.bbox
        texts = [(ax, t, t.get_window_extent(renderer)) for ax, t in _texts(fig)]
        for _, t, ext in texts:
            assert (ext.x0 >= box.x0 - 0.5 and ext.x1 <= box.x1 + 0.5
                    and ext.y0 >= box.y0 - 0.5 and ext.y1 <= box.y1 + 0.5), (key, t.get_text())
        frames = [(ax, None, ax.get_window_extent(renderer)) for ax in fig.axes]
        for ax, t, ext in texts:
            for other, u, frame in frames + texts:
                if other is not ax:  # a text clear of other panels and of their texts
                    overlap = ext.intersection(ext, frame)
                    assert overlap is None or overlap.width * overlap.height < 1.0, (
                        key, t.get_text(), u and u.get_text())


def test_zoom_traces_keep_the_extremes_of_a_long_window(figures):
    """A zoom over the whole record (4,000 samples per trace) is drawn through an
    envelope of at most TRACE_POINTS points with the window's minimum and maximum."""
    from groanlab.viz import nvh_figures
    from groanlab.viz.zoom import ZoomWindow

    _, recordings, analyses = figures
    rec = recordings["measured"]
    whole = ZoomWindow(rec.t_start, rec.t_end, float("nan"), "the whole record")
    drawn = nvh_figures.zoom_traces(recordings, analyses, whole)
    ax = drawn.panel_axes[0]
    line = next(ln for ln in ax.get_lines() if ln.get_label() == "measured")
    sig = content.filtered(content.role_signal(rec, "pad_accel"),
                           highpass_hz=content.DEFAULT_HIGHPASS_HZ)
    part = sig.window(whole.t_from, whole.t_to)
    assert part.n > nvh_figures.TRACE_POINTS >= line.get_ydata().size
    assert line.get_ydata().max() == part.values.max()
    assert line.get_ydata().min() == part.values.min()
