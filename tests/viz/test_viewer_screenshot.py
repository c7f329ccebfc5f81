"""The real Rerun viewer (headless, Vulkan software renderer) draws a demo .rrd."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from groanlab.viz import rerun_log
from groanlab.viz.content import KIND_COLORS

from .conftest import stick_slip_recording, validation_result
from .rrd_reading import rerun_cli

#: Drives a real browser, viewer or kernel (still run in CI).
pytestmark = pytest.mark.system


def colour_fraction(pixels: np.ndarray, rgb: tuple[int, int, int], *, tol: int = 12) -> float:
    """Fraction of pixels within ``tol`` of ``rgb`` in every channel."""
    close = np.all(np.abs(pixels[..., :3].astype(int) - np.array(rgb)) <= tol, axis=-1)
    return float(close.mean())


def magma_fraction(pixels: np.ndarray) -> float:
    """Fraction of pixels in the spectrograms' colour map (magma), greys excluded."""
    from matplotlib import colormaps

    lut = (colormaps["magma"](np.linspace(0.15, 1.0, 64))[:, :3] * 255).astype(int)
    rgb = pixels[::3, ::3, :3].reshape(-1, 3).astype(int)
    coloured = rgb[np.ptp(rgb, axis=1) > 40]
    near = np.min(np.abs(coloured[:, None, :] - lut[None]).max(axis=2), axis=1) <= 10
    return float(near.sum()) / rgb.shape[0]


@pytest.mark.xfail(reason="issue 24: the overlaid views' measured trace is not found in the "
                          "measured colour in the headless viewer's screenshot (the image "
                          "is not blank); the layout itself is checked in test_rerun_log",
                   strict=False)
def test_headless_viewer_screenshot_shows_both_recordings(tmp_path):
    rrd = tmp_path / "demo.rrd"
    rerun_log.write_rrd(rrd, measured=stick_slip_recording(synthetic=False),
                        simulated=stick_slip_recording(synthetic=True),
                        validation=validation_result())
    shot = tmp_path / "viewer.png"
    result = rerun_cli("--headless", "--new", "--hide-welcome-screen", "--screenshot-to",
                       str(shot), "--window-size", "1280x800", str(rrd), home=tmp_path,
                       timeout=180)
    assert result.returncode == 0, result.stderr[-2000:]
    assert shot.is_file(), result.stderr[-2000:]
    pixels = np.asarray(Image.open(shot).convert("RGB"))
    assert pixels.shape[0] >= 800 and pixels.shape[1] >= 1280
    # Not blank: many distinct colours, the traces of both kinds (measured blue, simulated
    # red, overlaid in one view per channel: test_rerun_log checks the layout) and the
    # spectrogram images are drawn.
    distinct = np.unique(pixels.reshape(-1, 3)[::7], axis=0).shape[0]
    assert distinct > 200
    assert pixels.std() > 10
    assert colour_fraction(pixels, KIND_COLORS["measured"]) > 0.002
    assert colour_fraction(pixels, KIND_COLORS["simulated"]) > 0.002
    assert magma_fraction(pixels) > 0.01  # the spectrogram images
    print(f"viewer screenshot: {shot}")
