"""Batch validation: a folder of recordings, in parallel, resumable, local pool == Dask."""

from __future__ import annotations

import warnings

import pytest
from validate_rig import STRUCTURE, rig_recording, spec_text

from groanlab.validate.batch import result_path, validate_batch
from groanlab.validate.spec import load_spec, with_overrides


@pytest.fixture(scope="module")
def batch_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("batch")
    runs = folder / "runs"
    runs.mkdir()
    short = {"duration": 2.0, "fs": 2000.0}
    rig_recording(runs / "a.csv", seed=11, **short)
    rig_recording(runs / "b.csv", seed=12, noise=(0.1, 0.08), **short)
    rig_recording(runs / "c.csv", seed=13, params={"k1": STRUCTURE["k1"] * 1.6}, **short)
    (runs / "d.csv").write_text("this is not a recording\n", encoding="utf-8")
    (folder / "spec.toml").write_text(spec_text("runs/*.csv"), encoding="utf-8")
    return folder


def run_batch(spec, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return validate_batch(spec, progress=None, **kwargs)


def verdicts(summary):
    return {row.path.rsplit("/", 1)[-1]: row.verdict for row in summary.recordings}


@pytest.fixture(scope="module")
def pooled(batch_dir):
    """The batch run once on the local process pool, storing its results."""
    return run_batch(load_spec(batch_dir / "spec.toml"), results=batch_dir / "results",
                     workers=2)


def test_batch_judges_each_recording_and_resumes(batch_dir, pooled):
    spec = load_spec(batch_dir / "spec.toml")
    results = batch_dir / "results"
    first = pooled
    found = verdicts(first)
    # b.csv is the noisier recording of the true model: it never fails, and may be
    # undecided (2 s in 4 segments: a stick-fraction uncertainty near half the tolerance)
    assert found.pop("b.csv") in ("pass", "undecided")
    assert first.recordings[1].failed == ()
    assert found == {"a.csv": "pass", "c.csv": "fail", "d.csv": "error"}
    assert (first.n_pass + first.n_undecided, first.n_fail, first.n_error,
            first.n_resumed) == (2, 1, 1, 0)
    assert first.verdict == "fail"
    error_row = first.recordings[3]
    assert "d.csv" in error_row.error and "\n" not in error_row.error
    assert "stick_slip_frequency_error" in first.recordings[2].failed
    for path in spec.recording_paths():
        assert result_path(results, path).is_file()
    # an interrupted batch: one result is missing, the rest are taken as stored
    result_path(results, spec.recording_paths()[1]).unlink()
    again = run_batch(spec, results=results, workers=2)
    assert again.n_resumed == 3 and verdicts(again) == verdicts(first)
    assert [r.resumed for r in again.recordings] == [True, False, True, True]
    assert again.results[1]["metrics"] == first.results[1]["metrics"]
    # another spec (a tolerance changed) recomputes everything
    stricter = with_overrides(spec, {"metrics": {"stick_fraction_difference": 0.01}})
    third = run_batch(stricter, results=results, workers=2)
    assert third.n_resumed == 0


def test_dask_local_cluster_gives_the_same_results_as_the_pool(batch_dir, pooled):
    distributed = pytest.importorskip("distributed")
    spec = load_spec(batch_dir / "spec.toml")
    local = pooled
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = run_batch(spec, scheduler=client)
    assert verdicts(remote) == verdicts(local)
    for a, b in zip(local.results, remote.results, strict=True):
        assert a["metrics"] == b["metrics"]


@pytest.fixture
def two_runs(tmp_path):
    """A batch of two passing recordings with a results folder, run once."""
    runs = tmp_path / "runs"
    runs.mkdir()
    short = {"duration": 2.0, "fs": 2000.0}
    rig_recording(runs / "a.csv", seed=11, **short)
    rig_recording(runs / "b.csv", seed=12, **short)
    (tmp_path / "spec.toml").write_text(spec_text("runs/*.csv"), encoding="utf-8")
    spec = load_spec(tmp_path / "spec.toml")
    first = run_batch(spec, results=tmp_path / "results", scheduler="serial")
    assert verdicts(first) == {"a.csv": "pass", "b.csv": "pass"}
    return tmp_path, spec, first


def test_resume_revalidates_only_the_recording_whose_content_changed(two_runs):
    """Same path, other samples: the stored "pass" is not reused; a touched file is."""
    import os

    folder, spec, first = two_runs
    short = {"duration": 2.0, "fs": 2000.0}
    # a.csv now holds a stiffer structure (another stick-slip frequency): it must fail
    rig_recording(folder / "runs" / "a.csv", seed=11, params={"k1": STRUCTURE["k1"] * 1.6},
                  **short)
    os.utime(folder / "runs" / "b.csv")  # same bytes, newer time
    again = run_batch(spec, results=folder / "results", scheduler="serial")
    assert [r.resumed for r in again.recordings] == [False, True]
    assert verdicts(again) == {"a.csv": "fail", "b.csv": "pass"}
    assert again.results[1]["metrics"] == first.results[1]["metrics"]
    key = again.results[0]["resume_key"]
    from groanlab import __version__
    from groanlab._util.content_key import file_sha256

    assert key["content_sha256"] == file_sha256(folder / "runs" / "a.csv")
    assert key["version"] == __version__ and key["settings"] == again.results[0][
        "spec_fingerprint"]


def test_an_internal_error_on_one_recording_is_an_error_row(two_runs, monkeypatch):
    """A bug on one recording: its row names it, the other is validated, nothing stored
    for it (a re-run retries it)."""
    from groanlab.validate import batch

    folder, spec, _ = two_runs
    real = batch.validate_model

    def broken_on_a(one, *, recording):
        if recording.name == "a.csv":
            raise ZeroDivisionError("float division by zero")
        return real(one, recording=recording)

    monkeypatch.setattr(batch, "validate_model", broken_on_a)
    fresh = folder / "fresh"
    summary = run_batch(spec, results=fresh, scheduler="serial")
    assert verdicts(summary) == {"a.csv": "error", "b.csv": "pass"}
    row = summary.recordings[0]
    assert "a.csv" in row.error and "internal error ZeroDivisionError" in row.error
    assert not result_path(fresh, spec.recording_paths()[0]).exists()
    assert result_path(fresh, spec.recording_paths()[1]).is_file()
