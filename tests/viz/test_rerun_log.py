"""Rerun logging: read every written .rrd back with rerun-sdk's reader and `rerun rrd verify`."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
import rerun.chunk as rrc

import groanlab
from groanlab.errors import GroanlabError
from groanlab.recording import Recording, Signal
from groanlab.viz import rerun_log
from groanlab.viz.content import stick_intervals

from .conftest import START_NS, stick_slip_recording
from .rrd_reading import column, rerun_cli, static_entities, temporal_row_counts, text_document

HOSTILE = ("<script>alert(1)</script>", "../../x")


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """One .rrd with a measured recording (hostile extra channels), a simulated one and a
    failing validation."""
    out = tmp_path_factory.mktemp("rrd")
    measured = stick_slip_recording(synthetic=False, extra_names=HOSTILE)
    simulated = stick_slip_recording(synthetic=True)
    from .conftest import validation_result

    path = out / "view.rrd"
    sent = rerun_log.write_rrd(path, measured=measured, simulated=simulated,
                               validation=validation_result(passed=False))
    return path, measured, simulated, sent


def test_sample_counts_match_the_input_exactly(written):
    path, measured, simulated, sent = written
    counts = temporal_row_counts(path)
    assert counts == sent.entities
    n = measured["Pad accel X"].n
    for kind in ("measured", "simulated"):
        for part in ("pad", "disc"):
            assert counts[f"{kind}/{part}/raw"] == n
            assert counts[f"{kind}/{part}/filtered"] == n
        assert counts[f"{kind}/rel_vel"] == n
    assert counts["simulated/stick/state"] == simulated["stick"].n
    phases = stick_intervals(simulated)
    assert counts["simulated/stick/breakaway"] == phases.breakaways.size > 0
    for name in HOSTILE:
        entity = f"measured/channels/{rerun_log.entity_part(name)}"
        assert counts[entity] == measured[name].n


def test_values_and_both_timelines_round_trip(written):
    path, measured, simulated, _ = written
    pad = measured.by_role("pad_accel")
    np.testing.assert_array_equal(column(path, "measured/pad/raw", "Scalars:scalars"),
                                  pad.values)
    time_ns = column(path, "measured/pad/raw", "time")
    np.testing.assert_array_equal(time_ns, np.round(pad.t * 1e9).astype(np.int64))
    stamps = column(path, "measured/pad/raw", "timestamp")
    assert stamps[0] == START_NS
    np.testing.assert_array_equal(stamps - START_NS, time_ns)
    # The simulated run shares the measured start on the absolute timeline.
    assert column(path, "simulated/rel_vel", "timestamp")[0] == START_NS
    np.testing.assert_array_equal(column(path, "simulated/stick/state", "Scalars:scalars"),
                                  simulated["stick"].values)


def test_static_content_psd_styling_and_text(written):
    path, measured, _, _ = written
    static = static_entities(path)
    for kind in ("measured", "simulated"):
        assert {f"{kind}/psd/pad", f"{kind}/psd/disc", f"{kind}/info",
                f"{kind}/pad/raw"} <= static
    names = column(path, "measured/pad/raw", "SeriesLines:names")
    assert list(names) == ["measured pad raw [m/s^2]"]
    f, s = measured.by_role("pad_accel").psd()
    keep = (f > 0) & (s > 0)
    chunk = next(c for c in rrc.RrdReader(path).stream() if c.entity_path == "/measured/psd/pad")
    batch = chunk.to_record_batch()
    bar = batch.column("BarChart:values").to_pylist()[0][0]
    assert bar["shape"] == [keep.sum()]
    # dB re (1 µm/s²)²/Hz (ISO 1683) against frequency in Hz
    np.testing.assert_allclose(bar["buffer"], 10 * np.log10(s[keep] / 1e-12), rtol=1e-6)
    np.testing.assert_allclose(batch.column("BarChart:abscissa").to_pylist()[0][0]["buffer"],
                               f[keep])
    metrics = text_document(path, "validation/metrics")
    assert "FAIL \\(1 passed / 1 failed / 0 undecided\\)" in metrics
    assert "| r200 | 0.9 | 0.5 | 0.05 | 1 | **FAIL** | energy ratio below 200 Hz |" in metrics
    conditions = text_document(path, "validation/conditions")
    assert "| brake\\_pressure | 2e\\+05 | Pa | recording metadata |" in conditions
    assert "| k1 | 2e\\+04 |" in conditions
    info = text_document(path, "measured/info")
    assert "\\<script\\>alert\\(1\\)\\</script\\>" in info
    assert "<script>" not in info
    assert "read from rig\\.csv; scale x9\\.80665" in info


def test_blueprint_is_stored_and_rrd_verify_passes(written, tmp_path):
    path = written[0]
    reader = rrc.RrdReader(path)
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    result = rerun_cli("rrd", "verify", str(path), home=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "verified without error" in result.stdout + result.stderr


def test_atomic_write_leaves_no_temporaries_and_hostile_names_stay_inside(written):
    folder = written[0].parent
    assert sorted(p.name for p in folder.iterdir()) == ["view.rrd"]


def test_one_send_per_signal_never_per_sample():
    calls = {"log": 0, "send_columns": 0}

    class CountingStream:
        def __init__(self):
            self.stream = rerun_log.new_stream()
            self.stream.memory_recording()

        def __getattr__(self, name):
            if name in calls:
                calls[name] += 1
            return getattr(self.stream, name)

    rec = stick_slip_recording(synthetic=True, n=50_000)
    counts = rerun_log.log_all(CountingStream(), simulated=rec)
    assert sum(counts.values()) > 300_000
    assert calls["send_columns"] == len(counts)
    assert calls["log"] < 30


def test_analysis_stick_phases_drive_stick_markers(tmp_path, measured):
    from groanlab.analysis import Analysis
    from groanlab.signal.stickslip import stick_from_mask

    t = measured["rel_vel"].t
    inside = ((t >= 0.1) & (t <= 0.2)) | ((t >= 0.5) & (t <= 0.7))
    state = Signal("stick", inside.astype(float), "1", fs=measured["rel_vel"].fs)
    analysis = Analysis(features={"stick_fraction": 0.15, "r200": 0.4},
                        stick=stick_from_mask(inside, state.fs), stick_signal=state)
    assert analysis.breakaways.size == 2
    path = tmp_path / "a.rrd"
    rerun_log.write_rrd(path, measured=measured, analyses={"measured": analysis})
    counts = temporal_row_counts(path)
    assert counts["measured/stick/breakaway"] == 2
    flag = column(path, "measured/stick/state", "Scalars:scalars")
    t = measured["rel_vel"].t
    np.testing.assert_array_equal(flag, inside.astype(float))
    assert "| stick\\_fraction | 0.15 |" in text_document(path, "measured/info")


def test_non_uniform_and_empty_channels(tmp_path):
    t = np.cumsum(np.full(300, 1e-3) + np.linspace(0, 1e-4, 300))
    rec = Recording([Signal("pad acc", np.sin(t), "m/s^2", time=t, meta={"role": "pad_accel"}),
                     Signal("empty", np.array([]), "V", fs=10.0)], {"source": "x.csv"})
    path = tmp_path / "nu.rrd"
    sent = rerun_log.write_rrd(path, measured=rec)
    assert sent.entities == {"measured/pad/raw": 300}  # no filter or PSD on a non-uniform base
    assert temporal_row_counts(path) == sent.entities


def test_bad_targets_raise_groanlab_errors(tmp_path, measured):
    with pytest.raises(GroanlabError, match="nothing to log"):
        rerun_log.write_rrd(tmp_path / "x.rrd")
    with pytest.raises(GroanlabError, match="is a directory"):
        rerun_log.write_rrd(tmp_path, measured=measured)
    with pytest.raises(GroanlabError, match=r"^url http://localhost:1: expected"):
        rerun_log.log_live("connect", url="http://localhost:1", measured=measured)
    import socket

    with socket.socket() as probe:  # a port just closed: nothing listens there
        probe.bind(("127.0.0.1", 0))
        closed = probe.getsockname()[1]
    with pytest.raises(GroanlabError, match=f"no viewer listening at 127.0.0.1:{closed}"):
        rerun_log.log_live("connect", url=f"rerun+http://127.0.0.1:{closed}/proxy",
                           measured=measured)
    with pytest.raises(GroanlabError, match="unknown live target"):
        rerun_log.log_live("teleport", measured=measured)
    assert list(tmp_path.iterdir()) == []


def test_every_rerun_call_lives_in_rerun_log():
    pkg = Path(groanlab.__file__).parent
    importers = []
    for path in pkg.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            if any(n == "rerun" or n.startswith("rerun.") for n in names):
                importers.append(path.relative_to(pkg).as_posix())
    assert sorted(set(importers)) == ["viz/rerun_log.py"]


def test_analysis_object_with_stick_phases_and_psd(tmp_path, measured):
    """An Analysis with StickPhases from signal.stickslip, its own rel_vel Signal and PSD."""
    from groanlab.analysis import Analysis
    from groanlab.signal.stickslip import stick_from_mask

    pad = measured.by_role("pad_accel")
    mask = measured["rel_vel"].values == 0.0
    phases = stick_from_mask(mask, pad.fs, t0=pad.t0)
    rel_vel = Signal("rel_vel (analysis)", np.where(mask, 0.0, 0.01), "m/s", fs=pad.fs)
    f = np.linspace(0, 1000, 11)
    analysis = Analysis(features={"n_stick_phases": phases.n_stick_phases}, stick=phases,
                        rel_vel=rel_vel, psds={"pad_accel": (f, np.arange(11.0))})
    path = tmp_path / "obj.rrd"
    sent = rerun_log.write_rrd(path, measured=measured, analyses={"measured": analysis})
    assert sent.entities["measured/stick/breakaway"] == phases.breakaways.size > 10
    np.testing.assert_array_equal(column(path, "measured/stick/breakaway", "time"),
                                  np.round(phases.breakaways * 1e9).astype(np.int64))
    np.testing.assert_array_equal(column(path, "measured/rel_vel", "Scalars:scalars"),
                                  rel_vel.values)
    chunk = next(c for c in rrc.RrdReader(path).stream() if c.entity_path == "/measured/psd/pad")
    bar = chunk.to_record_batch().column("BarChart:values").to_pylist()[0][0]
    np.testing.assert_allclose(bar["buffer"], 10 * np.log10(np.arange(1.0, 11.0) / 1e-12),
                               rtol=1e-6)
    assert f"| n\\_stick\\_phases | {phases.n_stick_phases} |" in text_document(
        path, "measured/info")


def _blueprint(path: Path) -> dict[str, dict]:
    """Blueprint entity path -> {column: first value} from the .rrd's blueprint store."""
    reader = rrc.RrdReader(path)
    found: dict[str, dict] = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        row = found.setdefault(chunk.entity_path.lstrip("/"), {})
        for name in batch.schema.names:
            values = batch.column(name).to_pylist()
            if values and isinstance(values[0], list) and values[0]:
                row[name.split(":")[-1]] = values[0]
    return found


