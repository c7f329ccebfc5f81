"""Fitted growth rates: a line plus a bounded oscillation, and a random walk about a line."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.dynamics.growth import bump_weights, fit_growth, slopes, tie_degenerate


def test_a_periodic_ripple_about_a_line_leaves_the_slope_to_round_off():
    # S = -0.25 t + 4.6 sin(200 t + 0.3): the ripple of a lightly damped pair's log
    # stretch; incommensurate record length (not a whole number of periods)
    t = np.linspace(0.0, 3.0137, 4000)
    S = (-0.25 * t + 4.6 * np.sin(200 * t + 0.3))[:, None]
    unweighted = np.polyfit(t, S[:, 0], 1)[0]
    rate, error = fit_growth(t, S)
    assert abs(unweighted + 0.25) > 1e-3  # the plain fit still carries the ripple
    assert rate[0] == pytest.approx(-0.25, abs=1e-8)
    assert error[0] < 1e-4  # batches of six periods each


def test_a_random_walk_about_a_line_gives_an_honest_standard_error():
    # S = 0.9 t + sqrt(2 D) W(t): slope error ~ sqrt(2 D / T); over 200 records the
    # batch-means error must match the scatter of the rates within 30 %
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 200.0, 2001)
    steps = rng.normal(scale=np.sqrt(2 * 0.5 * (t[1] - t[0])), size=(200, t.size - 1))
    S = 0.9 * t + np.concatenate([np.zeros((200, 1)), np.cumsum(steps, axis=1)], axis=1)
    rates, errors = zip(*(fit_growth(t, s[:, None]) for s in S))
    rates, errors = np.concatenate(rates), np.concatenate(errors)
    assert np.mean(rates) == pytest.approx(0.9, abs=3 * np.std(rates) / np.sqrt(200))
    assert np.mean(errors) == pytest.approx(np.std(rates), rel=0.3)


def test_bump_weights_and_degenerate_records():
    w = bump_weights(np.linspace(0.0, 1.0, 5))
    assert w[0] == w[-1] == 0.0 and w[2] == pytest.approx(np.exp(-4.0))
    assert np.isnan(slopes(np.array([0.0, 1.0]), np.zeros((2, 1))))[0]
    collapsed = np.column_stack([np.linspace(0, 1, 100), np.full(100, -np.inf)])
    rate, error = fit_growth(np.linspace(0, 1, 100), collapsed)
    assert rate[1] == -np.inf and error[1] == 0.0
    assert np.all(np.isinf(fit_growth(np.linspace(0, 1, 10), np.ones((10, 1)))[1]))


def test_an_equal_pair_whose_split_wanders_is_tied_to_the_mean_of_its_sum():
    # a complex Floquet pair: S1 + S2 = -10 t exactly, the split u(t) between the two
    # Gram-Schmidt vectors oscillates slowly (a 30 s component: two batches per period)
    t = np.linspace(0.0, 200.0, 8001)
    u = 2.0 * np.sin(1.3 * t) + 1.5 * np.sin(0.21 * t + 1.0)
    S = np.column_stack([-5 * t + u, -5 * t - u, -9 * t + 0.1 * np.sin(3 * t)])
    rates, errors = fit_growth(t, S)
    assert errors[0] > 0.01 and abs(rates[0] - rates[1]) < 0.05  # the split's scatter
    tied, tied_errors = tie_degenerate(t, S, rates, errors, tie=0.05)
    np.testing.assert_allclose(tied, [-5.0, -5.0, -9.0], atol=1e-9)
    assert tied_errors[0] == tied_errors[1] < 1e-9
    assert tied_errors[2] == errors[2]  # a distinct exponent is left alone
    apart, _ = tie_degenerate(t, S, rates, errors, tie=1e-6)
    np.testing.assert_array_equal(apart, rates)
