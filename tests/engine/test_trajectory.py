"""groanlab.trajectory: the states of a run without the recording, same integration."""

from __future__ import annotations

import numpy as np
import pytest
from scipy_reference import eigen_solution, linear_2dof

import groanlab as gl


@pytest.mark.parametrize("friction", ["coulomb", "tanh-exp"])
def test_trajectory_is_the_simulation_s_states_and_stick_flags(friction):
    model = gl.preset("minimal-1dof", friction=friction)
    rec = gl.simulate(model, duration=1.0, fs=500.0)
    tr = gl.trajectory(model, duration=1.0, fs=500.0)
    assert tr.y.shape == (501, 2) and tr.stick.shape == (501, 1)
    assert np.array_equal(tr.t, rec["rel_vel"].t)
    assert np.array_equal(tr.stick[:, 0], rec["stick"].values.astype(np.int8))
    assert tr.stick.mean() > 0.2  # it does stick-slip
    sensor = model.sensors["pad_disp"]
    assert np.allclose(tr.q @ sensor.q, rec["pad_disp"].values, rtol=0, atol=1e-15)
    c = model.contacts[0]
    rel = (tr.v @ c.w + c.v_drive) * model.sensors["rel_vel"].offset / c.v_drive
    assert np.allclose(rel, rec["rel_vel"].values, rtol=0, atol=1e-15)
    sim = rec.meta["simulation"]
    for key in ("method", "steps", "rejected_steps", "rodas_steps", "rhs_evaluations"):
        assert tr.stats[key] == sim[key], key
    assert tr.dof_names == tuple(model.dof_names)


def test_trajectory_of_a_linear_model_is_its_eigen_solution():
    model = linear_2dof()
    x0 = np.array([1e-3, -2e-3, 0.05, 0.01])
    tr = gl.trajectory(model, duration=0.5, fs=2000.0, x0=x0, rtol=1e-12, atol=1e-15)
    exact = eigen_solution(model, x0, tr.t[::50])
    err = np.max(np.abs(tr.y[::50] - exact), axis=0) / np.max(np.abs(exact), axis=0)
    assert np.all(err < 1e-8), err


@pytest.mark.parametrize("kwargs, match", [
    ({"duration": -1.0, "fs": 100.0}, "duration"),
    ({"duration": 1.0, "fs": 0.0}, "fs"),
    ({"duration": 1.0, "fs": 100.0, "rtol": 2.0}, "rtol"),
    ({"duration": 1.0, "fs": 100.0, "x0": [1.0]}, "x0"),
    ({"duration": 1.0, "fs": 100.0, "method": "euler"}, "method"),
])
def test_trajectory_refuses_bad_settings_by_name(kwargs, match):
    with pytest.raises(gl.ParameterError, match=match):
        gl.trajectory(gl.preset("minimal-1dof"), **kwargs)
