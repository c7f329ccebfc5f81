"""Long recordings (slow; run with ``pytest -m slow``): exact counts and bounded reports."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.recording import Recording, Signal
from groanlab.viz import write_report, write_rrd

from .rrd_reading import rerun_cli, temporal_row_counts

pytestmark = pytest.mark.slow

N = 3_000_000  # 10 minutes at 5 kHz
FS = 5000.0


@pytest.fixture(scope="module")
def long_pair():
    t = np.arange(N) / FS
    phase = (t * 37.0) % 1.0
    rel_vel = np.where(phase < 0.3, 0.0, 0.01 * np.sin(np.pi * (phase - 0.3) / 0.7))
    pad = np.gradient(rel_vel, 1 / FS)
    disc = 0.2 * np.sin(2 * np.pi * 37.0 * t)

    def rec(synthetic: bool) -> Recording:
        sigs = [Signal("pad_accel", pad, "m/s^2", fs=FS, meta={"role": "pad_accel"}),
                Signal("disc_accel", disc, "m/s^2", fs=FS, meta={"role": "disc_accel"}),
                Signal("rel_vel", rel_vel, "m/s", fs=FS, meta={"role": "rel_vel"})]
        if synthetic:
            sigs.append(Signal("stick", (phase < 0.3).astype(float), "1", fs=FS,
                               meta={"role": "stick"}))
        meta = {"synthetic": True} if synthetic else {"start_ns": 1_650_000_000 * 10**9}
        return Recording(sigs, meta)

    return rec(False), rec(True)


def test_three_million_samples_per_channel_round_trip(tmp_path, long_pair):
    measured, simulated = long_pair
    path = tmp_path / "long.rrd"
    sent = write_rrd(path, measured=measured, simulated=simulated)
    counts = temporal_row_counts(path)
    assert counts == sent.entities
    assert counts["measured/pad/raw"] == counts["simulated/stick/state"] == N
    assert counts["simulated/stick/breakaway"] == int(N / FS * 37.0)
    result = rerun_cli("rrd", "verify", str(path), home=tmp_path / "home", timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]


def test_report_of_a_long_recording_stays_small(tmp_path, long_pair):
    measured, simulated = long_pair
    html = write_report(tmp_path, measured=measured, simulated=simulated, pdf=False).report
    assert html.stat().st_size < 5 * 2**20
    text = html.read_text()
    # every figure is one inline SVG, and the long record still gets all of them
    assert text.count("<svg") == text.count("<figure") >= 5
