"""One result style: every public function returns a frozen dataclass with ``to_dict()``.

Inputs (recordings, models, specs), paths and plain lists are not results; everything
else the public API (``groanlab._API``) returns is one frozen dataclass whose
``to_dict()`` is its JSON form. Each shape is checked against numbers stated here.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import typing
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

import groanlab
from groanlab._util.jsonable import to_jsonable

#: Return types that are data given to groanlab or containers, not results.
NOT_RESULTS = {"Recording", "Model", "ValidationSpec", "Path", "list"}


def _public_functions():
    for name in groanlab._API:
        obj = getattr(groanlab, name)
        if inspect.isfunction(obj):
            yield name, obj


def test_every_public_function_returns_a_frozen_result_with_to_dict():
    wrong, n_results = [], 0
    for name, function in _public_functions():
        returned = typing.get_type_hints(function).get("return")
        origin = typing.get_origin(returned) or returned
        if returned is None or (isinstance(origin, type) and issubclass(origin, Mapping)):
            wrong.append(f"{name} -> {returned}")
            continue
        if getattr(origin, "__name__", "") in NOT_RESULTS:
            continue
        n_results += 1
        frozen = dataclasses.is_dataclass(origin) and origin.__dataclass_params__.frozen
        if not (frozen and callable(getattr(origin, "to_dict", None))):
            wrong.append(f"{name} -> {origin.__name__}: not a frozen dataclass with to_dict")
    assert n_results >= 18  # analyze, stability, bifurcation, fit, write_report, ...
    assert not wrong, "\n".join(wrong)


def test_chaos_verdict_follows_the_two_sigma_rule():
    from groanlab.dynamics.convergence import ZERO_BAND, ChaosCheck, ChaosVariant, chaos_verdict
    from groanlab.dynamics.lyapunov import LyapunovSpectrum

    def spectrum(exponents, sigma):
        return LyapunovSpectrum(np.array(exponents), np.array(sigma), float(sum(exponents)),
                                10.0, 1.0, 0.01, "duration", np.zeros((1, 3)),
                                np.zeros(2), "numba")

    chaotic = chaos_verdict(spectrum([0.5, -2.0], [0.1, 0.1]))  # 0.5 - 0.2 > 0.002
    regular = chaos_verdict(spectrum([-0.5, -2.0], [0.1, 0.1]))  # -0.5 + 0.2 <= 0.002
    undecided = chaos_verdict(spectrum([0.1, -2.0], [0.1, 0.1]))  # 0.1 - 0.2 < 0 < 0.3
    assert (chaotic.verdict, regular.verdict, undecided.verdict) == (
        "chaotic", "regular", "undecided")
    assert chaotic.to_dict() == {"verdict": "chaotic", "maximal_exponent": 0.5,
                                 "uncertainty": pytest.approx(0.2),
                                 "zero_band": pytest.approx(ZERO_BAND * 2.0)}
    check = ChaosCheck(False, chaotic, (ChaosVariant("longer transient", undecided),))
    data = check.to_dict()
    assert list(data) == ["converged", "verdict", "maximal_exponent", "uncertainty",
                          "zero_band", "variants"]
    assert data["variants"] == [{"name": "longer transient", **undecided.to_dict()}]
    with pytest.raises(dataclasses.FrozenInstanceError):
        check.converged = True  # type: ignore[misc]


def test_period_check_json_keeps_its_keys():
    from groanlab.dynamics.convergence import PeriodCheck, PeriodVariant

    variant = PeriodVariant("tighter tolerance", "periodic", 2, False, 0.6)
    assert PeriodCheck(True, 2, "periodic", (variant,)).to_dict() == {
        "converged": True, "period": 2, "status": "periodic",
        "variants": [{"name": "tighter tolerance", "status": "periodic", "period": 2,
                      "aperiodic": False, "transient": 0.6}]}


def test_study_point_json_names_an_error_only_when_there_is_one():
    from groanlab.dynamics.study import COLUMNS, ParameterStudy, StudyPoint

    ok = StudyPoint(1.0, 2.0, 0.5, 0.25, 1e-3, 300.0, True, "x1", "m")
    failed = StudyPoint(2.0, *[float("nan")] * 5, False, None, error="too long")
    study = ParameterStudy("k1", "m", 6.0, 3.0, (ok, failed))
    np.testing.assert_array_equal(study.values, [1.0, 2.0])
    np.testing.assert_array_equal(study.column("mean_stick_s"), [0.25, np.nan])
    data = study.to_dict()
    assert data["columns"] == COLUMNS
    assert set(data["points"][0]) == {"value", *COLUMNS, "stick_slip", "amplitude_channel",
                                      "amplitude_unit"}
    assert set(data["points"][1]) == {"value", *COLUMNS, "stick_slip", "amplitude_channel",
                                      "error"}
    with pytest.raises(groanlab.GroanlabError, match="no column 'amplitude_unit'"):
        study.column("amplitude_unit")


def test_batch_summary_counts_its_rows():
    from groanlab.validate.batch import BatchSummary, summary_row

    results = ({"verdict": "pass", "recording": {"path": "a.csv"}},
               {"verdict": "fail", "recording": {"path": "b.csv"}, "failed": ["m"]},
               {"verdict": "error", "recording": {"path": "c.csv"}, "error": "bad"})
    rows = tuple(summary_row(r, resumed=i == 0) for i, r in enumerate(results))
    summary = BatchSummary("fail", rows, results, 1)
    assert (summary.n_recordings, summary.n_pass, summary.n_fail, summary.n_undecided,
            summary.n_error) == (3, 1, 1, 0, 1)
    data = summary.to_dict()
    assert list(data) == ["verdict", "n_recordings", "n_pass", "n_fail", "n_undecided",
                          "n_error", "n_resumed", "recordings", "results"]
    assert data["recordings"][1] == {"path": "b.csv", "verdict": "fail", "failed": ["m"],
                                     "undecided": [], "error": None, "resumed": False}
    json.dumps(to_jsonable(data), allow_nan=False)


def test_report_files_name_only_what_was_written():
    from groanlab.viz.report import ReportFiles

    files = ReportFiles(Path("r/report.html"), Path("r/results.json"))
    assert files.to_dict() == {"report": "r/report.html", "results": "r/results.json"}
    assert set(ReportFiles(*files.paths.values(), junit=Path("r/junit.xml")).paths) == {
        "report", "results", "junit"}


def test_rrd_file_sums_its_entities():
    from groanlab.viz.rerun_log import RrdFile

    written = RrdFile(Path("a.rrd"), {"measured/pad/raw": 300, "measured/stick/state": 300})
    assert written.to_dict() == {"path": "a.rrd", "entities": dict(written.entities),
                                 "samples": 600}


def test_a_trajectory_is_json_with_its_states_per_coordinate():
    import json

    model = groanlab.preset("minimal-1dof")
    run = groanlab.trajectory(model, duration=0.05, fs=1000.0)
    data = json.loads(json.dumps(run.to_dict()))
    assert data["t"] == pytest.approx(run.t.tolist())
    name = run.dof_names[0]
    assert data["q"][name] == pytest.approx(run.q[:, 0].tolist())
    assert data["v"][name] == pytest.approx(run.v[:, 0].tolist())
    assert len(data["stick"]) == run.stick.shape[1] and len(data["stick"][0]) == run.t.size
    assert data["stats"]["steps"] == run.stats["steps"]

