"""The engine against physics solvable exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

import groanlab as gl
from groanlab.models.lumped import Model, Sensor


def _belt(**params):
    return gl.preset("minimal-1dof", c=0.0, **params)


def test_coulomb_belt_stick_slip_period_matches_the_closed_form():
    p = {"m": 2.0, "k": 8000.0, "F": 50.0, "V": 0.01, "mu_s": 0.5, "mu_k": 0.3}
    rec = gl.simulate(_belt(**p), duration=2.0, fs=1000.0)
    tr = rec.meta["simulation"]["transitions"]
    t, onset = tr["t"], tr["stick_onset"]
    w = math.sqrt(p["k"] / p["m"])
    delta = (p["mu_s"] - p["mu_k"]) * p["F"] / p["k"]
    stick = 2 * delta / p["V"]
    slip = (math.pi + 2 * math.atan(p["V"] / (w * delta))) / w
    onsets, breaks = t[onset], t[~onset]
    assert onsets.size > 5
    periods = np.diff(onsets[1:])  # after the first stick
    assert np.allclose(periods, stick + slip, rtol=1e-3)
    assert np.allclose(periods, stick + slip, rtol=1e-7)  # in fact far better than 0.1 %
    after = breaks[breaks > onsets[1]][: onsets.size - 2]
    assert np.allclose(after - onsets[1: 1 + after.size], stick, rtol=1e-7)


def test_stick_is_exact_and_independent_of_the_output_rate():
    model = _belt()
    a = gl.simulate(model, duration=2.0, fs=1000.0)
    b = gl.simulate(model, duration=2.0, fs=37.0)
    ta, tb = (r.meta["simulation"]["transitions"]["t"] for r in (a, b))
    assert np.allclose(ta, tb, rtol=0, atol=1e-12)
    stuck = a["stick"].values == 1
    assert stuck.mean() > 0.5
    assert np.all(a["rel_vel"].values[stuck] == pytest.approx(0.0, abs=1e-15))
    # in stick the friction force is the spring force (constraint force), within mu_s F
    force = a["friction_force"].values[stuck]
    assert np.allclose(force, model.params["k"] * a["pad_disp"].values[stuck], rtol=1e-9)
    assert np.all(np.abs(force) <= 0.6 * 10.0 * (1 + 1e-12))


def test_linear_free_response_matches_the_eigen_solution():
    M = np.array([[2.0, 0.3], [0.3, 1.0]])
    K = np.array([[3000.0, -1000.0], [-1000.0, 1500.0]])
    C = np.array([[1.2, -0.4], [-0.4, 0.8]])
    sensors = {"q0": Sensor(None, "m", q=[1.0, 0.0]), "q1": Sensor(None, "m", q=[0.0, 1.0]),
               "v0": Sensor(None, "m/s", v=[1.0, 0.0])}
    model = Model("linear-2dof", ("a", "b"), M, C, K, np.zeros(2), (), sensors)
    x0 = np.array([1e-3, -2e-3, 0.05, 0.01])
    rec = gl.simulate(model, duration=0.5, fs=2000.0, x0=x0, rtol=1e-12, atol=1e-15)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    t = rec["q0"].t
    exact = np.array([scipy.linalg.expm(A * ti) @ x0 for ti in t[::50]])
    for i, name in enumerate(("q0", "q1", "v0")):
        col = i if i < 2 else 2
        scale = np.max(np.abs(exact[:, col]))
        err = np.max(np.abs(rec[name].values[::50] - exact[:, col])) / scale
        assert err < 1e-8, (name, err)


def test_recording_contract():
    rec = gl.simulate(gl.preset("caliper-disc-2dof"), duration=0.5, fs=400.0)
    assert rec.meta["synthetic"] is True and rec.meta["model"] == "caliper-disc-2dof"
    assert rec.meta["conditions"] == {"normal_force": 10.0, "sliding_speed": 0.001}
    assert rec.meta["params"]["k1"] == 10000.0
    for role in ("pad_accel", "disc_accel", "pad_vel", "disc_vel", "pad_disp", "disc_disp",
                 "rel_vel", "friction_force", "stick"):
        sig = rec.by_role(role)
        assert sig.fs == 400.0 and sig.n == 201
    assert rec.by_role("pad_accel").unit == "m/s^2" and rec.by_role("rel_vel").unit == "m/s"
    # velocities are absolute: the pad starts at the chassis creep speed
    assert rec["pad_vel"].values[0] == pytest.approx(0.001)


def test_bad_run_settings_name_the_setting():
    m = gl.preset("minimal-1dof")
    with pytest.raises(gl.ParameterError, match="duration"):
        gl.simulate(m, duration=-1.0, fs=100.0)
    with pytest.raises(gl.ParameterError, match="fs"):
        gl.simulate(m, duration=1.0, fs=0.0)
    with pytest.raises(gl.ParameterError, match="x0"):
        gl.simulate(m, duration=1.0, fs=100.0, x0=[0.0])
    with pytest.raises(TypeError):
        gl.simulate(m, 1.0, 100.0)
    with pytest.raises(gl.ParameterError, match="rtol = 0 must be > 0"):
        gl.simulate(m, duration=1.0, fs=100.0, rtol=0.0)
    with pytest.raises(gl.ParameterError, match="atol = -1 must be > 0"):
        gl.simulate_ensemble(m, param="F", values=[10.0], duration=1.0, atol=-1.0)


def test_a_run_too_long_for_memory_is_a_parameter_error():
    m = gl.preset("minimal-1dof")  # 1e15 samples x 16 bytes: beyond any address space
    with pytest.raises(gl.ParameterError, match="too many to hold in memory"):
        gl.simulate(m, duration=1e12, fs=1000.0)
