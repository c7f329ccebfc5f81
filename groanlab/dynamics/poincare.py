"""Poincaré sections of sampled trajectories and the period of a sequence of section points.

- :func:`hyperplane_crossings`: points where a sampled trajectory crosses
  ``normal . x = offset`` in a given direction, located by linear (or, with
  derivatives, cubic Hermite) interpolation between samples.
- :func:`local_maxima`: local maxima of one channel above a level, refined by a parabola
  through the three samples around each.
- :func:`classify_period`: the smallest ``n`` such that the section points repeat with
  period ``n`` — a period-n orbit, any ``n`` (period-3 windows included) — or
  aperiodic.

Period test: with points ``X`` (m, d), each coordinate gets a tolerance
``tol_j = max(rtol * spread_j, atol_j)`` (``spread_j`` = peak-to-peak of coordinate j over
the points, ``atol_j = max(floor * max(scale_j, max |X_j|), atol)``). Period ``n`` holds when
``|X[i + n, j] - X[i, j]| <= tol_j`` for every i and j; ``n`` is searched from 1 up to
``max_period`` and needs at least ``min_cycles`` full repetitions observed. A spread at
the ``atol`` level is period 1 (a fixed point of the section map). The number of
distinct points in a period (clustered with the same tolerance) is reported too; a
period-n orbit that is really a period-m one seen n/m times never occurs because the
smallest ``n`` wins.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.signal

from groanlab.errors import ParameterError

#: Default relative tolerance of the period test (fraction of the points' spread).
PERIOD_RTOL = 1e-3
#: Default absolute floor of the tolerance (fraction of the points' magnitude): the
#: integrator and event location leave section points scattered by ~1e-7 relative.
PERIOD_FLOOR = 1e-5


@dataclass(frozen=True)
class PeriodVerdict:
    """The period of a sequence of section points.

    Attributes
    ----------
    period : int or None
        Smallest n with ``X[i + n] == X[i]`` within tolerance; None if none up to
        ``max_period`` (aperiodic: chaotic, quasi-periodic or not settled).
    n_points : int
        Number of section points examined.
    max_period_checked : int
        Largest n that was testable with ``min_cycles`` repetitions.
    tolerance : array
        Per-coordinate tolerance used.
    """

    period: int | None
    n_points: int
    max_period_checked: int
    tolerance: np.ndarray

    @property
    def aperiodic(self) -> bool:
        """True when no period was found."""
        return self.period is None

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the attributes by name and ``aperiodic`` (``tolerance`` a list)."""
        return {"period": self.period, "aperiodic": self.aperiodic, "n_points": self.n_points,
                "max_period_checked": self.max_period_checked,
                "tolerance": np.asarray(self.tolerance, dtype=float).tolist()}


def _as_points(points) -> np.ndarray:
    X = np.asarray(points, dtype=float)
    if X.ndim == 1:
        X = X[:, None]
    if X.ndim != 2:
        raise ParameterError(f"section points must be (m,) or (m, d), got shape {X.shape}")
    return X[np.all(np.isfinite(X), axis=1)]


