"""The local search along the valley of a guiding residual (the stick-slip frequency).

Every parameter that sets the stick-slip frequency moves its residual smoothly and
steeply; the other metrics fall slowly towards the truth along the curve where the
frequency matches (in the log-parameter box nearly a straight line: the frequency goes
as a power of each parameter), and jump across it (an aligned waveform comparison
holds only where the frequencies agree). A search on the cost alone therefore crawls
along a ridged valley, and a Jacobian of all residuals is dominated by the jumps.

:func:`valley_search` splits the two: the frequency is matched by Newton steps on the
guiding residual alone (:func:`onto_valley`), and the cost is minimised by line
searches along the directions that leave the guiding residual unchanged (the null
space of its gradient), each trial point put back onto the valley by one Newton step
before its cost counts (:func:`valley_point`). Points are in the unit box of
:class:`groanlab.validate.search.Box`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

#: Forward-difference step of the residuals' Jacobian (share of the unit box: 2.3 % of a
#: value for bounds a decade apart).
GRADIENT_STEP = 0.01
#: The guide's forward and backward differences agree when they differ by at most this
#: share of the larger (:func:`guide_gradient`).
SIDES_AGREE = 0.5
#: Newton steps onto the valley, at most; a guiding residual below
#: :data:`ON_VALLEY` (in tolerances) counts as matched.
ONTO_STEPS, ON_VALLEY = 4, 0.05
#: First step of a line search (share of the unit box) and the step it refines to.
LINE_STEP, LINE_TOL = 0.03, 0.003
#: A line search moves only for a fall of the cost by more than this: along a valley
#: that the metrics do not see (only ``mu_s - mu_k`` matters) the cost varies by 1e-4
#: from sample noise, and the search would walk on it to a bound.
MIN_GAIN = 1e-3
#: Rounds of line searches (each with a fresh gradient, the first step halved).
ROUNDS = 3
#: Largest move of one Newton step on the guiding residual (share of the unit box).
MAX_CORRECTION = 0.25
#: A residual at least this large marks a point where the model gave no metric.
MISSING_AT = 1e3

Residuals = Callable[[np.ndarray], np.ndarray]


def _cost(r: np.ndarray) -> float:
    return float(r @ r)


def _missing(r: np.ndarray) -> bool:
    return bool(np.any(np.abs(r) >= MISSING_AT))


def unit_jacobian(residual_at: Residuals, u: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Forward differences of :data:`GRADIENT_STEP` in the unit box (backward at the
    upper bound, or where the forward point gives no metric; a zero column where
    neither side does)."""
    cols = []
    for j in range(u.size):
        side = next(_sides(residual_at, u, j), None)
        cols.append(np.zeros(r.size) if side is None else (side[1] - r) / side[0])
    return np.column_stack(cols)


def _sides(residual_at: Residuals, u: np.ndarray, j: int) -> Iterator[tuple[float, np.ndarray]]:
    """(step, residuals) one :data:`GRADIENT_STEP` forward, then backward, along
    parameter ``j`` from ``u``: the steps that stay in the unit box and give every
    metric, evaluated as they are asked for."""
    for h in (GRADIENT_STEP, -GRADIENT_STEP):
        if not 0.0 <= u[j] + h <= 1.0:
            continue
        v = u.copy()
        v[j] += h
        rv = residual_at(v)
        if not _missing(rv):
            yield h, rv


def guide_gradient(residual_at: Residuals, u: np.ndarray, guide: int) -> np.ndarray:
    """Gradient of residual ``guide`` at ``u`` from the forward and the backward
    difference of :data:`GRADIENT_STEP` per parameter (:func:`_slope`).

    Over bands a few per cent wide the stick detector splits each cycle in two (a
    sub-stick in the slip, as on the Seemann-Hetzler oscillator) and the guide jumps by
    tens of tolerances; a difference across such an edge is the jump, not the slope, and
    the side that stays in the band of the point gives the slope. A zero where neither
    side gives a metric.
    """
    r = residual_at(u)[guide]
    grad = np.zeros(u.size)
    for j in range(u.size):
        grad[j] = _slope([(rv[guide] - r) / h for h, rv in _sides(residual_at, u, j)])
    return grad


def _slope(slopes: list[float]) -> float:
    """The central difference when the forward and backward ones agree within
    :data:`SIDES_AGREE` of the larger, else the smaller one (the other crossed a jump);
    a single side as it is, 0 without any."""
    if not slopes:
        return 0.0
    if len(slopes) == 2 and abs(slopes[0] - slopes[1]) <= SIDES_AGREE * max(map(abs, slopes)):
        return 0.5 * (slopes[0] + slopes[1])
    return min(slopes, key=abs)


def newton_step(u: np.ndarray, r_guide: float, grad: np.ndarray) -> np.ndarray:
    """One Newton step on the guiding residual along its gradient (capped)."""
    norm2 = float(grad @ grad)
    if norm2 == 0.0:
        return u
    step = -r_guide * grad / norm2
    biggest = float(np.max(np.abs(step)))
    if biggest > MAX_CORRECTION:
        step *= MAX_CORRECTION / biggest
    return np.clip(u + step, 0.0, 1.0)


