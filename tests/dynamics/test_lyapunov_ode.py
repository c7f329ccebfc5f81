"""Lyapunov spectra of user ODEs: Lorenz, linear systems, the trace check, options."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.dynamics.lyapunov import lyapunov_spectrum
from groanlab.errors import ParameterError

LORENZ = [10.0, 28.0, 8.0 / 3.0]
LORENZ_REFERENCE = [0.906, 0.0, -14.572]  # Sprott; sum = -(sigma + 1 + beta) = -13.667


def lorenz_rhs(t, x, p):
    return np.array([p[0] * (x[1] - x[0]), x[0] * (p[1] - x[2]) - x[1],
                     x[0] * x[1] - p[2] * x[2]])


def lorenz_jac(t, x, p):
    return np.array([[-p[0], p[0], 0.0], [p[1] - x[2], -1.0, -x[0]], [x[1], x[0], -p[2]]])


def linear_rhs(t, x, p):
    A = p.reshape(4, 4)
    return A @ x


def linear_jac(t, x, p):
    return p.reshape(4, 4).copy()


def test_lorenz_short_run_is_close_and_its_sum_equals_the_trace():
    s = lyapunov_spectrum(lorenz_rhs, lorenz_jac, [1.0, 1.0, 1.0], params=LORENZ,
                          duration=300.0, transient=20.0, dt=0.01)
    assert s.backend == "numba"
    np.testing.assert_allclose(s.exponents, LORENZ_REFERENCE, atol=0.05)
    assert s.jacobian_trace_mean == pytest.approx(-(10 + 1 + 8 / 3), rel=1e-9)
    assert s.sum == pytest.approx(s.jacobian_trace_mean, rel=1e-4)
    assert list(s.exponents) == sorted(s.exponents, reverse=True)
    assert s.history.shape[1] == 4 and s.history[-1, 0] == pytest.approx(300.0)
    assert s.stopped_by == "duration" and s.uncertainties.shape == (3,)


@pytest.mark.slow
def test_lorenz_with_defaults_converges_to_the_reference():
    s = lyapunov_spectrum(lorenz_rhs, lorenz_jac, [1.0, 1.0, 1.0], params=LORENZ,
                          transient=20.0)
    assert s.stopped_by == "converged"
    assert s.exponents[0] == pytest.approx(0.906, rel=0.02)
    assert abs(s.exponents[1]) <= 0.01
    assert s.exponents[2] == pytest.approx(-14.572, rel=0.02)
    assert np.all(s.uncertainties <= 0.05 * s.exponents[0])


def rossler_rhs(t, x, p):
    return np.array([-x[1] - x[2], x[0] + p[0] * x[1], p[1] + x[2] * (x[0] - p[2])])


def rossler_jac(t, x, p):
    return np.array([[0.0, -1.0, -1.0], [1.0, p[0], 0.0], [x[2], 0.0, x[0] - p[2]]])


@pytest.mark.slow
def test_rossler_with_defaults_converges_to_the_reference():
    # reference (Sprott): 0.0714, 0, -5.3943
    s = lyapunov_spectrum(rossler_rhs, rossler_jac, [1.0, 1.0, 0.0], params=[0.2, 0.2, 5.7],
                          transient=100.0)
    assert s.stopped_by == "converged"
    assert s.exponents[0] == pytest.approx(0.0714, rel=0.05)
    assert abs(s.exponents[1]) <= 0.005
    assert s.exponents[2] == pytest.approx(-5.3943, rel=0.02)


def test_the_fitted_slope_beats_the_ratio_on_a_rotating_non_normal_pair():
    # x'' + 0.5 x' + 1e4 x = 0: both exponents are exactly -0.25 1/s; log stretches
    # oscillate by ~log(100) about the line, which a ratio S(T)/T would carry as 4.6/T
    # (the fit uses the record's last 20 s)
    A = np.array([[0.0, 1.0], [-1e4, -0.5]])
    s = lyapunov_spectrum(lambda t, x, p: A @ x, lambda t, x, p: A.copy(), [1e-3, 0.0],
                          duration=40.0, jit=False)
    np.testing.assert_allclose(s.exponents, [-0.25, -0.25], rtol=0.01)


def test_a_direction_shrinking_by_exp_minus_2000_between_grid_points_keeps_its_exponent():
    # x' = A x with eigenvalues 0 and -2000 (triangular A): with the QR grid at 0.25 s the
    # second direction would fall below the integration's relative accuracy inside the
    # first one's span; the decompositions made as the volume contracts keep it
    A = np.array([[0.0, 1.0], [0.0, -2000.0]])
    s = lyapunov_spectrum(lambda t, x, p: A @ x, lambda t, x, p: A.copy(), [1.0, 1.0],
                          duration=8.0, dt=0.25, jit=False)
    np.testing.assert_allclose(s.exponents, [0.0, -2000.0], atol=1e-6 * 2000)
    assert s.sum == pytest.approx(-2000.0, rel=1e-6)


def test_linear_system_gives_the_real_parts_of_its_eigenvalues():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4)) - 1.5 * np.eye(4)
    s = lyapunov_spectrum(linear_rhs, linear_jac, rng.normal(size=4), params=A.ravel(),
                          duration=60.0, dt=0.01)
    expected = np.sort(np.linalg.eigvals(A).real)[::-1]
    np.testing.assert_allclose(s.exponents, expected, atol=0.05)
    assert s.sum == pytest.approx(np.trace(A), rel=1e-6)
    assert s.jacobian_trace_mean == pytest.approx(np.trace(A), rel=1e-12)


def test_maximal_exponent_alone_and_python_fallback_agree():
    kwargs = dict(params=LORENZ, duration=40.0, transient=5.0, dt=0.01)
    fast = lyapunov_spectrum(lorenz_rhs, lorenz_jac, [1.0, 1.0, 1.0], n_exponents=1, **kwargs)
    slow = lyapunov_spectrum(lorenz_rhs, lorenz_jac, [1.0, 1.0, 1.0], n_exponents=1,
                             jit=False, **kwargs)
    assert fast.exponents.shape == (1,) and slow.backend == "python"
    assert fast.maximal == pytest.approx(slow.maximal, rel=1e-9)
    assert not fast.to_dict()["full_spectrum"]


def test_a_python_only_rhs_falls_back_to_python():
    log = []

    def rhs(t, x, p):
        log.append(t)  # closures over lists are not numba-compilable
        return -x

    s = lyapunov_spectrum(rhs, lambda t, x, p: -np.eye(2), [1.0, 2.0], duration=1.0, dt=0.01)
    assert s.backend == "python" and log
    np.testing.assert_allclose(s.exponents, [-1.0, -1.0], atol=1e-9)


@pytest.mark.parametrize("kwargs, match", [
    ({"n_exponents": 4}, "n_exponents"), ({"dt": 0.0}, "dt"), ({"duration": -1.0}, "duration"),
    ({"transient": -1.0}, "transient"),
])
def test_bad_options_raise(kwargs, match):
    options = dict(params=LORENZ, duration=1.0, dt=0.01) | kwargs
    with pytest.raises(ParameterError, match=match):
        lyapunov_spectrum(lorenz_rhs, lorenz_jac, [1.0, 1.0, 1.0], **options)


def test_wrong_jacobian_shape_and_divergence_raise():
    with pytest.raises(ParameterError, match="jac"):
        lyapunov_spectrum(lorenz_rhs, lambda t, x, p: np.eye(2), [1.0, 1.0, 1.0],
                          params=LORENZ, duration=1.0, dt=0.01)
    with pytest.raises(ParameterError, match="diverged"), np.errstate(over="ignore"):
        lyapunov_spectrum(lambda t, x, p: x * x, lambda t, x, p: np.diag(2 * x), [10.0],
                          duration=1.0, transient=5.0, dt=0.1, jit=False)