def classify_period(points, *, rtol: float = PERIOD_RTOL, floor: float = PERIOD_FLOOR,
                    atol: float = 0.0, scale=None, max_period: int = 64,
                    min_cycles: int = 3) -> PeriodVerdict:
    """Period of a sequence of Poincaré-section points (see the module docstring).

    Parameters
    ----------
    points : array (m,) or (m, d)
        Section points in time order (non-finite rows are dropped).
    rtol : float
        Tolerance as a fraction of each coordinate's spread over the points.
    floor : float
        Absolute tolerance as a fraction of each coordinate's magnitude.
    atol : float
        Absolute tolerance (units of the points), e.g. for a coordinate that is zero on
        the section by construction and carries only integration noise.
    scale : array (d,), optional
        Typical magnitude per coordinate (e.g. the trajectory's RMS), for the floor.
    max_period : int
        Largest period searched.
    min_cycles : int
        Full repetitions that must be observed for a period to count (>= 2).

    Returns
    -------
    PeriodVerdict
    """
    if rtol <= 0 or floor < 0 or max_period < 1 or min_cycles < 2:
        raise ParameterError("classify_period: rtol > 0, floor >= 0, max_period >= 1 and "
                             "min_cycles >= 2 are required")
    X = _as_points(points)
    m = len(X)
    magnitude = np.max(np.abs(X), axis=0) if m else np.zeros(X.shape[1])
    if scale is not None:
        magnitude = np.maximum(magnitude, np.abs(np.asarray(scale, dtype=float)))
    spread = np.ptp(X, axis=0) if m else np.zeros(X.shape[1])
    tol = np.maximum(np.maximum(rtol * spread, floor * magnitude), atol)
    tol = np.where(tol > 0, tol, np.finfo(float).tiny)
    testable = min(max_period, m // min_cycles)
    for n in range(1, testable + 1):
        if np.all(np.abs(X[n:] - X[:-n]) <= tol):
            return PeriodVerdict(n, m, testable, tol)
    return PeriodVerdict(None, m, testable, tol)


def distinct_points(points, tolerance) -> np.ndarray:
    """Representatives of the clusters of ``points`` (greedy, per-coordinate tolerance)."""
    X = _as_points(points)
    tol = np.asarray(tolerance, dtype=float)
    reps: list[np.ndarray] = []
    for x in X:
        if not any(np.all(np.abs(x - r) <= tol) for r in reps):
            reps.append(x)
    return np.array(reps).reshape(-1, X.shape[1])


def hyperplane_crossings(t, X, *, normal, offset: float = 0.0, direction: int = 1,
                         dXdt=None) -> tuple[np.ndarray, np.ndarray]:
    """Crossings of a sampled trajectory through ``normal . x = offset``.

    Parameters
    ----------
    t : array (m,)
        Sample times (s), increasing.
    X : array (m, d)
        States at the samples.
    normal : array (d,)
        Hyperplane normal.
    offset : float
        Hyperplane offset.
    direction : {1, -1, 0}
        +1: ``normal . x`` increasing through ``offset``; -1: decreasing; 0: both.
    dXdt : array (m, d), optional
        Derivatives at the samples: cubic Hermite location instead of linear.

    Returns
    -------
    times : array (k,)
        Crossing times (s).
    points : array (k, d)
        States at the crossings.
    """
    t = np.asarray(t, dtype=float)
    X = np.atleast_2d(np.asarray(X, dtype=float))
    normal = np.asarray(normal, dtype=float)
    if X.shape[0] != t.size or normal.shape != (X.shape[1],):
        raise ParameterError(f"hyperplane_crossings: t {t.shape}, X {X.shape} and normal "
                             f"{normal.shape} do not fit")
    if direction not in (-1, 0, 1):
        raise ParameterError(f"section direction must be +1, -1 or 0, got {direction}")
    g = X @ normal - offset
    before, after = g[:-1], g[1:]
    up = (before < 0) & (after >= 0)
    down = (before > 0) & (after <= 0)
    hit = up if direction == 1 else down if direction == -1 else (up | down)
    i = np.nonzero(hit)[0]
    theta = before[i] / (before[i] - after[i])
    h = (t[i + 1] - t[i])[:, None]
    if dXdt is None:
        points = X[i] + theta[:, None] * (X[i + 1] - X[i])
    else:
        D = np.asarray(dXdt, dtype=float)
        theta = _hermite_root(g, D @ normal, t, i, theta)
        points = _hermite(X[i], X[i + 1], D[i], D[i + 1], h, theta[:, None])
    return t[i] + theta * h[:, 0], points


def _hermite(x0, x1, d0, d1, h, s):
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * x0 + h10 * h * d0 + h01 * x1 + h11 * h * d1


def _hermite_root(g, dg, t, i, theta):
    """Newton iterations on the cubic Hermite interpolant of g, kept inside [0, 1]."""
    h = t[i + 1] - t[i]
    for _ in range(8):
        s = theta
        value = _hermite(g[i], g[i + 1], dg[i], dg[i + 1], h, s)
        slope = ((6 * s**2 - 6 * s) * g[i] + (3 * s**2 - 4 * s + 1) * h * dg[i]
                 + (-6 * s**2 + 6 * s) * g[i + 1] + (3 * s**2 - 2 * s) * h * dg[i + 1])
        step = np.where(slope != 0, value / np.where(slope != 0, slope, 1), 0.0)
        theta = np.clip(s - step, 0.0, 1.0)
    return theta


def local_maxima(t, x, *, level: float = -np.inf,
                 prominence: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Local maxima of a sampled channel above ``level``, refined by a parabola.

    Parameters
    ----------
    t : array (m,)
        Uniformly or non-uniformly spaced sample times (s).
    x : array (m,)
        The channel.
    level : float
        Only maxima with a value above it.
    prominence : float
        Only maxima that rise at least this much above the lower of the two minima
        that separate them from higher samples (:func:`scipy.signal.find_peaks`;
        units of ``x``): round-off ripples on a flat stretch (a stuck contact) are not
        maxima.

    Returns
    -------
    times, values : arrays (k,)
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.shape != x.shape or t.ndim != 1:
        raise ParameterError(f"local_maxima: t {t.shape} and x {x.shape} must be equal 1-D")
    if x.size < 3:
        return np.zeros(0), np.zeros(0)
    i = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[0] + 1
    if prominence > 0 and i.size:
        i = scipy.signal.find_peaks(x, prominence=prominence)[0]
    a, b, c = x[i - 1], x[i], x[i + 1]
    denom = a - 2 * b + c
    shift = np.where(denom != 0, 0.5 * (a - c) / np.where(denom != 0, denom, 1), 0.0)
    shift = np.clip(shift, -0.5, 0.5)
    values = b - 0.25 * (a - c) * shift
    left, right = t[i] - t[i - 1], t[i + 1] - t[i]
    times = t[i] + shift * np.where(shift >= 0, right, left)
    keep = values > level
    return times[keep], values[keep]
