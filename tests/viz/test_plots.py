"""matplotlib figures: labels with units, and what they draw checked against closed forms."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from matplotlib.figure import Figure

from groanlab.analysis import Analysis
from groanlab.errors import GroanlabError
from groanlab.recording import Recording, Signal
from groanlab.signal.stickslip import stick_from_mask
from groanlab.viz import plots
from groanlab.viz.content import envelope

from .conftest import stick_slip_recording

FS = 2000.0


def _sine_recording(*, amplitude: float, f0: float, seconds: float, synthetic: bool,
                    role: str = "pad_accel", unit: str = "m/s^2") -> Recording:
    t = np.arange(int(seconds * FS)) / FS
    sig = Signal(role, amplitude * np.sin(2 * np.pi * f0 * t), unit, fs=FS,
                 meta={"role": role})
    return Recording([sig], {"synthetic": synthetic})


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=40)
    return buf.getvalue()


def test_time_traces_panels_labels_and_envelope():
    measured = stick_slip_recording(synthetic=False)
    simulated = stick_slip_recording(synthetic=True, n=200_000)
    fig = plots.time_traces(measured, simulated)
    axes = fig.axes
    assert [ax.get_ylabel() for ax in axes] == ["pad acceleration (m/s^2)",
                                                "disc acceleration (m/s^2)",
                                                "relative velocity (m/s)"]
    assert axes[-1].get_xlabel() == "time (s)"
    meas_line, sim_line = axes[0].get_lines()
    assert meas_line.get_label() == "measured: Pad accel X"
    assert len(meas_line.get_xdata()) == measured["Pad accel X"].n  # short: every sample
    long = simulated["pad_accel"].values
    drawn = sim_line.get_ydata()
    assert len(drawn) <= 4000 and drawn.max() == long.max() and drawn.min() == long.min()
    assert _png(fig).startswith(b"\x89PNG")


def test_time_traces_window_and_missing_roles():
    rec = stick_slip_recording(synthetic=False)
    fig = plots.time_traces(rec, roles=("rel_vel", "brake_pressure"), t_from=0.5, t_to=1.0)
    (ax,) = fig.axes
    x = ax.get_lines()[0].get_xdata()
    assert x.min() >= 0.5 and x.max() <= 1.0
    with pytest.raises(GroanlabError, match="none of the roles"):
        plots.time_traces(rec, roles=("brake_pressure",))
    with pytest.raises(GroanlabError, match="nothing to plot"):
        plots.time_traces()


def test_psd_overlay_peak_and_parseval():
    """A sine of amplitude A at f0: the PSD peaks at f0 and integrates to A²/2."""
    amplitude, f0 = 3.0, 40.0
    measured = _sine_recording(amplitude=amplitude, f0=f0, seconds=8, synthetic=False)
    simulated = _sine_recording(amplitude=amplitude / 2, f0=f0, seconds=8, synthetic=True)
    fig = plots.psd_overlay(measured, simulated, f_max=500)
    (ax,) = fig.axes
    assert ax.get_yscale() == "log" and ax.get_xlabel() == "frequency (Hz)"
    assert ax.get_ylabel() == "PSD of pad acceleration ((m/s^2)²/Hz)"
    for line, amp in zip(ax.get_lines(), (amplitude, amplitude / 2)):
        f, s = line.get_xdata(), line.get_ydata()
        df = f[1] - f[0]
        assert abs(f[np.argmax(s)] - f0) <= df
        assert np.sum(s) * df == pytest.approx(amp**2 / 2, rel=0.02)
    assert ax.get_xlim() == (0.0, 500.0)


def test_psd_overlay_prefers_the_analysis_spectrum():
    rec = _sine_recording(amplitude=1.0, f0=40.0, seconds=2, synthetic=False)
    f = np.array([0.0, 10.0, 20.0, 30.0])
    fig = plots.psd_overlay(rec, analyses={"measured": Analysis(
        features={}, psds={"pad_accel": (f, f + 1)})})
    line = fig.axes[0].get_lines()[0]
    np.testing.assert_array_equal(line.get_xdata(), f[1:])  # f = 0 cannot go on log axes
    np.testing.assert_array_equal(line.get_ydata(), f[1:] + 1)


def test_stick_timeline_bars_are_the_intervals():
    rec = stick_slip_recording(synthetic=True)
    intervals = [[0.1, 0.3], [0.5, 0.55]]
    mask = np.zeros(rec["stick"].n, bool)
    mask[200:600] = mask[1000:1100] = True  # 2 kHz: the intervals above
    fig = plots.stick_timeline(stick_slip_recording(synthetic=False), rec,
                               analyses={"measured": Analysis(
                                   features={}, stick=stick_from_mask(mask, FS))})
    (ax,) = fig.axes
    bars = list(ax.collections)
    assert len(bars) == 2
    paths = bars[0].get_paths()
    spans = sorted((p.vertices[:, 0].min(), p.vertices[:, 0].max()) for p in paths)
    np.testing.assert_allclose(spans, intervals)
    marks = ax.get_lines()[0]
    np.testing.assert_allclose(marks.get_xdata(), [0.3, 0.55])
    assert [t.get_text() for t in ax.get_yticklabels()] == ["measured", "simulated"]
    assert ax.get_xlabel() == "time (s)"


def test_phase_portrait_is_the_closed_ellipse():
    """rel_vel = V (1 + sin ωt): the detrended relative displacement is -V/ω cos ωt, so the
    portrait is an ellipse with semi-axes V/ω (m) and V (m/s)."""
    v, f0 = 0.01, 25.0
    omega = 2 * np.pi * f0
    t = np.arange(int(4 * FS)) / FS
    sig = Signal("rel_vel", v * (1 + np.sin(omega * t)), "m/s", fs=FS, meta={"role": "rel_vel"})
    fig = plots.phase_portrait(Recording([sig]))
    (ax,) = fig.axes
    x, y = ax.get_lines()[0].get_xdata(), ax.get_lines()[0].get_ydata()
    assert np.max(np.abs(x)) == pytest.approx(v / omega, rel=0.01)
    assert y.max() - y.min() == pytest.approx(2 * v, rel=1e-3)
    assert ax.get_xlabel() == "displacement (m)" and ax.get_ylabel() == "velocity (m/s)"
    with pytest.raises(GroanlabError, match="no velocity channel"):
        plots.phase_portrait(_sine_recording(amplitude=1, f0=1, seconds=1, synthetic=False,
                                             role="brake_pressure", unit="Pa"))


def test_bifurcation_diagram_draws_every_section_value():
    points = [{"value": 300.0 + 10 * i, "period": 1 + (i > 5),
               "section": [0.1 * i] * (1 + (i > 5)), "aperiodic": i > 8} for i in range(12)]
    fig = plots.bifurcation_diagram({"param": "F_N", "points": points}, unit="N",
                                    section_label="x1 at v_rel = 0 (m)")
    (ax,) = fig.axes
    periodic, aperiodic = ax.get_lines()
    assert len(periodic.get_xdata()) == 6 + 2 * 3 and len(aperiodic.get_xdata()) == 2 * 3
    assert ax.get_xlabel() == "F_N (N)" and ax.get_ylabel() == "x1 at v_rel = 0 (m)"
    with pytest.raises(GroanlabError, match="no points"):
        plots.bifurcation_diagram({"param": "F_N", "points": []})


def test_stability_map_regions_and_border():
    d1 = np.linspace(0, 100, 21)
    rho = np.linspace(-0.5, 0.1, 31)
    stable = rho[:, None] < -d1[None, :] / 400
    fig = plots.stability_map(d1, rho, stable, x_name="d1", y_name="rho", x_unit="N s/m",
                              y_unit="1")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "d1 (N s/m)" and ax.get_ylabel() == "rho (1)"
    mesh = ax.collections[0]
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(stable.shape), stable)
    assert len(ax.collections) == 2  # the mesh and the border contour
    with pytest.raises(GroanlabError, match="expected \\(31, 21\\)"):
        plots.stability_map(d1, rho, stable.T, x_name="d1", y_name="rho")


def test_parameter_study_one_panel_per_result():
    k = np.linspace(1e4, 5e4, 5)
    fig = plots.parameter_study(k, {"stick_slip_frequency_hz": np.sqrt(k) / 10,
                                    "stick_fraction": np.full(5, 0.4)}, param="k1",
                                unit="N/m", units={"stick_slip_frequency_hz": "Hz"})
    assert [ax.get_ylabel() for ax in fig.axes] == ["stick_slip_frequency_hz (Hz)",
                                                    "stick_fraction (-)"]
    assert fig.axes[-1].get_xlabel() == "k1 (N/m)"
    np.testing.assert_allclose(fig.axes[0].get_lines()[0].get_ydata(), np.sqrt(k) / 10)
    with pytest.raises(GroanlabError, match="has 3 values for 5"):
        plots.parameter_study(k, {"x": np.ones(3)}, param="k1")


def test_plots_do_not_touch_pyplot():
    code = ("import sys; import groanlab.viz.plots as p; from tests.viz.conftest import "
            "stick_slip_recording as r; p.time_traces(r(synthetic=False)).savefig("
            "__import__('io').BytesIO(), format='png'); print('matplotlib.pyplot' in "
            "sys.modules)")
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=root)
    assert out.stdout.strip() == "False"


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.integers(1, 20_000),
              elements=st.floats(-1e6, 1e6, allow_nan=False)),
       st.integers(4, 3000))
def test_envelope_keeps_extremes_order_and_bound(x, max_points):
    t = np.arange(x.size, dtype=float)
    te, xe = envelope(t, x, max_points=max_points)
    assert te.size == xe.size <= max_points
    assert xe.max() == x.max() and xe.min() == x.min()
    assert np.all(np.diff(te) >= 0)
    np.testing.assert_array_equal(xe, x[te.astype(int)])
