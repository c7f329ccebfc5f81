"""The test matrix: its cases, its designs, and files groanlab reads with truths beside them."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import groanlab
from groanlab._util.units import STANDARD_GRAVITY
from groanlab.testbench import DESIGNS, generate, make_case, matrix, write_case
from groanlab.testbench.chain import ANALOGUE_OVERSAMPLING
from groanlab.testbench.matrix import GROAN_KINDS, QUIET_KINDS

TRUTH_KEYS = {"groan", "stick_fraction", "stick_slip_frequency_hz", "groan_frequency_hz",
              "burst_rate_hz", "topology", "law", "parameters", "chain", "snr_db"}


def test_matrix_is_deterministic_and_large_enough():
    cases = matrix(16)
    assert [c.to_dict() for c in cases] == [c.to_dict() for c in matrix(16)]
    assert [c.to_dict() for c in cases] != [c.to_dict() for c in matrix(17)]
    groan = [c for c in cases if c.kind in GROAN_KINDS]
    quiet = [c for c in cases if c.kind in QUIET_KINDS]
    assert len(groan) >= 50 and len(quiet) >= 100 and len(groan) + len(quiet) == len(cases)
    assert len({c.name for c in cases}) == len(cases)
    assert {c.kind for c in quiet} == set(QUIET_KINDS)
    assert {c.kind for c in groan} == set(GROAN_KINDS)
    assert {c.topology for c in groan} >= {"minimal-1dof", "caliper-disc-2dof",
                                          "seemann-hetzler-2dof", "wei-4dof"}
    assert {c.law for c in groan} == {"coulomb", "stribeck"}
    assert all(15 <= c.chain.snr_db <= 40 for c in groan)
    assert all(15 <= c.target_hz <= 300 for c in groan)
    assert {c.file_format for c in cases} == {"csv", "catman", "mcap"}
    assert all(c.fs_truth >= ANALOGUE_OVERSAMPLING * c.chain.fs
               and c.fs_truth >= 2.5 * (c.chain.mount_fn_hz or 0) for c in cases)


#: design -> (duration s, fs Hz) of a short run at the design's own (unscaled) frequency
_RUN = {"1dof-coulomb": (4.0, 500.0), "1dof-stribeck": (4.0, 500.0),
        "rig-coulomb": (1.0, 2000.0), "rig-stribeck": (1.0, 2000.0),
        "sh-coulomb": (0.5, 20000.0), "sh-stribeck": (0.5, 20000.0)}


@pytest.mark.parametrize("name", list(_RUN))
def test_design_values_are_what_the_designs_give(name):
    d = DESIGNS[name]
    duration, fs = _RUN[name]
    run = generate(d.topology, law=d.law, coefficients=d.coefficients, params=d.params,
                   duration=duration, fs=fs, transient=duration / 2)
    assert run.truth.stick_slip_frequency_hz == pytest.approx(d.approx_hz, rel=0.1)
    assert run.truth.pad_accel_rms_m_s2 == pytest.approx(d.approx_rms, rel=0.25)


def _cheap(kind: str, fmt: str):
    """The first case of that kind written in that format, shortened."""
    case = min((c for c in matrix(16) if c.kind == kind and c.file_format == fmt),
               key=lambda c: c.target_hz or 0)
    return dataclasses.replace(case, duration_s=min(case.duration_s, 1.0))


@pytest.mark.parametrize(("kind", "fmt"), [("groan", "catman"), ("groan", "csv"),
                                           ("bursty-groan", "mcap"), ("road", "catman"),
                                           ("hum", "csv"), ("sliding", "mcap")])
def test_written_cases_are_read_by_groanlab_with_their_truth(tmp_path, kind, fmt):
    case = _cheap(kind, fmt)
    data = make_case(case)
    rec_path, truth_path = write_case(data, tmp_path)
    truth = json.loads(truth_path.read_text())
    assert TRUTH_KEYS <= set(truth) and truth["file"] == rec_path.name
    assert truth["groan"] == (kind in GROAN_KINDS)
    rec = groanlab.read(rec_path)
    pad_name = truth["channels"]["pad_accel"]
    pad = rec[pad_name] if pad_name in [s.name for s in rec] else \
        next(s for s in rec if s.name.endswith(pad_name))
    measured = data.channels["pad_accel"]
    assert pad.n == round(case.duration_s * case.chain.fs) == measured.values.size
    scale = STANDARD_GRAVITY if measured.unit == "g" else 1.0
    # read back in SI, to the precision the file holds
    np.testing.assert_allclose(pad.values, measured.values * scale, rtol=1e-7,
                               atol=1e-7 * np.max(np.abs(measured.values * scale)))
    if kind in GROAN_KINDS:
        assert 0 < truth["stick_fraction"] < 1 and truth["stick_slip_frequency_hz"] > 0
        assert truth["topology"] == case.topology and truth["law"] == case.law
    else:
        assert truth["stick_slip_frequency_hz"] is None and truth["episodes"] == []


def test_case_truth_snr_and_range_are_the_chain_s():
    case = _cheap("groan", "csv")
    data = make_case(case)
    chain = data.case.chain
    m = data.channels["pad_accel"]
    assert chain.full_scale >= 3 * np.max(np.abs(m.clean)) / (STANDARD_GRAVITY
                                                              if chain.unit == "g" else 1)
    assert data.truth["snr_db"] == chain.snr_db
    assert data.truth["chain"]["full_scale"] == chain.full_scale


def test_groan_lines_are_the_periodogram_lines_within_a_decibel_of_its_peak():
    from groanlab.testbench.truth import GROAN_TIE_DB, spectrum_lines

    fs, n = 10_000.0, 10_000  # 1 Hz bins, every tone on a bin
    t = np.arange(n) / fs
    levels_db = {514.0: 0.0, 642.0: -0.3, 771.0: -3.0, 128.0: -0.9}
    x = sum(10 ** (db / 20) * np.sin(2 * np.pi * f * t) for f, db in levels_db.items())
    lines, width = spectrum_lines(x, fs)
    assert width == 1.0 and GROAN_TIE_DB == 1.0
    assert lines == (514.0, 642.0, 128.0)  # strongest first; 771 Hz is 3 dB down
    assert spectrum_lines(np.zeros(n), fs) == ((), 1.0)
