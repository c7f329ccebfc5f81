"""Uncertainty of a fit: slices (or profiles) through the optimum.

Along each fitted parameter j, the cost is evaluated at :data:`SLICE_POINTS` values
``θ*_j · (1 + s)``, ``s`` evenly in ``±SLICE_SPAN`` (within the bounds), the others held
at the optimum, and with every metric's residual ``r_ik`` computed on each of the K
segment pairs of the recording as well. A bootstrap replicate draws K segments with
replacement (weights ``w_k``) and the metrics (counts ``v_i``), takes the cost
``C_b(θ) = sum_i v_i (sum_k w_k r_ik(θ))²`` along the slice and its minimum (a parabola
through the lowest grid point and its neighbours); the standard deviation of the
replicates' minima is the 1-σ uncertainty.

A slice whose minimum wanders over the slice from replicate to replicate
(:func:`is_flat`) does not determine its parameter; one with several separated local
minima deeper than :data:`ROUGH_COST` is rough. :func:`identifiability` checks, from
the Jacobian made of the slices' inner points, that no combination of parameters is
left undetermined, and the fit steps along the :func:`weakest_direction` to see
whether the cost rises there.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: A segment residual this large marks a metric the segment does not give.
MISSING_SEGMENT = 999.0
#: Points of a slice (odd: the optimum in the middle).
SLICE_POINTS = 9
#: Half-width of a slice, relative to the parameter's value.
SLICE_SPAN = 0.12
#: Bootstrap replicates over the segments.
BOOTSTRAP_REPLICATES = 400
#: A slice is flat (its parameter not identifiable) when the bootstrap spread of its
#: minimum exceeds this share of the slice's half-width.
FLAT_SHARE = 0.5
#: A combination is not seen when the cost rises along the weakest direction by less
#: than this share of the rise along the single parameters.
COMBINATION_RISE = 0.05
#: Depth of a secondary local minimum of a slice that makes its cost surface rough.
ROUGH_COST = 1.0
#: Grid points on each side of a slice's lowest point over which the cost must rise.
BOWL_STEPS = 2
#: Relative singular value below which a parameter direction counts as unidentifiable.
IDENTIFIABILITY_RCOND = 0.05


@dataclass(frozen=True)
class Slice:
    """The cost along one parameter through the optimum.

    Attributes
    ----------
    name : str
        Parameter.
    values : ndarray
        Grid of the parameter (its unit), ascending, the optimum among them.
    cost : ndarray
        Whole-window cost at each value.
    segment_residuals : ndarray (points, metrics, segments)
        Residual of each metric on each segment pair.
    residuals : ndarray (points, metrics), optional
        Whole-window residual of each metric (``cost`` is the sum of their squares).
    """

    name: str
    values: np.ndarray
    cost: np.ndarray
    segment_residuals: np.ndarray
    residuals: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        """Grid and costs as lists."""
        return {"values": self.values.tolist(), "cost": self.cost.tolist()}


def slice_grid(value: float, lower: float, upper: float, *, points: int = SLICE_POINTS,
               span: float = SLICE_SPAN) -> np.ndarray:
    """``points`` values through ``value`` spanning ``±span · |value|``, shifted and
    clipped to ``lower..upper``; ``value`` itself is on the grid."""
    half = span * (abs(value) if value != 0 else upper - lower)
    half = min(half, (upper - lower) / 2)
    lo = min(max(value - half, lower), upper - 2 * half)
    grid = lo + np.linspace(0.0, 2 * half, points)
    grid[np.argmin(np.abs(grid - value))] = value
    return np.unique(grid)


def _parabola(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float] | None:
    """(curvature a of ``a x² + b x + c``, vertex, value at the vertex) of the parabola
    through the lowest point of ``y`` and its neighbours; None at an end of the grid."""
    k = int(np.argmin(y))
    if k == 0 or k == x.size - 1:
        return None
    a, b, c = np.polyfit(x[k - 1: k + 2], y[k - 1: k + 2], 2)
    if not a > 0:
        return float(a), float(x[k]), float(y[k])
    return float(a), float(-b / (2 * a)), float(c - b * b / (4 * a))


def parabola_minimum(x: np.ndarray, y: np.ndarray) -> float:
    """Where the parabola through the lowest point of ``y`` and its neighbours has its
    minimum (the lowest grid point itself at an end or without curvature)."""
    fit = _parabola(x, y)
    if fit is None:
        return float(x[int(np.argmin(y))])
    k = int(np.argmin(y))
    return min(max(fit[1], float(x[k - 1])), float(x[k + 1]))


def bootstrap_sigma(one: Slice, *, replicates: int = BOOTSTRAP_REPLICATES,
                    seed: int = 0) -> float:
    """1-σ of the slice's minimum over bootstrap replicates of the segments and the
    metrics (NaN if fewer than 2 segments give every metric at every point: a segment
    where the model or the measurement gives none is left out).

    A replicate draws the K segments with replacement (weights ``w_k``) and the M
    metrics with replacement (counts ``v_i``: a pairs bootstrap over the fit's
    observations) and takes the minimum of ``C_b(θ) = sum_i v_i (sum_k w_k r_ik(θ))²``
    along the slice (the vertex of the parabola through its lowest grid point and their
    neighbours, so between grid points). The segments give the spread the recording's
    noise and its cycle-to-cycle scatter leave, the metrics the spread their
    disagreement leaves. A model that misses the recording beyond the metrics'
    tolerances is not fitted at all (:func:`groanlab.validate.calibrate.beyond_tolerance`).
    """
    r = np.nan_to_num(one.segment_residuals, nan=0.0)
    r = r[:, :, np.all(np.abs(r) < MISSING_SEGMENT, axis=(0, 1))]
    k, m = r.shape[2], r.shape[1]
    if k < 2:
        return math.nan
    rng = np.random.default_rng(seed)
    weights = rng.multinomial(k, np.full(k, 1.0 / k), size=replicates) / k
    counts = rng.multinomial(m, np.full(m, 1.0 / m), size=replicates)
    mean_r = np.einsum("pmk,bk->bpm", r, weights)
    costs = np.einsum("bpm,bm->bp", mean_r * mean_r, counts)
    minima = [parabola_minimum(one.values, c) for c in costs]
    return float(np.std(minima, ddof=1))


def is_flat(one: Slice, sigma: float) -> bool:
    """True when the slice does not pin its parameter down: the cost is constant, or
    the bootstrap spread ``sigma`` of its minimum exceeds :data:`FLAT_SHARE` of the
    slice's half-width (the minimum wanders over the slice)."""
    finite = one.cost[np.isfinite(one.cost)]
    if finite.size < 2 or float(np.ptp(finite)) == 0:
        return True
    half = float(one.values[-1] - one.values[0]) / 2
    return not math.isfinite(sigma) or sigma > FLAT_SHARE * half


