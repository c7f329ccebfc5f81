"""The search of a fit: a global sample of the box, then local polishes (a multi-start).

The parameters are searched in a unit box: ``u = log(θ / lower) / log(upper / lower)``
for positive bounds (a stiffness or a friction coefficient acts by ratios), else
``(θ - lower) / (upper - lower)``. :func:`multi_start` evaluates the start and a
scrambled Sobol sample of that box (in parallel), then runs a damped Gauss-Newton
polish (:func:`gauss_newton`) from each of the :data:`N_STARTS` best distinct points;
a polish that reaches an earlier one's end stops there. Then a finer sample about the
best end (:func:`_refined`) looks for a lower point the global sample's spacing missed,
and a polish runs from it when there is one: on the Seemann-Hetzler oscillator the
valley near the truth is a strip 5-10 % wide between bands where the stick detector
splits each cycle and the stick-slip frequency doubles, and a false valley (stick too
short) runs parallel to it beyond a band. :func:`not_unique` tells
whether another polish ended about as low as the best, elsewhere. Costs are cached per
point (:class:`Evaluations`).

Why Gauss-Newton on the residuals rather than a simplex on the cost: the stick-slip
frequency makes the cost a narrow valley across which the frequency residual rises
steeply and along which the other metrics fall slowly to the truth (a ridge of slope
ratio 20 and more). A method that sees only the cost crawls along such a valley and
stalls on the metrics' sample steps; the residuals' Jacobian (forward differences of
1 % of the box, wider than a sample step's effect) points along it.
A step is kept only when it lowers the cost, so a metric that jumps (a spectral peak
changing harmonic, a regime boundary) cannot pull the search uphill.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import qmc

from groanlab._util.parallel import parallel_map
from groanlab.validate.valley import unit_jacobian, valley_search

#: Local polishes of the multi-start (from the best distinct global points).
N_STARTS = 3
#: Largest step of one Gauss-Newton iteration, share of the unit box per parameter.
MAX_STEP = 0.25
#: The polish ends when its step is below this share of the box, or its cost gain
#: below :data:`COST_TOL` (absolute).
STEP_TOL, COST_TOL = 1e-3, 1e-3
#: Levenberg-Marquardt damping: initial value, and the factors on a rejected and on a
#: kept step; a polish gives up after :data:`MAX_REJECTS` rejected steps in a row.
DAMPING, DAMPING_UP, DAMPING_DOWN, MAX_REJECTS = 1e-2, 8.0, 0.3, 4
#: Evaluations per parameter of one local polish, at most.
LOCAL_EVALS_PER_PARAM = 30
#: Evaluations per parameter of one search along the valley, at most.
VALLEY_EVALS_PER_PARAM = 40
#: Two local ends farther apart than this share of a range, with costs within
#: :data:`SAME_COST` (absolute) of each other, make the optimum not unique.
DISTINCT_SHARE, SAME_COST = 0.05, 1.0
#: Refinement about the best end: a Sobol sample of REFINE_PER_PARAM points per
#: parameter within ±REFINE_HALF of it (unit box: ±26 % of a value for bounds a decade
#: apart, spacing about 5 %), and a local search from its lowest point when that is
#: lower than every end; again (at most REFINE_ROUNDS times) about the new best end,
#: the half-width times REFINE_SHRINK each round, while a round finds a lower point.
REFINE_HALF, REFINE_PER_PARAM, REFINE_ROUNDS, REFINE_SHRINK = 0.1, 16, 2, 0.25
#: When the best end does not reproduce the recording (a metric beyond its tolerance:
#: a local optimum), a wider sample of WIDE_PER_PARAM points per parameter within
#: ±WIDE_HALF of it (±78 % of a value for bounds a decade apart) looks for the basin the
#: global sample and the refinement missed: on the Seemann-Hetzler oscillator a false
#: valley runs beside the true one, 15-40 % away.
WIDE_HALF, WIDE_PER_PARAM = 0.25, 32
#: A polish whose point comes this close (share of the unit box) to an earlier end, no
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

    def evaluate(self, points: Sequence[np.ndarray], *, scheduler: Any,
                 workers: int | None, progress: str | None) -> None:
        """Evaluate the ``points`` not yet evaluated, in parallel."""
        todo = list({_key(p): np.asarray(p, dtype=float) for p in points
                     if _key(p) not in self.vectors}.values())
        self.add(todo, parallel_map(self.residuals, todo, scheduler=scheduler,
                                    workers=workers, progress=progress))


@dataclass(frozen=True)
class Box:
    """The search box: bounds (the parameters' units) and the map to the unit cube,
    logarithmic for a parameter with positive bounds."""

    lower: np.ndarray
    upper: np.ndarray

    @property
    def logarithmic(self) -> np.ndarray:
        """Per parameter: searched by ratios (positive bounds)."""
        return self.lower > 0

    def to_unit(self, theta: np.ndarray) -> np.ndarray:
        """``theta`` -> unit cube."""
        theta = np.asarray(theta, dtype=float)
        lin = (theta - self.lower) / (self.upper - self.lower)
        with np.errstate(divide="ignore", invalid="ignore"):
            log = np.log(theta / self.lower) / np.log(self.upper / self.lower)
        return np.where(self.logarithmic, log, lin)

    def unit_scale(self, theta: np.ndarray) -> np.ndarray:
        """``du / dθ`` at ``theta`` (per parameter)."""
        theta = np.asarray(theta, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            log = 1.0 / (theta * np.log(self.upper / self.lower))
        return np.where(self.logarithmic, log, 1.0 / (self.upper - self.lower))

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Unit cube -> parameters (clipped into the box)."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        lin = self.lower + u * (self.upper - self.lower)
        with np.errstate(divide="ignore", invalid="ignore"):
            log = self.lower * (self.upper / self.lower) ** u
        return np.where(self.logarithmic, log, lin)


def _global_stage(evals: Evaluations, box: Box, start: np.ndarray, n_points: int, *,
                  scheduler: Any, workers: int | None,
                  progress: str | None) -> list[np.ndarray]:
    """The start and the Sobol points (uniform in the unit box), evaluated in parallel;
    returned best first."""
    trials = [start]
    if n_points > 0:
        sobol = qmc.Sobol(d=start.size, scramble=True, seed=0)
        trials += list(box.from_unit(sobol.random(2 ** math.ceil(math.log2(n_points)))))
    found = parallel_map(evals.residuals, trials, scheduler=scheduler, workers=workers,
                         progress=progress)
    costs = [_cost(r) for r in found]
    evals.add(trials, found)
    return [np.asarray(trials[i], dtype=float) for i in np.argsort(costs, kind="stable")]


def _distinct(points: Sequence[np.ndarray], box: Box, n: int) -> list[np.ndarray]:
    """The first ``n`` points farther than DISTINCT_SHARE of the box from the kept ones."""
    kept: list[np.ndarray] = []
    for p in points:
        if all(np.max(np.abs(box.to_unit(p) - box.to_unit(q))) > DISTINCT_SHARE
               for q in kept):
            kept.append(p)
        if len(kept) == n:
            break
    return kept


def _damped_step(jac: np.ndarray, r: np.ndarray, damping: float) -> np.ndarray:
    """The Levenberg-Marquardt step ``-(JᵀJ + λ diag(JᵀJ))⁻¹ Jᵀr``, at most
    :data:`MAX_STEP` per parameter."""
    info = jac.T @ jac
    scale = np.diag(info) + 1e-12 * (np.trace(info) + 1.0)
    step = -np.linalg.solve(info + damping * np.diag(scale), jac.T @ r)
    biggest = float(np.max(np.abs(step))) if step.size else 0.0
    return step * (MAX_STEP / biggest) if biggest > MAX_STEP else step


def gauss_newton(evals: Evaluations, start: np.ndarray, box: Box,
                 earlier: Sequence[np.ndarray] = ()) -> tuple[np.ndarray, float]:
    """Damped Gauss-Newton (Levenberg-Marquardt) from ``start`` in the unit box.

    Each iteration takes the residuals' Jacobian by forward differences and tries the
    damped step, raising the damping until the cost falls (at most
    :data:`MAX_REJECTS` tries). Ends on a small step or gain, after
    ``LOCAL_EVALS_PER_PARAM × parameters`` evaluations, or once its point comes within
    :data:`JOINED_SHARE` of an ``earlier`` end without being lower (it has joined that
    valley). Returns (end point, cost).
    """
    budget = len(evals.cost) + LOCAL_EVALS_PER_PARAM * start.size

    def residual_at(u: np.ndarray) -> np.ndarray:
        return evals.at(box.from_unit(u))

    u = np.clip(box.to_unit(start), 0.0, 1.0)
    r = residual_at(u)
    cost, damping = _cost(r), DAMPING
    ends = [box.to_unit(e) for e in earlier]
    while len(evals.cost) < budget:
        if any(np.max(np.abs(u - e)) <= JOINED_SHARE and cost >= evals(box.from_unit(e))
               for e in ends):
            break
        jac = unit_jacobian(residual_at, u, r)
        for _ in range(MAX_REJECTS):
            trial = np.clip(u + _damped_step(jac, r, damping), 0.0, 1.0)
            r_trial = residual_at(trial)
            if _cost(r_trial) < cost:
                break
            damping *= DAMPING_UP
        else:
            break
        gain, moved = cost - _cost(r_trial), float(np.max(np.abs(trial - u)))
        u, r, cost = trial, r_trial, _cost(r_trial)
        damping = max(damping * DAMPING_DOWN, 1e-6)
        if moved < STEP_TOL or gain < COST_TOL:
            break
    theta = box.from_unit(u)
    return theta, evals(theta)


def along_valley(evals: Evaluations, start: np.ndarray, box: Box, guide: int
                 ) -> tuple[np.ndarray, float]:
    """:func:`~groanlab.validate.valley.valley_search` from ``start`` (at most
    ``VALLEY_EVALS_PER_PARAM × parameters`` evaluations); (end point, cost)."""
    budget = len(evals.cost) + VALLEY_EVALS_PER_PARAM * start.size

    def residual_at(u: np.ndarray) -> np.ndarray:
        return evals.at(box.from_unit(u))

    u = valley_search(residual_at, np.clip(box.to_unit(start), 0.0, 1.0), guide,
                      budget=lambda: len(evals.cost) < budget)
    theta = box.from_unit(u)
    return theta, evals(theta)


def multi_start(evals: Evaluations, lower: np.ndarray, upper: np.ndarray,
                start: np.ndarray, n_global: int, *, scheduler: Any, workers: int | None,
                progress: str | None, guide: int | None = None,
                reproduced: Callable[[np.ndarray], bool] | None = None
                ) -> tuple[np.ndarray, float, list[dict[str, Any]]]:
    """Global points, then :func:`polish` from the :data:`N_STARTS` best distinct ones.

    Returns the best end, its cost and every polish (``start``, ``end``, ``cost``).
    """
    box = Box(np.asarray(lower, dtype=float), np.asarray(upper, dtype=float))
    ranked = _global_stage(evals, box, start, n_global, scheduler=scheduler,
                           workers=workers, progress=progress)
    ends: list[dict[str, Any]] = []
    polish(evals, box, _distinct(ranked, box, N_STARTS), ends, guide=guide,
           reproduced=reproduced, scheduler=scheduler, workers=workers, progress=progress)
    best = min(ends, key=lambda e: e["cost"])
    return np.array(best["end"]), float(best["cost"]), ends


def polish(evals: Evaluations, box: Box, points: Sequence[np.ndarray],
           ends: list[dict[str, Any]], *, guide: int | None,
           reproduced: Callable[[np.ndarray], bool] | None, scheduler: Any,
           workers: int | None, progress: str | None) -> None:
    """Local searches from ``points``, then refinements about the best end; their ends
    are appended to ``ends``.

    A local search follows the valley of residual ``guide`` (:func:`along_valley`) when
    one is given, else it is :func:`gauss_newton`. The refinements (:func:`_refined`)
    sample about the best end and search from their lowest point when it is lower. When
    ``reproduced`` (residuals -> bool) says the best end does not reproduce the
    recording, a wider sample about it (:data:`WIDE_HALF`) and the refinements once more.
    """
    def local(point: np.ndarray) -> None:
        if guide is None:
            theta, cost = gauss_newton(evals, point, box,
                                       [np.array(e["end"]) for e in ends])
        else:
            theta, cost = along_valley(evals, point, box, guide)
        ends.append({"start": point.tolist(), "end": theta.tolist(), "cost": cost})

    def best_end() -> dict[str, Any]:
        return min(ends, key=lambda e: e["cost"])

    def refine(half: float, per_param: int) -> bool:
        best = best_end()
        lowest = _refined(evals, box, np.array(best["end"]), half, per_param,
                          scheduler=scheduler, workers=workers, progress=progress)
        if not evals(lowest) < best["cost"]:
            return False
        local(lowest)
        return True

    def refinements() -> None:
        for round_ in range(REFINE_ROUNDS):
            if not refine(REFINE_HALF * REFINE_SHRINK ** round_, REFINE_PER_PARAM):
                break

    for point in points:
        local(np.asarray(point, dtype=float))
    refinements()
    if (reproduced is not None and not reproduced(evals.at(np.array(best_end()["end"])))
            and refine(WIDE_HALF, WIDE_PER_PARAM)):
        refinements()


def lowest_point(evals: Evaluations) -> tuple[np.ndarray, float]:
    """The evaluated point of lowest cost and its cost."""
    key = min(evals.cost, key=evals.cost.__getitem__)
    return np.array(key, dtype=float), evals.cost[key]


def _refined(evals: Evaluations, box: Box, centre: np.ndarray, half: float,
             per_param: int, *, scheduler: Any, workers: int | None,
             progress: str | None) -> np.ndarray:
    """The lowest of a scrambled Sobol sample of ``per_param × parameters`` points
    within ±``half`` of ``centre`` (unit box), evaluated in parallel."""
    u = np.clip(box.to_unit(centre), 0.0, 1.0)
    n = 2 ** math.ceil(math.log2(per_param * u.size))
    sample = qmc.Sobol(d=u.size, scramble=True, seed=1).random(n)
    points = [box.from_unit(p) for p in np.clip(u + (2 * sample - 1) * half,
                                                0.0, 1.0)]
    evals.evaluate(points, scheduler=scheduler, workers=workers, progress=progress)
    return min(points, key=evals)


def not_unique(ends: Sequence[Mapping[str, Any]], best: np.ndarray, best_cost: float,
               span: np.ndarray) -> list[int]:
    """The parameters (indices) on which another polish, ended about as low as the best
    (within :data:`SAME_COST`), lies more than :data:`DISTINCT_SHARE` of their range
    away: the metrics cannot tell those ends apart there. Empty when the optimum is
    unique."""
    apart = np.zeros(best.size, dtype=bool)
    for e in ends:
        if e["cost"] <= best_cost + SAME_COST:
            apart |= np.abs(np.array(e["end"]) - best) / span > DISTINCT_SHARE
    return [int(j) for j in np.flatnonzero(apart)]
