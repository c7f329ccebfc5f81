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


@pytest.mark.slow
def test_lorenz_long_run_within_0_01_of_the_reference():
    s = lyapunov_spectrum(lorenz_rhs, lorenz_jac, [1.0, 1.0, 1.0], params=LORENZ,
                          duration=10_000.0, transient=50.0, dt=0.01)
    np.testing.assert_allclose(s.exponents, LORENZ_REFERENCE, atol=0.01)


def test_linear_system_gives_the_real_parts_of_its_eigenvalues():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4)) - 1.5 * np.eye(4)
    s = lyapunov_spectrum(linear_rhs, linear_jac, rng.normal(size=4), params=A.ravel(),
                          duration=60.0, dt=0.002, renorm_every=5)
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
    ({"transient": -1.0}, "transient"), ({"renorm_every": 0}, "renorm_every"),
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
