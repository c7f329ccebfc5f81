"""DOP853 (8th order) against a closed form, against scipy's DOP853, and in method="auto"."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy_reference import eigen_solution, linear_2dof

import groanlab as gl
from groanlab.cli.simulate import METHOD_NAMES
from groanlab.engine.dop853 import _T, HIGH_ORDER_RTOL
from groanlab.engine.simulate import METHODS
from groanlab.errors import ParameterError


def test_power_basis_of_the_dense_output_reproduces_scipy_s_nested_form():
    rng = np.random.default_rng(1)
    F = rng.normal(size=7)
    for theta in (0.0, 0.3, 0.77, 1.0):
        nested = 0.0
        for i, f in enumerate(reversed(F)):  # scipy's Dop853DenseOutput
            nested = (nested + f) * (theta if i % 2 == 0 else 1 - theta)
        ours = theta * sum(theta ** j * (_T[j] @ F) for j in range(7))
        assert ours == pytest.approx(nested, abs=1e-14)


def test_linear_free_response_matches_the_eigen_solution_on_the_dense_output():
    model = linear_2dof()
    x0 = np.array([1e-3, -2e-3, 0.05, 0.01])
    tr = gl.trajectory(model, duration=0.5, fs=20000.0, x0=x0, rtol=1e-12, atol=1e-16,
                       method="dop853")
    exact = eigen_solution(model, x0, tr.t[::37])  # most samples lie inside steps
    err = np.max(np.abs(tr.y[::37] - exact), axis=0) / np.max(np.abs(exact), axis=0)
    assert np.all(err < 1e-10), err
    assert tr.stats["rhs_evaluations"] > 12 * tr.stats["steps"]  # 12 per step + dense
    dp5 = gl.trajectory(model, duration=0.5, fs=20000.0, x0=x0, rtol=1e-12, atol=1e-16,
                        method="dopri5")
    assert tr.stats["steps"] < dp5.stats["steps"] / 4  # the point of the 8th order


def test_takes_the_evaluations_and_reaches_the_states_of_scipy_s_dop853():
    model = gl.preset("minimal-1dof", friction="tanh-exp")
    p = model.params

    def f(t, z):
        vr = p["V"] - z[1]
        mu = p["mu_k"] * (1 + (1 / p["xi"] - 1) * np.exp(-p["alpha"] * abs(vr))) * \
            np.tanh(p["sigma"] * vr)
        return [z[1], (mu * p["F"] - p["c"] * z[1] - p["k"] * z[0]) / p["m"]]

    t = np.arange(0, 2001) / 2000.0
    ref = solve_ivp(f, (0.0, 1.0), [0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-16,
                    t_eval=t)
    scipy_run = solve_ivp(f, (0.0, 1.0), [0.0, 0.0], method="DOP853", rtol=1e-9,
                          atol=1e-13)
    tr = gl.trajectory(model, duration=1.0, fs=2000.0, rtol=1e-9, atol=1e-13,
                       method="dop853")
    accepted = tr.stats["steps"] - tr.stats["rejected_steps"]
    assert accepted == pytest.approx(scipy_run.t.size - 1, rel=0.03)
    scale = np.ptp(ref.y[0])
    assert np.max(np.abs(tr.y[:, 0] - ref.y[0])) / scale < 1e-7


def test_auto_uses_dop853_only_at_tight_tolerances_and_agrees_with_dopri5():
    model = gl.preset("wei-4dof")
    run = {}
    for key, rtol, method in (("loose", 10 * HIGH_ORDER_RTOL, "auto"),
                              ("tight", HIGH_ORDER_RTOL / 100, "auto"),
                              ("dp5", HIGH_ORDER_RTOL / 100, "dopri5")):
        run[key] = gl.trajectory(model, duration=0.02, fs=20000.0, rtol=rtol,
                                 atol=rtol * 1e-4, method=method)
    per_step = {k: r.stats["rhs_evaluations"] / r.stats["steps"] for k, r in run.items()}
    assert per_step["loose"] < 7 and per_step["dp5"] < 7 and per_step["tight"] > 12
    # the stiffness switch scales with DOP853's larger stability region: no needless Rodas5P
    assert run["tight"].stats["rodas_steps"] == 0
    tight, dp5 = run["tight"].v, run["dp5"].v
    assert np.all(np.max(np.abs(tight - dp5), axis=0) / np.ptp(dp5, axis=0) < 1e-7)


def test_stability_boundaries_of_the_explicit_methods_are_their_tableaux_s():
    from scipy.integrate._ivp import dop853_coefficients as c

    from groanlab.engine import dop853, dopri

    def boundary(A, b):
        """First x < 0 with |R(x)| > 1, R(z) = 1 + z b.(I - z A)^-1 1 (bisection)."""
        def grows(x):
            return abs(1 + x * b @ np.linalg.solve(np.eye(b.size) - x * A, np.ones(b.size))) > 1
        lo, hi = -0.1, -10.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if grows(mid) else (mid, hi)
        return -lo

    assert boundary(c.A[:12, :12], c.B) == pytest.approx(dop853.STABILITY_BOUNDARY, abs=1e-3)
    assert boundary(np.asarray(dopri._A[:6, :6]), np.asarray(dopri._A[6, :6])) == \
        pytest.approx(dopri.STABILITY_BOUNDARY, abs=1e-3)


def test_sections_on_the_seventh_order_dense_output_match_dopri5():
    model = gl.preset("minimal-1dof", friction="tanh-exp")
    runs = {m: gl.section_run(model, duration=3.0, transient=1.0, rtol=1e-11, atol=1e-15,
                              method=m) for m in ("dopri5", "dop853")}
    a, b = runs["dopri5"], runs["dop853"]
    assert a.times.size == b.times.size > 3
    np.testing.assert_allclose(b.times, a.times, rtol=0, atol=1e-9)


def test_dop853_is_refused_for_switch_laws_by_name_and_listed_everywhere():
    with pytest.raises(ParameterError, match="dop853 needs smooth friction laws"):
        gl.trajectory(gl.preset("minimal-1dof"), duration=0.1, fs=100.0, method="dop853")
    assert METHOD_NAMES == tuple(METHODS)