def slice_uncertainty(one: Slice, *, seen: bool) -> tuple[float, bool]:
    """1-σ of the slice's parameter and whether the data determine it.

    Parameters
    ----------
    one : Slice
        The parameter's slice through the optimum.
    seen : bool
        False when the Jacobian (or the step along its weakest direction) already shows
        the parameter undetermined, or the model misses a metric at the optimum.

    Returns
    -------
    (float, bool)
        The 1-σ (inf when not identifiable): the bootstrap's over segments and
        metrics, isolated spikes left out (:func:`despiked`); and identifiable: seen,
        the slice not flat (:func:`is_flat`) and
        a bowl around its lowest point (:func:`is_bowl`; a jump of a metric next to
        the optimum leaves it undetermined there). A rough slice whose other minima
        lie up the bowl's walls is warned about but keeps its parameter.
    """
    one = despiked(one)
    sigma = bootstrap_sigma(one)
    identifiable = seen and not is_flat(one, sigma) and is_bowl(one)
    return (sigma if identifiable else math.inf), identifiable


def correlation_inflation(jac: np.ndarray) -> np.ndarray:
    """Factor by which each parameter's 1-σ along its slice (the others held) widens when
    the others are free: ``sqrt([(JᵀJ)⁻¹]_jj (JᵀJ)_jj)`` (≥ 1; 1 for uncorrelated
    parameters, large along a valley of two that trade off)."""
    info = jac.T @ jac
    cov = np.linalg.pinv(info)
    return np.sqrt(np.clip(np.diag(cov) * np.diag(info), 1.0, None))


def uncertainties(slices: Sequence[Slice], seen: Sequence[bool],
                  jac: np.ndarray | None = None) -> list[tuple[float, bool]]:
    """:func:`slice_uncertainty` of each slice, widened by :func:`correlation_inflation`
    of the Jacobian ``jac`` (the slices hold the other parameters; a correlated
    parameter is free to trade off against them); a widened 1-σ beyond
    :data:`FLAT_SHARE` of the slice's half-width is flat (not identifiable). When one
    slice is not a bowl (:func:`is_bowl`) the optimum itself is not resolved, and the
    other parameters, whose values are conditional on it, are not identifiable either.
    Isolated spikes are left out first (:func:`despiked`)."""
    slices = [despiked(one) for one in slices]
    resolved = all(is_bowl(one) for one in slices)
    widen = np.ones(len(slices)) if jac is None else correlation_inflation(jac)
    out = []
    for one, s, factor in zip(slices, seen, widen, strict=True):
        sigma, identifiable = slice_uncertainty(one, seen=s and resolved)
        sigma *= float(factor)
        if identifiable and sigma > FLAT_SHARE * float(one.values[-1] - one.values[0]) / 2:
            sigma, identifiable = math.inf, False
        out.append((sigma, identifiable))
    return out