def test_default_blueprint_overlays_measured_and_simulated_and_shows_everything(written):
    path, measured, _, _ = written
    bp = _blueprint(path)
    names = {p: row["display_name"][0] for p, row in bp.items() if "display_name" in row}
    root = next(row for row in bp.values() if "contents" in row
                and all(c.startswith("container/") for c in row["contents"]))
    left, right = (bp[c]["contents"] for c in root["contents"])
    both = "measured vs simulated"
    assert [names[v] for v in left] == [
        f"pad acceleration · {both}", f"disc acceleration · {both}",
        f"relative velocity · {both}", "stick phases · simulated",  # measured: no stick
        "raw and other channels"]
    queries = {v: " ".join(bp[f"{v}/ViewContents"]["query"]) for v in left[:4]}
    for view, part in zip(left[:2], ("pad", "disc")):  # one view, both recordings
        assert f"measured/{part}/filtered" in queries[view]
        assert f"simulated/{part}/filtered" in queries[view]
    raw = [names[v] for v in bp[left[-1]]["contents"]]
    assert raw[:4] == ["pad raw · measured", "pad raw · simulated", "disc raw · measured",
                       "disc raw · simulated"]
    assert [names[v] for v in right] == [
        "PSD pad (dB re (1 µm/s²)²/Hz over Hz)", "PSD disc (dB re (1 µm/s²)²/Hz over Hz)",
        "spectrograms", "text"]
    spectrograms = [names[v] for v in bp[right[2]]["contents"]]
    assert spectrograms == ["spectrogram pad · measured (time →, frequency ↑)",
                            "spectrogram pad · simulated (time →, frequency ↑)"]
    texts = [names[v] for v in bp[right[3]]["contents"]]
    assert texts == ["metrics", "conditions, model, settings", "measured recording",
                     "simulated recording"]
    for view in left[:4]:
        ranges = bp[f"{view}/VisibleTimeRanges"]["ranges"]
        assert {r["timeline"] for r in ranges} == {"time", "timestamp"}
        assert all(r["range"] == {"start": None, "end": None} for r in ranges)  # infinite
    lo, hi = bp[f"{left[0]}/ScalarAxis"]["range"][0]
    pad = measured.by_role("pad_accel").highpass(2.0).values
    assert lo < pad.min() and hi > pad.max()
    assert bp["time_panel"]["timeline"] == ["time"]


