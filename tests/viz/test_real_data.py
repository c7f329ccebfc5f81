"""A real stick-slip measurement (Colas et al. 2019, CeCILL-B; recordings/colas2019/)
through Rerun and the report: friction force only, stick phases from its drops."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import groanlab
from groanlab.errors import DataQualityWarning
from groanlab.viz import write_report, write_rrd

from .rrd_reading import column, temporal_row_counts

EXCERPT = (Path(__file__).resolve().parents[2] / "recordings" / "colas2019"
           / "k168Nm_v42_excerpt30s.mat")


@pytest.fixture(scope="module")
def colas():
    if not EXCERPT.exists():
        pytest.fail(f"{EXCERPT} is missing: it ships with the repository")
    rec = groanlab.read(EXCERPT)
    with pytest.warns(DataQualityWarning, match="no pad channel"):
        return rec, groanlab.analyze(rec)


def test_colas_excerpt_to_rrd_keeps_every_sample_and_each_breakaway(tmp_path, colas):
    rec, analysis = colas
    force = rec.by_role("friction_force")
    path = tmp_path / "colas.rrd"
    sent = write_rrd(path, measured=rec, analyses={"measured": analysis})
    counts = temporal_row_counts(path)
    assert counts == sent.entities
    assert counts[f"measured/channels/{force.name}"] == force.n
    assert counts["measured/stick/breakaway"] == analysis.breakaways.size > 10
    np.testing.assert_array_equal(
        column(path, "measured/stick/breakaway", "time"),
        np.round(analysis.breakaways * 1e9).astype(np.int64))
    np.testing.assert_array_equal(column(path, f"measured/channels/{force.name}",
                                         "Scalars:scalars"), force.values)


def test_colas_excerpt_report_draws_force_trace_and_stick_intervals(tmp_path, colas):
    rec, analysis = colas
    html = write_report(tmp_path, measured=rec, analyses={"measured": analysis},
                        pdf=False).report
    text = html.read_text()
    for key in ("traces", "overview", "psd_force_full"):
        assert f'data-figure="{key}"' in text
    assert 'data-missing="phase"' in text  # no velocity channel: said, not faked
    assert f"{analysis['n_stick_phases']}" in text
    assert html.stat().st_size < 3 * 2**20  # envelopes keep 60 000 samples small