def despiked(one: Slice) -> Slice:
    """``one`` without its isolated spikes: inner points other than the lowest whose cost
    stands at least :data:`ROUGH_COST` above both neighbours (one grid value where the
    stick detector splits or merges a phase, its neighbours on the same bowl). A step, a
    jump that stays, is kept: it leaves the optimum unresolved (:func:`is_bowl`)."""
    c = one.cost
    low = int(np.argmin(c))
    keep = np.ones(c.size, dtype=bool)
    for i in range(1, c.size - 1):
        if i != low and c[i] - max(c[i - 1], c[i + 1]) >= ROUGH_COST:
            keep[i] = False
    if keep.all():
        return one
    return Slice(one.name, one.values[keep], c[keep], one.segment_residuals[keep],
                 None if one.residuals is None else one.residuals[keep])


def end_rise(one: Slice) -> float:
    """How much the cost rises from the slice's minimum to the lower of its ends."""
    return float(min(one.cost[0], one.cost[-1]) - np.min(one.cost))


def _separated_minima(one: Slice) -> list[tuple[int, int]]:
    """Pairs of local minima of the slice with a ridge at least :data:`ROUGH_COST`
    above the higher of the two between them."""
    c = one.cost
    minima = [i for i in range(c.size)
              if (i == 0 or c[i] <= c[i - 1]) and (i == c.size - 1 or c[i] <= c[i + 1])]
    return [(a, b) for a, b in itertools.combinations(minima, 2)
            if b - a > 1 and float(np.max(c[a: b + 1])) - max(c[a], c[b]) >= ROUGH_COST]


def is_rough(one: Slice) -> bool:
    """True when the slice has two separated local minima, each at least
    :data:`ROUGH_COST` below the highest point between them."""
    return bool(_separated_minima(one))


def is_bowl(one: Slice, *, steps: int = BOWL_STEPS) -> bool:
    """True when the cost rises monotonically from the slice's lowest point over
    ``steps`` grid points on each side (as far as the grid goes): a valley the grid
    resolves, which the parabola through the lowest point and its neighbours and the
    bootstrap over segments assume."""
    c = one.cost
    low = int(np.argmin(c))
    right = c[low: low + steps + 1]
    left = c[max(low - steps, 0): low + 1][::-1]
    return bool(np.all(np.diff(right) > 0) and np.all(np.diff(left) > 0))


def slice_jacobian(slices: Sequence[Slice], centre: np.ndarray,
                   residuals_at: Sequence[np.ndarray]) -> np.ndarray:
    """``d r / d θ`` at the optimum from each slice's neighbours of the optimum.

    ``residuals_at[j]`` holds the whole-window residual vectors along slice j (one row
    per grid point).
    """
    cols = []
    for j, one in enumerate(slices):
        k = int(np.argmin(np.abs(one.values - centre[j])))
        a, b = max(k - 1, 0), min(k + 1, one.values.size - 1)
        rows = np.asarray(residuals_at[j])
        cols.append((rows[b] - rows[a]) / (one.values[b] - one.values[a]))
    return np.column_stack(cols)


def weakest_direction(jac: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """The unit direction (in relative steps ``Δθ_j / θ_j``) that changes the residuals
    least: the last right singular vector of ``J diag(θ)``."""
    scaled = jac * np.where(theta != 0, np.abs(theta), 1.0)
    return np.linalg.svd(scaled, full_matrices=False)[2][-1]


def identifiability(jac: np.ndarray, theta: np.ndarray, names: Sequence[str]
                    ) -> dict[str, Any]:
    """Local uncertainties and unidentifiable parameters from the residuals' Jacobian.

    Parameters
    ----------
    jac : ndarray (n_residuals, n_params)
        d r / d θ with residuals in units of their tolerances.
    theta : ndarray
        Parameter values.
    names : sequence of str
        Parameter names.

    Returns
    -------
    dict
        ``uncertainty`` (name -> ``sqrt(diag((JᵀJ)⁻¹))``, inf when unidentifiable),
        ``singular_values`` of the log-scaled sensitivity ``J diag(θ)`` (largest
        first), ``condition_number``, ``non_identifiable`` (names): the parameters of a
        direction whose singular value is below ``IDENTIFIABILITY_RCOND`` × the largest.
    """
    scaled = jac * np.where(theta != 0, np.abs(theta), 1.0)
    _, s, vt = np.linalg.svd(scaled, full_matrices=False)
    s_max = s[0] if s.size and s[0] > 0 else 0.0
    flagged: set[str] = set()
    for k, sv in enumerate(s):
        if s_max == 0 or sv < IDENTIFIABILITY_RCOND * s_max:
            flagged |= {names[j] for j in range(len(names)) if abs(vt[k, j]) > 0.3}
    cov = np.linalg.pinv(jac.T @ jac)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return {"uncertainty": {n: (math.inf if n in flagged else float(v))
                            for n, v in zip(names, std, strict=True)},
            "singular_values": s.tolist(),
            "condition_number": float(s_max / s[-1]) if s.size and s[-1] > 0 else math.inf,
            "non_identifiable": sorted(flagged)}
