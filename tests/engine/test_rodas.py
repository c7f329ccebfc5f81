"""Rodas5P and the automatic Dormand-Prince/Rodas5P switch, against closed forms and scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy_reference import eigen_solution

import groanlab as gl
from groanlab.engine.simulate import resolve_method
from groanlab.errors import ParameterError
from groanlab.models.lumped import Model, Sensor


def _stiff_linear_model():
    """Two masses, one on a very stiff damper: eigenvalues near -2e5 1/s and +-40j 1/s."""
    M = np.diag([1.0, 0.01])
    K = np.array([[1600.0, -100.0], [-100.0, 100.0]])
    C = np.array([[0.5, 0.0], [0.0, 2000.0]])
    sensors = {"q0": Sensor(None, "m", q=[1.0, 0.0]), "q1": Sensor(None, "m", q=[0.0, 1.0]),
               "v0": Sensor(None, "m/s", v=[1.0, 0.0]), "v1": Sensor(None, "m/s", v=[0.0, 1.0])}
    return Model("stiff-linear-2dof", ("a", "b"), M, C, K, np.zeros(2), (), sensors)


@pytest.mark.parametrize("method", ["rodas5p", "auto"])
def test_stiff_linear_free_response_matches_the_eigen_solution(method):
    model = _stiff_linear_model()
    x0 = np.array([1e-3, -2e-3, 0.05, 0.01])
    # at tolerances this tight the stiff mode is at round-off level, where Hairer's test
    # alone does not see it: the switch also checks the Jacobian's spectral radius
    rec = gl.simulate(model, duration=0.5, fs=2000.0, x0=x0, rtol=1e-11, atol=1e-15,
                      method=method)
    exact = eigen_solution(model, x0, rec["q0"].t[::25])
    for col, name in enumerate(("q0", "q1", "v0", "v1")):
        scale = np.max(np.abs(exact[:, col]))
        err = np.max(np.abs(rec[name].values[::25] - exact[:, col])) / scale
        assert err < 1e-8, (name, err)
    sim = rec.meta["simulation"]
    assert sim["method"] == method and sim["rodas_steps"] > 0.5 * sim["steps"]
    assert sim["steps"] < 1500  # Dormand-Prince, stability-bound: 35,000 steps


def test_rodas_error_falls_with_the_tolerance_and_its_dense_output_is_accurate():
    model = _stiff_linear_model()
    x0 = np.array([1e-3, -2e-3, 0.05, 0.01])
    errors, steps = [], []
    for rtol in (1e-5, 1e-7, 1e-9):
        # output at 20 kHz: most samples fall inside steps, on the dense output
        rec = gl.simulate(model, duration=0.2, fs=20000.0, x0=x0, rtol=rtol, atol=rtol * 1e-4,
                          method="rodas5p")
        exact = eigen_solution(model, x0, rec["q0"].t[::7])
        errors.append(np.max(np.abs(rec["q0"].values[::7] - exact[:, 0])) / 1e-3)
        steps.append(rec.meta["simulation"]["steps"])
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-7
    assert steps[0] < steps[1] < steps[2]
    assert steps[2] < 400  # 4000 output samples: most come from the dense output


def _smooth_belt():
    return gl.preset("minimal-1dof", friction="tanh-exp")


def _scipy_smooth_belt(model, duration):
    """Independent run: the 1-DOF belt with Wei's law written out, Radau at tight tolerance."""
    p = model.params
    m, k, c, F, V = p["m"], p["k"], p["c"], p["F"], p["V"]
    mu_k, xi, alpha, sigma = p["mu_k"], p["xi"], p["alpha"], p["sigma"]

    def f(t, z):
        vr = V - z[1]
        mu = mu_k * (1 + (1 / xi - 1) * np.exp(-alpha * abs(vr))) * np.tanh(sigma * vr)
        return [z[1], (mu * F - c * z[1] - k * z[0]) / m]

    t = np.linspace(0.0, duration, 401)
    sol = solve_ivp(f, (0.0, duration), [0.0, 0.0], method="Radau", rtol=1e-11, atol=1e-15,
                    t_eval=t)
    return t, sol.y[0]


def test_every_method_agrees_with_scipy_on_the_stiff_smooth_belt():
    model = _smooth_belt()
    t, x_ref = _scipy_smooth_belt(model, 2.0)
    scale = np.ptp(x_ref)
    runs = {}
    for method in ("dopri5", "rodas5p", "auto"):
        rec = gl.simulate(model, duration=2.0, fs=200.0, method=method)
        assert np.allclose(rec["pad_disp"].t, t)
        err = np.max(np.abs(rec["pad_disp"].values - x_ref)) / scale
        assert err < 1e-6, (method, err)
        runs[method] = rec.meta["simulation"]
    f = {m: r["features"] for m, r in runs.items()}
    for method in ("rodas5p", "auto"):
        assert f[method]["stick_slip_frequency_hz"] == pytest.approx(
            f["dopri5"]["stick_slip_frequency_hz"], rel=1e-6)
        assert f[method]["stick_fraction"] == pytest.approx(f["dopri5"]["stick_fraction"],
                                                            rel=1e-6)
    # the stick phases are stiff: the switch uses Rodas5P there and needs fewer steps
    assert runs["dopri5"]["rodas_steps"] == 0
    assert 0 < runs["auto"]["rodas_steps"] < runs["auto"]["steps"]
    assert runs["auto"]["steps"] < runs["dopri5"]["steps"] / 2


def test_auto_keeps_dormand_prince_where_nothing_is_stiff_and_for_switch_laws():
    wei = gl.simulate(gl.preset("wei-4dof"), duration=0.05, fs=1000.0)
    assert wei.meta["simulation"]["method"] == "auto"
    assert wei.meta["simulation"]["rodas_steps"] == 0
    coulomb = gl.simulate(gl.preset("minimal-1dof"), duration=1.0, fs=100.0)
    assert coulomb.meta["simulation"]["method"] == "dopri5"
    assert "Dormand-Prince" in coulomb["stick"].history[-1]


def test_method_errors_name_the_method():
    with pytest.raises(ParameterError, match="unknown method 'euler'"):
        gl.simulate(_smooth_belt(), duration=0.1, fs=100.0, method="euler")
    with pytest.raises(ParameterError, match="rodas5p needs smooth friction laws"):
        gl.simulate(gl.preset("minimal-1dof"), duration=0.1, fs=100.0, method="rodas5p")
    assert resolve_method(gl.preset("seemann-hetzler-2dof")) == "dopri5"
    assert resolve_method(_smooth_belt()) == "auto"


def test_ensembles_and_sections_take_the_method():
    model = _smooth_belt()
    out = {m: gl.simulate_ensemble(model, param="F", values=[8.0, 10.0], duration=2.0,
                                   transient=0.5, method=m)
           for m in ("dopri5", "auto")}
    np.testing.assert_allclose(out["auto"].features["stick_fraction"],
                               out["dopri5"].features["stick_fraction"], rtol=1e-6)
