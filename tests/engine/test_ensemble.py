"""Sections and ensembles: same numbers as single runs, sections located exactly."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import groanlab as gl


def test_ensemble_features_equal_single_runs():
    model = gl.preset("minimal-1dof")
    values = [8.0, 10.0, 12.0]
    out = gl.simulate_ensemble(model, param="F", values=values, duration=6.0, transient=2.0)
    for i, v in enumerate(values):
        rec = gl.simulate(model.with_params(F=v), duration=6.0, fs=100.0, transient=2.0)
        f = rec.meta["simulation"]["features"]
        assert out.features["stick_slip_frequency_hz"][i] == pytest.approx(
            f["stick_slip_frequency_hz"], rel=1e-12)
        assert out.features["stick_fraction"][i] == pytest.approx(f["stick_fraction"],
                                                                     rel=1e-12)


def test_sections_of_the_coulomb_belt_are_one_per_period():
    p = {"m": 2.0, "k": 8000.0, "F": 50.0, "V": 0.01, "mu_s": 0.5, "mu_k": 0.3}
    model = gl.preset("minimal-1dof", c=0.0, **p)
    run = gl.section_run(model, duration=2.0, transient=0.3)
    w = math.sqrt(p["k"] / p["m"])
    delta = 0.2 * p["F"] / p["k"]
    period = 2 * delta / p["V"] + (math.pi + 2 * math.atan(p["V"] / (w * delta))) / w
    assert run.times.size >= 3
    assert np.allclose(np.diff(run.times), period, rtol=1e-7)
    # on the section w.q' = 0 (rel_vel through V, rising): the pad at rest, to the accuracy
    # of the 4th-order dense output (the velocity scale is V = 0.01 m/s)
    assert np.allclose(run.states[:, 1], 0.0, atol=1e-6)
    # the same point of the limit cycle every period
    assert np.allclose(run.states[:, 0], run.states[0, 0], rtol=1e-5)
    # the ensemble locates the same crossings
    out = gl.simulate_ensemble(model, param=None, values=[None], duration=2.0, transient=0.3)
    assert np.array_equal(out.sections[0][:, 0], run.times)
    assert out.n_crossings[0] == run.times.size


def test_ensemble_to_dict_is_json_with_the_runs_features():
    model = gl.preset("minimal-1dof")
    out = gl.simulate_ensemble(model, param="F", values=[8.0, 10.0], duration=3.0,
                               transient=1.0)
    assert isinstance(out, gl.Ensemble)
    d = json.loads(json.dumps(out.to_dict(), allow_nan=False))
    assert d["param"] == "F" and d["values"] == [8.0, 10.0]
    assert d["n_crossings"] == out.n_crossings.tolist()
    assert len(d["sections"]) == 2 and len(d["sections"][1]) == out.sections[1].shape[0]
    assert d["sections"][1][0] == out.sections[1][0].tolist()
    assert d["features"]["n_stick_phases"] == out.features["n_stick_phases"].tolist()
    # the default section: rel_vel = w . q' + V rising through V (w . q' = 0)
    assert d["section"]["normal"] == [0.0, *model.contacts[0].w.tolist()]
    assert d["section"]["direction"] == 1


def test_bad_ensemble_input():
    model = gl.preset("minimal-1dof")
    with pytest.raises(gl.ParameterError, match="zz"):
        gl.simulate_ensemble(model, param="zz", values=[1.0], duration=1.0)
    with pytest.raises(gl.ParameterError, match="section normal"):
        gl.simulate_ensemble(model, param=None, values=[None], duration=1.0,
                             section={"normal": [1.0]})
    with pytest.raises(gl.ParameterError, match="section normal"):
        gl.section_run(model, duration=1.0, section=gl.Section(normal=(1.0,)))


def test_kernels_of_every_model_shape_agree_with_single_runs_in_one_process():
    # one kernel is compiled (and cached) per shape (2n states, nc contacts); running
    # several shapes in one process must not mix them up
    cases = [("minimal-1dof", "F", [9.0, 11.0], 4.0), ("caliper-wheel-3dof", "F", [10.0], 8.0),
             ("wei-4dof", "F_N", [900.0, 1100.0], 0.1), ("wheel-2dof", "F", [10.0], 8.0)]
    for name, param, values, duration in cases:
        model = gl.preset(name)
        out = gl.simulate_ensemble(model, param=param, values=values, duration=duration,
                                   transient=duration / 4)
        for i, v in enumerate(values):
            rec = gl.simulate(model.with_params(**{param: v}), duration=duration, fs=50.0,
                              transient=duration / 4)
            f = rec.meta["simulation"]["features"]
            for key in ("stick_fraction", "n_stick_phases", "rel_vel_max"):
                assert out.features[key][i] == pytest.approx(f[key], rel=1e-12), (name, key)
