"""Presets: matrices against the papers' equations, parameter errors, rebuilds."""

from __future__ import annotations

import numpy as np
import pytest

import groanlab as gl
from groanlab.errors import ParameterError
from groanlab.models.presets import PRESETS, describe


def test_caliper_disc_2dof_is_the_student_model():
    m = gl.preset("caliper-disc-2dof")
    assert m.params["m1"] == 5 and m.params["k1"] == 10000 and m.params["k2"] == 2000
    assert m.params["v_belt"] == 0.001 and m.params["F"] == 10
    assert np.array_equal(m.M, np.diag([5.0, 5.0]))
    assert np.array_equal(m.K, np.diag([10000.0, 2000.0]))
    (c,) = m.contacts
    # rel_vel = v_belt + x1' - x2' (pad - disc); -R on the caliper, +R on the disc
    assert c.w.tolist() == [1.0, -1.0] and c.B.tolist() == [-1.0, 1.0] and c.v_drive == 0.001


def test_wheel_and_3dof_chains():
    w = gl.preset("wheel-2dof", k1=3.0, k2=7.0, c1=0.5, c2=0.25)
    assert np.array_equal(w.K, [[10.0, -7.0], [-7.0, 7.0]])
    assert np.array_equal(w.C, [[0.75, -0.25], [-0.25, 0.25]])
    assert w.contacts[0].w.tolist() == [0.0, -1.0] and w.contacts[0].B.tolist() == [0.0, 1.0]
    t = gl.preset("caliper-wheel-3dof", k1=1.0, k2=2.0, k3=4.0)
    assert np.array_equal(t.K, [[1.0, 0, 0], [0, 2.0, -2.0], [0, -2.0, 6.0]])


def test_wei_4dof_matches_eq_3_and_has_a_zero_eigenvalue():
    m = gl.preset("wei-4dof")
    p = m.params
    K = np.array([[p["k1"], -p["k1"], 0, 0], [-p["k1"], p["k1"] + p["k2"], -p["k2"], 0],
                  [0, -p["k2"], p["k2"], 0], [0, 0, 0, p["k3"]]])
    C = np.array([[p["d1"] + p["c1"], -p["c1"], 0, 0], [-p["c1"], p["c1"] + p["c2"], -p["c2"], 0],
                  [0, -p["c2"], p["c2"], 0], [0, 0, 0, p["c3"]]])
    assert np.array_equal(m.K, K) and np.array_equal(m.C, C)
    (c,) = m.contacts
    r_b = p["r_b"]
    assert c.B.tolist() == [0.0, -r_b, r_b, r_b]  # T_r = -T_b on J2, T_t = T_b on J3, T_b on J4
    assert c.v_drive == pytest.approx(0.05 / 0.35)  # omega = V / R
    eig = np.linalg.eigvals(np.linalg.solve(m.M, m.K))
    assert np.min(np.abs(eig)) < 1e-9 * np.max(np.abs(eig))
    assert m.conditions()["sliding_speed"] == pytest.approx(r_b * 0.05 / 0.35)


def test_seemann_hetzler_linearisation_is_eq_13():
    """Characteristic polynomial of the sliding system about steady sliding = eq. 13."""
    m = gl.preset("seemann-hetzler-2dof", friction="stribeck")
    p = m.params
    (c,) = m.contacts
    rho = float(gl.models.dmu_dv("stribeck", c.v_drive, **c.coefficients))
    N, b, J, mm = p["N"], p["b"], p["J"], p["m"]
    A = np.zeros((4, 4))
    A[:2, 2:] = np.eye(2)
    Mi = np.linalg.inv(m.M)
    A[2:, :2] = -Mi @ m.K
    A[2:, 2:] = -Mi @ m.C + np.outer(Mi @ c.B, c.w) * N * rho
    w1, w2 = np.sqrt(p["c1"] / J), np.sqrt(p["c2"] / mm)
    D1w1, D2w2 = p["d1"] / J / 2, p["d2"] / mm / 2
    coeffs = [1.0,
              (J * rho * N + 2 * rho * N * b**2 * mm + 2 * D1w1 * J * mm + 2 * J * D2w2 * mm)
              / (J * mm),
              (4 * rho * N * b**2 * D2w2 * mm + w1**2 * J * mm + 4 * D1w1 * J * D2w2 * mm
               + 2 * D1w1 * J * rho * N + w2**2 * mm * J) / (J * mm),
              (w1**2 * J * rho * N + 2 * w2**2 * mm * rho * N * b**2 + 2 * w1**2 * J * D2w2 * mm
               + 2 * w2**2 * mm * D1w1 * J) / (J * mm),
              w1**2 * w2**2]
    assert np.allclose(np.poly(A), coeffs, rtol=1e-10)


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_builds_and_describes_itself(name):
    m = gl.preset(name)
    assert m.name == name and set(m.operating) == {"normal_force", "sliding_speed"}
    assert {"rel_vel", "friction_force"} <= set(m.sensors)
    d = describe(name)
    assert d["params"] and d["friction"] == m.friction
    assert PRESETS[name].doc.count("Parameters") >= 1
    for law in gl.LAWS:
        assert gl.preset(name, friction=law).friction == law


def test_bad_parameters_name_the_parameter():
    with pytest.raises(ParameterError, match="m1 = -1"):
        gl.preset("caliper-disc-2dof", m1=-1.0)
    with pytest.raises(ParameterError, match="mu_k"):
        gl.preset("minimal-1dof", mu_s=0.3, mu_k=0.5)
    with pytest.raises(ParameterError, match="unknown parameter 'k9'"):
        gl.preset("caliper-disc-2dof", k9=1.0)
    with pytest.raises(ParameterError, match="unknown parameter 'mu_s'"):
        gl.preset("wei-4dof", mu_s=0.6)  # tanh-exp has mu_k, xi, alpha, sigma
    with pytest.raises(ParameterError, match="unknown preset"):
        gl.preset("nope")
    with pytest.raises(ParameterError, match="F_N"):
        gl.preset("wei-4dof", F_N=float("nan"))


def test_unknown_keyword_raises():
    with pytest.raises(TypeError):
        gl.preset("minimal-1dof", "coulomb")  # friction is keyword-only
    with pytest.raises(ParameterError):
        gl.preset("minimal-1dof").with_params(kk=1.0)


def test_with_params_and_conditions():
    m = gl.preset("wei-4dof")
    m2 = m.with_params(F_N=1320.0)
    assert m2.params["F_N"] == 1320.0 and m2.params["J1"] == m.params["J1"]
    assert m.params["F_N"] == 1000.0  # the original is unchanged
    m3 = m.with_conditions(normal_force=800.0, sliding_speed=0.01)
    assert m3.conditions()["normal_force"] == 800.0
    assert m3.conditions()["sliding_speed"] == pytest.approx(0.01)
    assert m3.params["V"] == pytest.approx(0.01 * 0.35 / 0.13)
    s = gl.preset("minimal-1dof").with_params(friction="stribeck", c_mu=500.0)
    assert s.friction == "stribeck" and s.params["c_mu"] == 500.0
