"""Sections of model trajectories and bifurcation sweeps (local pool, Dask, continuation)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from groanlab.dynamics.bifurcation import RunSettings, bifurcation
from groanlab.dynamics.sections import Section, sampled_run, section_run
from groanlab.dynamics.settle import MAX_TRANSIENT, linear_settle_time
from groanlab.engine.simulate import trajectory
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


def test_a_sampled_run_is_the_trajectory_and_the_section_run_of_its_grid():
    # one integration gives a settle window both: the channel and final state of the
    # trajectory on the grid k / fs, and the crossings of a section run to the grid's end
    model = preset("minimal-1dof", friction="tanh-exp", V=0.05)
    fs, duration = 284.7, 3.0
    run = sampled_run(model, duration=duration, fs=fs, section=Section("crossing"))
    traj = trajectory(model, duration=duration, fs=fs)
    t_end = (np.floor(duration * fs + 1e-9)) / fs
    cut = section_run(model, duration=t_end, section=Section("crossing"))
    pad = model.sensors["pad_disp"]
    assert np.array_equal(run.t, traj.t)
    assert np.array_equal(run.samples, traj.y[:, :1] @ pad.q + traj.y[:, 1:] @ pad.v
                          + pad.offset)
    assert np.array_equal(run.crossings.final_state, traj.y[-1])
    assert run.crossings.times.size >= 3 and run.crossings.channel == "pad_disp"
    assert np.array_equal(run.crossings.times, cut.times)
    assert np.array_equal(run.crossings.values, cut.values)
    maxima = sampled_run(model, duration=1.0, fs=fs, section=Section("maxima"))
    assert maxima.crossings.times.size == 0 and maxima.samples.size == 285


@pytest.mark.parametrize("mode", ["restart", "continuation"])
def test_wei_defaults_give_period_one_at_600_and_period_two_at_980_newton(mode):
    result = bifurcation(preset("wei-4dof"), "F_N", [600.0, 980.0], mode=mode, workers=2,
                         progress=None)
    assert [p.period for p in result.points] == [1, 2]
    assert [p.status for p in result.points] == ["periodic", "periodic"]
    assert result.periods == {600.0: 1, 980.0: 2}
    data = result.to_dict()
    assert data["channel"] == "rel_vel"
    assert data["settings"]["section"]["kind"] == "maxima"
    assert data["settings"]["transient"] == "settled"
    assert [p["period"] for p in data["points"]] == [1, 2]
    json.dumps(data)  # plain JSON types
    low, high = sorted(result.points[1].section[-2:])
    assert high - low > 0.01  # slip peak and stick hump alternate
    # the settled transient is at least the decay time of the slowest linear mode
    assert all(p.transient >= linear_settle_time(preset("wei-4dof"))[0]
               for p in result.points)


def test_linear_settle_time_is_the_slowest_decay_to_one_thousandth():
    # steady sliding of the linear-law 1-DOF: Re lambda = -(c - alpha F) / (2 m)
    model = preset("minimal-1dof", friction="linear", m=1, k=1e4, c=10, F=10, V=0.1,
                   alpha=0.05)
    seconds, notes = linear_settle_time(model)
    assert seconds == pytest.approx(np.log(1e3) / 4.75, rel=1e-9) and notes == []
    slow = model.with_params(c=1.0)  # Re lambda = -0.25: 27.6 s, capped
    seconds, notes = linear_settle_time(slow)
    assert seconds == MAX_TRANSIENT and "capped" in notes[0]
    # wei-4dof: the rigid-body root is ignored, the driveline's -4.729 1/s sets the time
    seconds, _ = linear_settle_time(preset("wei-4dof", F_N=600.0))
    assert seconds == pytest.approx(np.log(1e3) / 4.729, rel=1e-3)


def test_a_decaying_oscillation_is_still_settling_not_aperiodic():
    model = preset("minimal-1dof", friction="linear", m=1, k=1e4, c=1, F=10, V=0.1,
                   alpha=0.05)
    settings = RunSettings(duration=0.5, max_transient=3.0)
    (point,) = bifurcation(model, "F", [10.0], settings=settings, workers=1,
                           progress=None).points
    assert point.status == "still settling" and point.settling
    assert point.period is None and point.aperiodic is False
    assert any("still settling" in note for note in point.notes)


@pytest.mark.slow
@pytest.mark.parametrize("force, period", [(600.0, 1), (980.0, 2)])
def test_wei_section_agrees_with_an_independent_lsoda_run(force, period):
    from wei_reference import rel_vel_maxima, smallest_period

    model = preset("wei-4dof", F_N=force)
    (point,) = bifurcation(model, "F_N", [force], workers=1, progress=None).points
    p = {**model.params, **dict(model.contacts[0].coefficients)}
    start = point.transient
    maxima = rel_vel_maxima(p, duration=start + 1.0, keep_after=start)
    assert point.period == smallest_period(maxima, point.tolerance) == period
    ours = np.sort(point.section[-period:])
    np.testing.assert_allclose(ours, np.sort(maxima[-period:]), atol=1e-5)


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
    for a, b, c in zip(local.points, remote.points, continued.points):
        assert a.period == b.period == c.period == 1
        np.testing.assert_allclose(a.section, b.section, rtol=0, atol=0)
        np.testing.assert_allclose(a.section[-1], c.section[-1], rtol=1e-4)


def test_bad_sweeps_raise():
    model = preset("minimal-1dof")
    with pytest.raises(ParameterError, match="no parameter"):
        bifurcation(model, "nope", [1.0])
    with pytest.raises(ParameterError, match="mode"):
        bifurcation(model, "F", [1.0], mode="sideways")


def _fail_for(job):
    raise ParameterError("no periodic orbit")


def test_a_failing_sweep_value_is_named_by_its_parameter_in_the_error():
    from groanlab._util.parallel import parallel_map
    from groanlab.dynamics.bifurcation import sweep_jobs

    jobs = sweep_jobs(preset("minimal-1dof"), "F", [5.0, 6.0])
    assert repr(jobs[1]) == "F=6"
    with pytest.raises(ParameterError, match=r"^item 0 \(F=5\): no periodic orbit$"):
        parallel_map(_fail_for, jobs, scheduler="serial", progress=None)


def test_a_slowly_growing_oscillation_never_settles_as_aperiodic():
    from groanlab.dynamics.settle import Window, windows_agree

    # maxima of an oscillation growing like exp(0.05 t) (unstable sliding, alpha = 0.11
    # of the linear 1-DOF): 5 % per 1 s window, within the aperiodic agreement band
    t = np.arange(32) * 0.0628
    first, second = 0.06 * np.exp(0.05 * t), 0.06 * np.exp(0.05 * (t + 2.0))
    a = Window(first, "rel_vel", -first[-1], first[-1], np.zeros(2))
    b = Window(second, "rel_vel", -second[-1], second[-1], np.zeros(2))
    assert not windows_agree(a, b, 8)
    rng = np.random.default_rng(1)
    chaotic = [Window(v, "rel_vel", -0.1, 0.1, np.zeros(2))
               for v in rng.uniform(0.05, 0.1, size=(2, 32))]
    assert windows_agree(*chaotic, 8)