def onto_valley(residual_at: Residuals, u: np.ndarray, guide: int,
                grad: np.ndarray) -> np.ndarray:
    """Newton steps on the guiding residual from ``u`` (the gradient held) until it is
    matched, a step fails to lower it, or :data:`ONTO_STEPS` are taken."""
    r = residual_at(u)
    for _ in range(ONTO_STEPS):
        if _missing(r) or abs(r[guide]) <= ON_VALLEY:
            break
        trial = newton_step(u, r[guide], grad)
        r_trial = residual_at(trial)
        if _missing(r_trial) or abs(r_trial[guide]) >= abs(r[guide]):
            break
        u, r = trial, r_trial
    return u


def valley_point(residual_at: Residuals, v: np.ndarray, guide: int,
                 grad: np.ndarray) -> tuple[np.ndarray, float]:
    """``v`` put back onto the valley by one Newton step on the guiding residual: the
    lower-cost of the two points and its cost."""
    r = residual_at(v)
    if _missing(r) or abs(r[guide]) <= ON_VALLEY:
        return v, _cost(r)
    w = newton_step(v, r[guide], grad)
    rw = residual_at(w)
    return (w, _cost(rw)) if _cost(rw) < _cost(r) else (v, _cost(r))


def _line_search(point: Callable[[float], tuple[np.ndarray, float]], cost0: float,
                 step: float) -> tuple[float, np.ndarray | None, float]:
    """Minimise ``point(s)``'s cost over s: try ±step, expand by 2 while it falls (by
    more than :data:`MIN_GAIN`), then halve around the lowest until :data:`LINE_TOL`.
    Returns (s, point or None, cost)."""
    best_s, best_u, best_c = 0.0, None, cost0
    for sign in (1.0, -1.0):
        u, c = point(sign * step)
        if c < best_c - MIN_GAIN:
            best_s, best_u, best_c = sign * step, u, c
            break
    if best_u is None:
        step /= 2
    else:
        while True:
            s = best_s * 2
            u, c = point(s)
            if not c < best_c - MIN_GAIN:
                break
            best_s, best_u, best_c = s, u, c
            step = abs(s)
        step /= 2
    while step >= LINE_TOL:
        for s in (best_s - step, best_s + step):
            u, c = point(s)
            if c < best_c - MIN_GAIN:
                best_s, best_u, best_c = s, u, c
                break
        step /= 2
    return best_s, best_u, best_c


def _tangents(grad: np.ndarray) -> np.ndarray:
    """Orthonormal directions (rows) that leave the guiding residual unchanged (all
    unit directions when the gradient is zero)."""
    norm = float(np.linalg.norm(grad))
    if norm == 0.0:
        return np.eye(grad.size)
    _, _, vt = np.linalg.svd((grad / norm)[None, :])
    return vt[1:]


def valley_search(residual_at: Residuals, u: np.ndarray, guide: int, *,
                  budget: Callable[[], bool]) -> np.ndarray:
    """Match the guiding residual from ``u``, then line-search the cost along the valley
    (with one parameter: along it).

    Parameters
    ----------
    residual_at : callable
        Unit-box point -> residual vector (cached by the caller).
    u : ndarray
        Start in the unit box.
    guide : int
        Index of the guiding residual (the stick-slip frequency error).
    budget : callable
        True while evaluations are left.

    Returns
    -------
    ndarray
        The lowest point found (unit box).
    """
    grad = guide_gradient(residual_at, u, guide)
    u = onto_valley(residual_at, u, guide, grad)
    cost = _cost(residual_at(u))
    step = LINE_STEP
    for _ in range(ROUNDS):
        if not budget():
            break
        moved = False
        for point in _line_points(residual_at, u, guide):
            if not budget():
                break
            _, found, c = _line_search(point, cost, step)
            if found is not None and c < cost:
                u, cost, moved = found, c, True
        if not moved:
            step /= 2
    return u


def _line_points(residual_at: Residuals, u: np.ndarray, guide: int
                 ) -> list[Callable[[float], tuple[np.ndarray, float]]]:
    """The lines of one round through ``u``: along each direction that leaves the guiding
    residual unchanged, each point put back onto the valley; with one parameter, along
    it (the valley is a point, the cost's minimum beside it)."""
    if u.size == 1:
        def along(s: float) -> tuple[np.ndarray, float]:
            point = np.clip(u + s, 0.0, 1.0)
            return point, _cost(residual_at(point))
        return [along]
    grad = guide_gradient(residual_at, u, guide)

    def line(t: np.ndarray) -> Callable[[float], tuple[np.ndarray, float]]:
        def at(s: float) -> tuple[np.ndarray, float]:
            return valley_point(residual_at, np.clip(u + s * t, 0.0, 1.0), guide, grad)
        return at
    return [line(t) for t in _tangents(grad)]
