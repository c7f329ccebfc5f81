"""One-screen ``repr`` and ``_repr_html_`` of recordings, signals, analyses, validations."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import groanlab
from groanlab.recording import REPR_LINES, Recording, Signal

from .conftest import stick_slip_recording

SCREEN = 30


@pytest.fixture(scope="module")
def wide_mcap(tmp_path_factory):
    """A 650-channel MCAP written and read back through groanlab's own MCAP I/O."""
    base = stick_slip_recording(synthetic=False)
    extra = [Signal(f"strain_{i:03d}", np.sin(np.arange(400) * 0.01 * (i + 1)), "1",
                    fs=base.by_role("pad_accel").fs) for i in range(647)]
    rec = Recording([*base, *extra], {"source": "wide.mcap"})
    path = tmp_path_factory.mktemp("wide") / "wide.mcap"
    groanlab.write(rec, path)
    return groanlab.read(path)


def test_650_channel_mcap_fits_one_screen(wide_mcap):
    assert len(wide_mcap) == 650
    text = repr(wide_mcap)
    lines = text.splitlines()
    assert len(lines) < SCREEN
    assert "650 channels" in lines[0]
    assert f"... {650 - REPR_LINES} more channels" in text
    pad = next(s for s in wide_mcap if "Pad accel" in s.name)
    assert len(repr(wide_mcap[pad.name]).splitlines()) < SCREEN
    html = wide_mcap._repr_html_()
    assert html.count("<tr>") == REPR_LINES + 1 and f"... {650 - REPR_LINES} more" in html
    assert "array(" not in text and "array(" not in repr(pad)


def test_signal_repr_is_a_summary_with_its_history():
    sig = stick_slip_recording(synthetic=False)["Pad accel X"]
    text = repr(sig)
    assert text.splitlines()[0].startswith(
        "Signal 'Pad accel X' [pad_accel] 4000 samples at 2000 Hz")
    assert "1. read from rig.csv" in text and "2. scale x9.80665" in text
    assert "<td>m/s^2</td>" in sig._repr_html_()


def test_analysis_and_validation_repr_fit_one_screen(wide_mcap):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        analysis = groanlab.analyze(wide_mcap)
    text = repr(analysis)
    assert len(text.splitlines()) < SCREEN and text.startswith("Analysis\n  groan: ")
    assert "stick_slip_frequency_hz:" in text and "Hz" in text
    assert "<table>" in analysis._repr_html_()
    from groanlab.validate.compare import Validation

    metrics = {f"m{i}": {"status": "pass", "value": 0.1, "tolerance": 0.5, "uncertainty": 0.01,
                         "unit": "1"} for i in range(40)}
    outcome = Validation({"verdict": "pass", "metrics": metrics, "model": {"name": "x"},
                          "recording": {"path": "r.csv"}}, wide_mcap, wide_mcap, {})
    lines = repr(outcome).splitlines()
    assert len(lines) < SCREEN
    assert lines[0].startswith("Validation PASS (40 passed / 0 failed / 0 undecided)")
    assert lines[-1] == "  ... 20 more metrics"


def test_psd_options_are_keywords_with_defaults():
    import inspect

    params = inspect.signature(Signal.psd).parameters
    assert list(params) == ["self", "nperseg", "window", "detrend", "noverlap"]
    sig = stick_slip_recording(synthetic=False)["Pad accel X"]
    f, _ = sig.psd(nperseg=256)
    assert f[1] == pytest.approx(2000 / 256)
