"""groan_confidence: the cases decided by definition and the fitted model's physical signs."""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import pytest

from groanlab.signal.evidence import (
    CALIBRATION,
    Evidence,
    groan_probability,
    not_stick_slip,
    terms,
)

#: Stick-slip as the bench's Coulomb rig shows it (tests/signal/test_bench_features.py).
CLEAN = Evidence(n_cycles=60, unidirectional=1.0, direction=1.0, closure=0.95,
                 interval_cv=0.003, contrast=0.7, stick_fraction=0.8)


def _fit_module():
    path = Path(__file__).parents[2] / "benchmarks" / "fit_confidence.py"
    spec = importlib.util.spec_from_file_location("fit_confidence", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("change", [{"n_cycles": 2}, {"stick_fraction": 0.02},
                                    {"stick_fraction": 0.995}, {"stick_fraction": 0.0}])
def test_excluded_by_definition(change):
    ev = dataclasses.replace(CLEAN, **change)
    assert not_stick_slip(ev)
    assert groan_probability(ev) == 0.0


def test_clean_stick_slip_is_confident_and_a_knock_is_not():
    assert groan_probability(CLEAN) > 0.95
    knock = dataclasses.replace(CLEAN, closure=0.5, direction=0.5, interval_cv=0.9)
    assert groan_probability(knock) < 0.05


def test_unmeasured_criteria_count_against():
    ev = dataclasses.replace(CLEAN, closure=float("nan"), direction=float("nan"))
    t = terms(ev)
    assert t["closure"] == t["direction"] == pytest.approx(-4.595, abs=1e-3)
    assert groan_probability(ev) < 0.01


def test_weights_have_their_physical_signs_and_fit_reproduces_them():
    fit = _fit_module()
    for name, sign in fit.SIGNS.items():
        assert CALIBRATION[name] * sign >= 0, name
    # the fit on rows made from known evidence separates them, with the same signs
    rows = []
    for i in range(40):
        good = dataclasses.replace(CLEAN, closure=0.9 + 0.002 * i, n_cycles=20 + i)
        bad = dataclasses.replace(CLEAN, closure=0.4 + 0.01 * i, direction=0.5,
                                  interval_cv=0.5 + 0.01 * i)
        rows += [{"evidence": dataclasses.asdict(good), "truth_groan": True},
                 {"evidence": dataclasses.asdict(bad), "truth_groan": False}]
    weights = fit.fit(rows)
    assert all(weights[k] * s >= 0 for k, s in fit.SIGNS.items())
    brier, right_groan, right_other, n = fit.score(rows, weights)
    assert n == 80 and right_groan == right_other == 1.0 and brier < 0.01

