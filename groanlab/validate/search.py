"""The search of a fit: a global sample of the box, then local polishes (a multi-start).

:func:`multi_start` evaluates the start and a scrambled Sobol sample of the parameter
box (in parallel), then runs a bounded Nelder-Mead polish from each of the
:data:`N_STARTS` best distinct points (a polish that reaches an earlier one's end stops
there); :func:`not_unique` tells whether another polish
ended about as low as the best, elsewhere. Costs are cached per point
(:class:`Evaluations`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from groanlab._util.parallel import parallel_map

#: Local polishes of the multi-start (from the best distinct global points).
N_STARTS = 3
#: Nelder-Mead: initial simplex size and end tolerance, shares of each parameter's range.
SIMPLEX_STEP, SIMPLEX_XTOL = 0.08, 2e-3
#: Evaluations per parameter of one local polish, at most.
LOCAL_EVALS_PER_PARAM = 30
#: Two local ends farther apart than this share of a range, with costs within
#: :data:`SAME_COST` (absolute) of each other, make the optimum not unique.
DISTINCT_SHARE, SAME_COST = 0.05, 1.0
#: A polish whose best point comes this close (share of a range) to an earlier end, no
#: lower, has joined that end's valley and stops.
JOINED_SHARE = DISTINCT_SHARE / 2


def _cost(r: np.ndarray) -> float:
    return float(np.sum(r * r))


def _key(theta: np.ndarray) -> tuple[float, ...]:
    return tuple(np.round(np.asarray(theta, dtype=float), 12))


class Evaluations:
    """The residuals and cost ``sum r²`` at each evaluated point, computed once per point
    (a cache).

    ``residuals(theta) -> r`` must be picklable (the global stage runs it in workers).
    """

    def __init__(self, residuals: Callable[[np.ndarray], np.ndarray]) -> None:
        self.residuals = residuals
        self.cost: dict[tuple[float, ...], float] = {}
        self.vectors: dict[tuple[float, ...], np.ndarray] = {}

    def add(self, points: Sequence[np.ndarray], found: Sequence[np.ndarray]) -> None:
        """Store the residual vectors ``found`` of ``points``."""
        for p, r in zip(points, found, strict=True):
            self.vectors[_key(p)] = np.asarray(r, dtype=float)
            self.cost[_key(p)] = _cost(np.asarray(r, dtype=float))

    def at(self, theta: np.ndarray) -> np.ndarray:
        """The residual vector at ``theta`` (evaluated once)."""
        key = _key(theta)
        if key not in self.vectors:
            self.add([theta], [self.residuals(np.asarray(theta, dtype=float))])
        return self.vectors[key]

    def __call__(self, theta: np.ndarray) -> float:
        self.at(theta)
        return self.cost[_key(theta)]


def _global_stage(evals: Evaluations, lower: np.ndarray, upper: np.ndarray,
                  start: np.ndarray, n_points: int, *, scheduler: Any, workers: int | None,
                  progress: str | None) -> list[np.ndarray]:
    """The start and the Sobol points, evaluated in parallel; returned best first."""
    trials = [start]
    if n_points > 0:
        sobol = qmc.Sobol(d=start.size, scramble=True, seed=0)
        trials += list(qmc.scale(sobol.random(2 ** math.ceil(math.log2(n_points))),
                                 lower, upper))
    found = parallel_map(evals.residuals, trials, scheduler=scheduler, workers=workers,
                         progress=progress)
    costs = [_cost(r) for r in found]
    evals.add(trials, found)
    return [np.asarray(trials[i], dtype=float) for i in np.argsort(costs, kind="stable")]


def _distinct(points: Sequence[np.ndarray], span: np.ndarray, n: int) -> list[np.ndarray]:
    """The first ``n`` points farther than DISTINCT_SHARE of the range from the kept ones."""
    kept: list[np.ndarray] = []
    for p in points:
        if all(np.max(np.abs(p - q) / span) > DISTINCT_SHARE for q in kept):
            kept.append(p)
        if len(kept) == n:
            break
    return kept


def _polish(evals: Evaluations, start: np.ndarray, lower: np.ndarray,
            upper: np.ndarray, earlier: Sequence[np.ndarray] = ()) -> tuple[np.ndarray, float]:
    """Bounded Nelder-Mead from ``start`` in the unit box; (end point, cost).

    The polish stops once its best point comes within :data:`JOINED_SHARE` of a range
    of an ``earlier`` end without being lower there: it has joined that valley.
    """
    span = upper - lower
    u0 = (start - lower) / span
    simplex = [u0] + [np.clip(u0 + SIMPLEX_STEP * np.eye(u0.size)[j]
                              * (1 if u0[j] + SIMPLEX_STEP <= 1 else -1), 0, 1)
                      for j in range(u0.size)]

    def point(u: np.ndarray) -> np.ndarray:
        return lower + np.clip(u, 0, 1) * span

    def joined(intermediate_result: Any) -> None:
        theta = point(intermediate_result.x)
        if any(np.max(np.abs(theta - e) / span) <= JOINED_SHARE and evals(theta) >= evals(e)
               for e in earlier):
            raise StopIteration

    result = minimize(lambda u: evals(point(u)), u0, method="Nelder-Mead",
                      bounds=[(0.0, 1.0)] * u0.size, callback=joined if earlier else None,
                      options={"initial_simplex": np.array(simplex), "xatol": SIMPLEX_XTOL,
                               "fatol": 1e-3, "maxfev": LOCAL_EVALS_PER_PARAM * u0.size})
    theta = point(result.x)
    return theta, evals(theta)


def multi_start(evals: Evaluations, lower: np.ndarray, upper: np.ndarray,
                start: np.ndarray, n_global: int, *, scheduler: Any, workers: int | None,
                progress: str | None) -> tuple[np.ndarray, float, list[dict[str, Any]]]:
    """Global points, then a local polish from the :data:`N_STARTS` best distinct ones.

    Returns the best end, its cost and every polish (``start``, ``end``, ``cost``).
    """
    ranked = _global_stage(evals, lower, upper, start, n_global, scheduler=scheduler,
                           workers=workers, progress=progress)
    ends: list[dict[str, Any]] = []
    for point in _distinct(ranked, upper - lower, N_STARTS):
        theta, cost = _polish(evals, point, lower, upper,
                              [np.array(e["end"]) for e in ends])
        ends.append({"start": point.tolist(), "end": theta.tolist(), "cost": cost})
    best = min(ends, key=lambda e: e["cost"])
    return np.array(best["end"]), float(best["cost"]), ends


def not_unique(ends: Sequence[Mapping[str, Any]], best: np.ndarray, best_cost: float,
               span: np.ndarray) -> bool:
    """True when another polish ended about as low as the best, elsewhere."""
    return any(e["cost"] <= best_cost + SAME_COST
               and np.max(np.abs(np.array(e["end"]) - best) / span) > DISTINCT_SHARE
               for e in ends)
