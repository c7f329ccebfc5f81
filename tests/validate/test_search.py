"""The fit's search on closed-form cost surfaces (no simulation)."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.validate import search
from groanlab.validate.search import Box, Evaluations, multi_start, not_unique
from groanlab.validate.valley import guide_gradient, valley_search

#: The optimum of the valley below, in the unit box.
OPTIMUM = np.array([0.62, 0.41])


def valley_residuals(u: np.ndarray) -> np.ndarray:
    """A narrow diagonal valley like a stick-slip frequency's: the guide (index 0)
    rises 40 per unit across it, two slow metrics fall along it to ``OPTIMUM``, and a
    third jumps by 1.5 in steps (a spectral peak changing harmonic) away from it."""
    du = np.asarray(u, dtype=float) - OPTIMUM
    across, along = du[0] - du[1], du[0] + du[1]
    jump = 1.5 * np.floor(abs(across) * 25.0)
    return np.array([40.0 * across, 3.0 * along, 2.0 * along + 0.5 * across, jump])


def test_the_valley_search_follows_a_narrow_valley_to_its_optimum():
    evals: dict[tuple[float, ...], np.ndarray] = {}

    def residual_at(u: np.ndarray) -> np.ndarray:
        return evals.setdefault(tuple(np.round(u, 12)), valley_residuals(u))

    end = valley_search(residual_at, np.array([0.9, 0.8]), 0,
                        budget=lambda: len(evals) < 200)
    assert end == pytest.approx(OPTIMUM, abs=0.01)
    assert len(evals) < 200


def test_the_multi_start_ends_in_the_valley_with_and_without_a_guide():
    # parameters a decade apart (searched by ratios); the optimum in parameter units
    box = Box(np.array([1.0, 0.1]), np.array([10.0, 1.0]))
    best = box.from_unit(OPTIMUM)
    for guide in (0, None):
        evals = Evaluations(lambda theta: valley_residuals(box.to_unit(theta)))
        theta, cost, ends = multi_start(evals, box.lower, box.upper,
                                        box.from_unit(np.array([0.95, 0.1])), 16,
                                        scheduler=None, workers=1, progress=None,
                                        guide=guide)
        assert theta == pytest.approx(best, rel=0.05), guide
        assert cost < 0.2
        assert len(ends) >= 1


def test_the_box_maps_positive_bounds_by_ratios():
    box = Box(np.array([1.0, -1.0]), np.array([100.0, 1.0]))
    assert box.to_unit(np.array([10.0, 0.0])) == pytest.approx([0.5, 0.5])
    assert box.from_unit(np.array([0.25, 1.0])) == pytest.approx([10 ** 0.5, 1.0])
    assert box.unit_scale(np.array([10.0, 0.0])) == pytest.approx(
        [1.0 / (10.0 * np.log(100.0)), 0.5])


def test_with_one_parameter_the_search_finds_the_cost_minimum_beside_the_valley():
    # the guide is matched at 0.5, the other metric pulls the cost's minimum to 0.55
    def residuals(u: np.ndarray) -> np.ndarray:
        return np.array([4.0 * (u[0] - 0.5), 8.0 * (u[0] - 0.56)])

    evals: dict[tuple[float, ...], np.ndarray] = {}

    def residual_at(u: np.ndarray) -> np.ndarray:
        return evals.setdefault(tuple(np.round(u, 12)), residuals(u))

    end = valley_search(residual_at, np.array([0.9]), 0, budget=lambda: len(evals) < 100)
    # minimum of 16 (u - 0.5)^2 + 64 (u - 0.56)^2: u = (8 + 35.84) / 80
    assert end[0] == pytest.approx(43.84 / 80.0, abs=0.004)


def branched_residuals(u: np.ndarray, *, branch: float = -0.1,
                       stick: float = 2.0) -> np.ndarray:
    """:func:`valley_residuals` with a second branch of the guide's zero set: over a band
    beside the valley the guide jumps to +20 (a detector counting each cycle twice), and
    beyond it matches again at ``across = branch``, where a stick metric stays
    ``stick`` off."""
    du = np.asarray(u, dtype=float) - OPTIMUM
    across, along = du[0] - du[1], du[0] + du[1]
    band_end = branch + 0.03
    if across > -0.05:
        guide = 40.0 * across
    elif across > band_end:
        guide = 20.0
    else:
        guide = 40.0 * (across - branch)
    off = stick if across < band_end + 0.01 else 0.0
    return np.array([guide, 3.0 * along, 2.0 * along + 0.5 * across, off])


def test_the_refinement_about_a_false_branch_finds_the_true_valley():
    box = Box(np.array([1.0, 0.1]), np.array([10.0, 1.0]))
    false_start = OPTIMUM + np.array([-0.05, 0.05]) + 0.1  # across = -0.1, along 0.2
    u_start = np.clip(false_start, 0.0, 1.0)
    evals = Evaluations(lambda theta: branched_residuals(box.to_unit(theta)))
    theta, cost, ends = multi_start(evals, box.lower, box.upper, box.from_unit(u_start),
                                    0, scheduler=None, workers=1, progress=None, guide=0)
    assert ends[0]["cost"] > 3.9  # the false branch's own search stays on it
    assert box.to_unit(theta) == pytest.approx(OPTIMUM, abs=0.01)
    assert cost < 0.05


def test_an_end_that_does_not_reproduce_widens_the_search_to_the_true_valley():
    box = Box(np.array([1.0, 0.1]), np.array([10.0, 1.0]))
    # on a false branch 0.25 across the valley (beyond the refinement's reach), along 0
    u_start = OPTIMUM + np.array([-0.125, 0.125])
    found = {}
    for reproduced in (None, lambda r: bool(np.all(np.abs(r) <= 1.0))):
        evals = Evaluations(lambda theta: branched_residuals(box.to_unit(theta),
                                                             branch=-0.25, stick=3.0))
        found[reproduced is None] = multi_start(
            evals, box.lower, box.upper, box.from_unit(u_start), 0, scheduler=None,
            workers=1, progress=None, guide=0, reproduced=reproduced)
    theta, cost, _ = found[True]  # without the test, the search stays on the false branch
    assert cost > 8.9
    theta, cost, _ = found[False]
    assert box.to_unit(theta) == pytest.approx(OPTIMUM, abs=0.01)
    assert cost < 0.05


def test_the_guide_gradient_takes_the_side_that_does_not_jump():
    # beside a band edge the forward difference would be the jump (+20), not the slope
    def residual_at(u: np.ndarray) -> np.ndarray:
        return np.array([40.0 * u[0] + (20.0 if u[0] > 0.505 else 0.0), 0.0])

    assert guide_gradient(residual_at, np.array([0.5]), 0) == pytest.approx([40.0])


def test_two_valleys_the_metrics_cannot_tell_apart_leave_the_optimum_not_unique():
    # the cost is the same at u0 = 0.3 and u0 = 0.7 (a guide matched at both, a second
    # parameter pinned at 0.5): the first parameter is ambiguous, the second is not
    def residuals(theta: np.ndarray) -> np.ndarray:
        u = box.to_unit(theta)
        return np.array([20.0 * (u[0] - 0.3) * (u[0] - 0.7), 4.0 * (u[1] - 0.5)])

    box = Box(np.array([1.0, 1.0]), np.array([10.0, 10.0]))
    evals = Evaluations(residuals)
    theta, cost, ends = multi_start(evals, box.lower, box.upper,
                                    box.from_unit(np.array([0.5, 0.9])), 16,
                                    scheduler=None, workers=1, progress=None, guide=0)
    assert cost < 0.01
    low = [box.to_unit(np.array(e["end"]))[0] for e in ends if e["cost"] < 0.01]
    assert min(low) == pytest.approx(0.3, abs=0.01)
    assert max(low) == pytest.approx(0.7, abs=0.01)
    assert not_unique(ends, theta, cost, box.upper - box.lower) == [0]


def test_a_search_started_again_from_a_lower_point_ends_at_the_optimum():
    # a profile's point below the optimum found (here: a point on the true valley while
    # the search sat on the false branch) is the start of one more polish
    box = Box(np.array([1.0, 0.1]), np.array([10.0, 1.0]))
    evals = Evaluations(lambda theta: branched_residuals(box.to_unit(theta)))
    ends: list[dict] = [{"start": [], "end": [], "cost": 4.0}]
    for u in (OPTIMUM + np.array([-0.05, 0.05]), OPTIMUM + np.array([0.05, 0.05])):
        evals(box.from_unit(u))
    lowest, cost = search.lowest_point(evals)
    assert box.to_unit(lowest) == pytest.approx(OPTIMUM + 0.05)  # on the true valley
    search.polish(evals, box, [lowest], ends, guide=0, reproduced=None, scheduler=None,
           workers=1, progress=None)
    best = min(ends, key=lambda e: e["cost"])
    assert box.to_unit(np.array(best["end"])) == pytest.approx(OPTIMUM, abs=0.01)
    assert best["cost"] < 0.05 < cost