def test_spectrogram_image_has_its_axes_documented(written):
    """The image's columns are the short-time windows on the time timeline."""
    path, measured, _, _ = written
    from groanlab.viz.content import short_time_spectrum

    t, f, _ = short_time_spectrum(measured.by_role("pad_accel").highpass(2.0))
    chunk = next(c for c in rrc.RrdReader(path).stream()
                 if c.entity_path == "/measured/spectrogram/pad")
    fmt = chunk.to_record_batch().column("Image:format").to_pylist()[0][0]
    assert (fmt["width"], fmt["height"]) == (t.size, f.size - 1)  # f = 0 left out
    axes = text_document(path, "measured/spectrogram/pad/axes")
    assert f"{t.size} short-time windows" in axes and "`time` timeline" in axes


def test_blueprint_file_is_saved_and_replaced(tmp_path, measured):
    rbl = tmp_path / "layout.rbl"
    for _ in range(2):  # the second run replaces groanlab's own blueprint file
        rerun_log.write_rrd(tmp_path / "a.rrd", measured=measured, blueprint_path=rbl)
    reader = rrc.RrdReader(rbl)
    assert len(reader.blueprints()) == 1
    with pytest.raises(GroanlabError, match=r"\.rbl"):
        rerun_log.write_rrd(tmp_path / "b.rrd", measured=measured,
                            blueprint_path=tmp_path / "layout.txt")
