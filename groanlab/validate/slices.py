"""The points a fit's uncertainty is taken on: slices or profiles through the optimum.

A **slice** of parameter j moves θ_j over :func:`~groanlab.validate.profile.slice_grid`
with the others held at the optimum. A **profile** moves θ_j over the same grid and puts
each point back onto the valley of the guiding residual (the stick-slip frequency) by
one Newton step of the *other* parameters (:func:`~groanlab.validate.valley.valley_point`
with θ_j's component of the gradient removed): the cost minimised over the direction the
others trade off along, which is what the data leave of θ_j when the others are free.
Where a valley runs diagonally through the box (stiffness and ``delta_mu`` setting the
frequency together) a slice is a steep cross-section of it and its interval is the
conditional one; the profile's is the marginal one.

Each point is evaluated with its segments (``segment_residuals``), for the bootstrap of
:mod:`groanlab.validate.profile`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from groanlab._util.parallel import parallel_map
from groanlab.validate.profile import Slice, slice_grid
from groanlab.validate.search import Box, Evaluations
from groanlab.validate.valley import ON_VALLEY, newton_step


def slice_points(theta: np.ndarray, lower: np.ndarray, upper: np.ndarray
                 ) -> tuple[list[np.ndarray], list[np.ndarray], list[list[int]]]:
    """Grids of every parameter, the distinct points of all slices (the optimum first,
    shared) and, per parameter, the index of each grid value's point."""
    grids = [slice_grid(theta[j], lower[j], upper[j]) for j in range(theta.size)]
    points, index = [theta.copy()], []
    for j, grid in enumerate(grids):
        rows = []
        for v in grid:
            if v == theta[j]:
                rows.append(0)
                continue
            p = theta.copy()
            p[j] = v
            rows.append(len(points))
            points.append(p)
        index.append(rows)
    return grids, points, index


def neighbour_jacobian(evals: Evaluations, theta: np.ndarray,
                       grids: Sequence[np.ndarray]) -> np.ndarray:
    """``d r / d θ`` at ``theta`` from the whole-window residuals at each parameter's
    grid neighbours of the optimum, the others held (central differences; one-sided at
    an end of the grid)."""
    cols = []
    for j, grid in enumerate(grids):
        k = int(np.argmin(np.abs(grid - theta[j])))
        ends = []
        for i in (max(k - 1, 0), min(k + 1, grid.size - 1)):
            p = theta.copy()
            p[j] = grid[i]
            ends.append((p[j], evals.at(p)))
        (a, ra), (b, rb) = ends
        cols.append((rb - ra) / (b - a) if b != a else np.zeros(ra.size))
    return np.column_stack(cols)


def onto_profile(evals: Evaluations, box: Box, points: Sequence[np.ndarray],
                 index: Sequence[Sequence[int]], guide: int, guide_gradient: np.ndarray,
                 *, scheduler: Any, workers: int | None, progress: str | None
                 ) -> list[np.ndarray]:
    """``points`` of the slices moved onto the guiding residual's valley.

    Each slice point of parameter j takes one Newton step on the guiding residual
    along the others (``guide_gradient``: d r_guide / d u in the unit box, its j-th
    component removed); the lower-cost of the point and its corrected one is kept.
    The points' and the corrections' whole-window residuals are evaluated in parallel
    (and cached in ``evals``).
    """
    evals.evaluate(points, scheduler=scheduler, workers=workers, progress=progress)
    moved = [np.asarray(p, dtype=float) for p in points]
    for j, rows in enumerate(index):
        grad = guide_gradient.copy()
        grad[j] = 0.0
        for i in rows:
            if i == 0:
                continue
            r = evals.at(points[i])
            if not abs(r[guide]) > ON_VALLEY:
                continue
            w = box.from_unit(newton_step(box.to_unit(points[i]), r[guide], grad))
            w[j] = points[i][j]
            moved[i] = w
    evals.evaluate(moved, scheduler=scheduler, workers=workers, progress=progress)
    return [m if evals(m) < evals(p) else p for p, m in zip(points, moved, strict=True)]


def run_slices(names: Sequence[str], grids: Sequence[np.ndarray],
               points: Sequence[np.ndarray], index: Sequence[Sequence[int]],
               segment_residuals: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
               *, scheduler: Any, workers: int | None, progress: str | None
               ) -> list[Slice]:
    """The :class:`Slice` of every parameter from its points' whole-window and segment
    residuals (evaluated in parallel)."""
    found = parallel_map(segment_residuals, list(points), scheduler=scheduler,
                         workers=workers, progress=progress)
    out = []
    for j, grid in enumerate(grids):
        part = [found[i] for i in index[j]]
        residuals = np.array([w for w, _ in part])
        out.append(Slice(names[j], grid, np.sum(residuals * residuals, axis=1),
                         np.array([s for _, s in part]), residuals))
    return out
