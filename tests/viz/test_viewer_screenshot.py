"""The real Rerun viewer (headless, Vulkan software renderer) draws a validation .rrd."""

from __future__ import annotations

import time

import numpy as np
import pytest
from PIL import Image

import groanlab
from groanlab.viz import rerun_log
from groanlab.viz.content import KIND_COLORS

from .conftest import stick_slip_recording, validation_result
from .headless_viewer import headless_viewer, open_and_wait

#: Drives a real browser, viewer or kernel (still run in CI).
pytestmark = pytest.mark.system


def colour_fraction(pixels: np.ndarray, rgb: tuple[int, int, int], *,
                    hue_tol_deg: float = 10.0) -> float:
    """Fraction of pixels of the hue of ``rgb`` (within ``hue_tol_deg``), saturated and
    not dark: an antialiased line's edge blends into the background at the same hue,
    so the hue finds all of a line that an exact colour match finds only the core of."""
    from matplotlib.colors import rgb_to_hsv

    hsv = rgb_to_hsv(pixels[..., :3] / 255.0)
    hue = rgb_to_hsv(np.array(rgb) / 255.0)[0]
    off = np.abs((hsv[..., 0] - hue + 0.5) % 1.0 - 0.5) * 360.0
    return float(((off <= hue_tol_deg) & (hsv[..., 1] > 0.4) & (hsv[..., 2] > 0.25)).mean())


def magma_fraction(pixels: np.ndarray) -> float:
    """Fraction of pixels in the spectrograms' colour map (magma), greys excluded."""
    from matplotlib import colormaps

    lut = (colormaps["magma"](np.linspace(0.15, 1.0, 64))[:, :3] * 255).astype(int)
    rgb = pixels[::3, ::3, :3].reshape(-1, 3).astype(int)
    coloured = rgb[np.ptp(rgb, axis=1) > 40]
    near = np.min(np.abs(coloured[:, None, :] - lut[None]).max(axis=2), axis=1) <= 10
    return float(near.sum()) / rgb.shape[0]


def _view_pixels(client, view, folder, drawn, *, timeout_s: float = 60.0) -> np.ndarray:
    """A screenshot of one view, retaken until ``drawn(pixels)`` or ``timeout_s``: the
    viewer fetches chunks after it reports the load done, and draws a loading mark."""
    shot = folder / f"view-{view.view_id}.png"
    deadline = time.monotonic() + timeout_s
    while True:
        client.save_screenshot(str(shot), view_id=view.view_id)
        pixels = np.asarray(Image.open(shot).convert("RGB"))
        if drawn(pixels) or time.monotonic() > deadline:
            return pixels
        time.sleep(0.5)


def _both_kinds(pixels: np.ndarray, *, least: float = 0.01) -> bool:
    return (colour_fraction(pixels, KIND_COLORS["measured"]) > least
            and colour_fraction(pixels, KIND_COLORS["simulated"]) > least)


def test_headless_viewer_shows_both_recordings_per_channel_and_spectrograms(tmp_path):
    """A validation .rrd in the real viewer: every overlaid time-series view draws the
    measured trace (blue) and the simulated one (red), each spectrogram view its image, and
    no view reports a failure."""
    measured = stick_slip_recording(synthetic=False)
    simulated = stick_slip_recording(synthetic=True, f0=43.0)  # a model 7 % off
    analyses = {"measured": groanlab.analyze(measured),
                "simulated": groanlab.analyze(simulated)}
    rrd = tmp_path / "validation.rrd"
    rerun_log.write_rrd(rrd, measured=measured, simulated=simulated, analyses=analyses,
                        validation=validation_result())
    with headless_viewer(tmp_path, window_size="1280x800") as client:
        state = open_and_wait(client, rrd)
        client.set_time("time", duration=1.0, play_state="paused")  # mid-record
        whole = tmp_path / "viewer.png"
        client.save_screenshot(str(whole))
        shown = {v.name: v for v in state.views}
        assert not [(v.name, v.reports) for v in state.views if v.reports]
        overlaid = [v for name, v in shown.items()
                    if v.view_class == "TimeSeries" and name.endswith("measured vs simulated")]
        assert sorted(v.name.split(" · ")[0] for v in overlaid) == [
            "disc acceleration", "pad acceleration", "relative velocity", "stick phases"]
        for view in overlaid:
            pixels = _view_pixels(client, view, tmp_path, _both_kinds)
            assert colour_fraction(pixels, KIND_COLORS["measured"]) > 0.01, view.name
            assert colour_fraction(pixels, KIND_COLORS["simulated"]) > 0.01, view.name
        spectrograms = [v for name, v in shown.items() if name.startswith("spectrogram")]
        assert len(spectrograms) == 2
        for view in spectrograms:
            assert view.view_class == "2D"
            pixels = _view_pixels(client, view, tmp_path, lambda px: magma_fraction(px) > 0.3)
            assert magma_fraction(pixels) > 0.3, view.name
        # A model that matches: the simulated line lies on the measured one, which still
        # shows on both sides of it (drawn wider).
        same = tmp_path / "same.rrd"
        rerun_log.write_rrd(same, measured=measured, simulated=measured)
        state = open_and_wait(client, same)
        pad = next(v for v in state.views if v.name.startswith("pad acceleration"))
        pixels = _view_pixels(client, pad, tmp_path, _both_kinds)
        assert colour_fraction(pixels, KIND_COLORS["measured"]) > 0.01
        assert colour_fraction(pixels, KIND_COLORS["simulated"]) > 0.01
    pixels = np.asarray(Image.open(whole).convert("RGB"))
    assert pixels.shape[0] >= 800 and pixels.shape[1] >= 1280
    distinct = np.unique(pixels.reshape(-1, 3)[::7], axis=0).shape[0]
    assert distinct > 200 and pixels.std() > 10  # not blank
    print(f"viewer screenshot: {whole}")
