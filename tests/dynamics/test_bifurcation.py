"""Sections of model trajectories and bifurcation sweeps (local pool, Dask, continuation)."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.dynamics.bifurcation import RunSettings, bifurcation
from groanlab.dynamics.sections import Section, section_run
from groanlab.errors import ParameterError
from groanlab.models import preset


def coulomb_period(p):
    """Closed form of the undamped Coulomb mass on a belt (minimal-1dof docstring)."""
    delta = (p["mu_s"] - p["mu_k"]) * p["F"] / p["k"]
    omega = np.sqrt(p["k"] / p["m"])
    return 2 * delta / p["V"] + (np.pi + 2 * np.arctan(p["V"] / (omega * delta))) / omega


def test_section_times_of_the_coulomb_oscillator_are_its_closed_form_period():
    model = preset("minimal-1dof", c=0.0)
    run = section_run(model, duration=8.0, transient=2.0)
    assert len(run.times) >= 5
    np.testing.assert_allclose(np.diff(run.times), coulomb_period(model.params), rtol=1e-6)
    assert run.channel == "pad_disp" and np.ptp(run.values) < 1e-9


def test_maxima_section_of_the_coulomb_oscillator_and_bad_sections():
    model = preset("minimal-1dof", c=0.0)
    run = section_run(model, duration=8.0, transient=2.0,
                      section=Section("maxima", channel=None, level=0.0005))
    assert run.channel == "rel_vel" and len(run.values) >= 5
    with pytest.raises(ParameterError, match="channel"):
        section_run(model, duration=1.0, section=Section("maxima", channel="nope"))
    with pytest.raises(ParameterError, match="kind"):
        Section("somewhere")
    with pytest.raises(ParameterError, match="normal"):
        section_run(model, duration=1.0, section=Section(normal=(0.0, 0.0)))


def test_wei_period_one_at_low_and_period_two_at_980_newton():
    model = preset("wei-4dof")
    settings = RunSettings(duration=0.3, transient=0.9, section=Section("maxima"))
    result = bifurcation(model, "F_N", [600.0, 980.0], settings=settings, workers=2)
    assert [p["period"] for p in result["points"]] == [1, 2]
    assert result["param"] == "F_N" and result["channel"] == "rel_vel"
    low, high = result["points"][1]["section"][-2:]
    assert abs(low - high) > 0.01  # slip peak and stick hump alternate


def test_sweep_through_a_dask_cluster_equals_the_local_pool_and_continuation():
    distributed = pytest.importorskip("distributed")
    model = preset("minimal-1dof", friction="linear", alpha=1.0, c=0.5)
    values = [8.0, 10.0, 12.0]
    settings = RunSettings(duration=3.0, transient=3.0)
    local = bifurcation(model, "F", values, settings=settings, workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        remote = bifurcation(model, "F", values, settings=settings,
                             scheduler=cluster.scheduler_address)
    continued = bifurcation(model, "F", values, settings=settings, mode="continuation")
    for a, b, c in zip(local["points"], remote["points"], continued["points"]):
        assert a["period"] == b["period"] == c["period"] == 1
        np.testing.assert_allclose(a["section"], b["section"], rtol=0, atol=0)
        np.testing.assert_allclose(a["section"][-1], c["section"][-1], rtol=1e-4)


def test_bad_sweeps_raise():
    model = preset("minimal-1dof")
    with pytest.raises(ParameterError, match="no parameter"):
        bifurcation(model, "nope", [1.0])
    with pytest.raises(ParameterError, match="mode"):
        bifurcation(model, "F", [1.0], mode="sideways")


def _fail_for(job):
    raise ParameterError("no periodic orbit")


def test_a_failing_sweep_value_is_named_by_its_parameter_in_the_error():
    from groanlab.dynamics.bifurcation import sweep_jobs
    from groanlab.parallel import parallel_map

    jobs = sweep_jobs(preset("minimal-1dof"), "F", [5.0, 6.0])
    assert repr(jobs[1]) == "F=6"
    with pytest.raises(ParameterError, match=r"^item 0 \(F=5\): no periodic orbit$"):
        parallel_map(_fail_for, jobs, scheduler="serial", progress=None)
