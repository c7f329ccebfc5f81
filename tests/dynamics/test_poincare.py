"""Section points and period classification: logistic map windows, crossings, maxima."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.dynamics.poincare import (
    classify_period,
    distinct_points,
    hyperplane_crossings,
    local_maxima,
)
from groanlab.errors import ParameterError


def logistic(r, n=600, skip=2000, x=0.3):
    for _ in range(skip):
        x = r * x * (1 - x)
    out = np.empty(n)
    for i in range(n):
        x = r * x * (1 - x)
        out[i] = x
    return out


@pytest.mark.parametrize("r, period", [
    (2.8, 1), (3.2, 2), (3.5, 4), (3.55, 8), (3.5666, 16), (3.83, 3), (3.74, 5),
    (3.6, None), (3.9, None), (4.0, None),
])
def test_logistic_map_periods_including_the_period_three_window(r, period):
    verdict = classify_period(logistic(r))
    assert verdict.period == period
    assert verdict.aperiodic == (period is None)


def test_period_of_multidimensional_points_and_noise_below_the_tolerance():
    rng = np.random.default_rng(0)
    cycle = np.array([[1.0, 5.0], [2.0, 4.0], [1.5, 3.0]])
    points = np.tile(cycle, (20, 1)) + 1e-7 * rng.normal(size=(60, 2))
    verdict = classify_period(points)
    assert verdict.period == 3
    assert len(distinct_points(points, verdict.tolerance)) == 3


def test_too_few_points_cannot_show_a_period():
    verdict = classify_period(np.tile([1.0, 2.0, 3.0, 4.0], 2))  # period 4 seen twice
    assert verdict.period is None and verdict.max_period_checked == 2


def test_hyperplane_crossings_of_a_circle_linear_and_hermite():
    t = np.linspace(0, 4 * np.pi, 400)
    X = np.column_stack([np.cos(t), np.sin(t)])
    D = np.column_stack([-np.sin(t), np.cos(t)])
    for dXdt, tol in ((None, 1e-3), (D, 1e-8)):
        times, points = hyperplane_crossings(t, X, normal=[0.0, 1.0], offset=0.0,
                                             direction=1, dXdt=dXdt)
        np.testing.assert_allclose(times, [2 * np.pi], atol=tol)  # t = 0 is not a crossing
        np.testing.assert_allclose(points, [[1.0, 0.0]], atol=tol)
    times, _ = hyperplane_crossings(t, X, normal=[0.0, 1.0], direction=0)
    np.testing.assert_allclose(times, [np.pi, 2 * np.pi, 3 * np.pi], atol=1e-3)
    with pytest.raises(ParameterError):
        hyperplane_crossings(t, X, normal=[1.0, 0.0, 0.0])


def test_local_maxima_above_a_level_are_refined():
    t = np.linspace(0, 1, 1001)
    x = np.sin(2 * np.pi * 5 * t) * (1 + (t > 0.5))
    times, values = local_maxima(t, x, level=1.5)
    np.testing.assert_allclose(times, [0.65, 0.85], atol=1e-6)
    np.testing.assert_allclose(values, [2.0, 2.0], atol=1e-5)
