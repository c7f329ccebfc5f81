"""Growth rates fitted to accumulated log stretches, with batch-means standard errors.

For one tangent direction the QR re-orthonormalisations give the accumulated log
stretch ``S(t_j) = sum log |R_ii|`` on a time grid. The exponent is the slope of ``S``
against ``t`` fitted by weighted least squares, the weights a smooth bump
``w(u) = exp(-1 / (u (1 - u)))`` over the record (``u`` from 0 to 1), not ``S(T) / T``.
For a regular motion ``S`` is the line plus a bounded (periodic or quasi-periodic)
oscillation: the ratio carries it as ``O(1/T)``, an unweighted fit as ``O(1/T^2)``, the
bump-weighted fit faster than any power of ``1/T`` (the weighted Birkhoff average of
Das & Yorke 2018, "Super convergence of ergodic averages for quasiperiodic orbits",
Nonlinearity 31, 491). For a chaotic motion, whose ``S`` wanders like a random walk
about ``lambda t``, it converges like ``1/sqrt(T)`` as any average does.

The standard error is the batch-means one: the record is cut into ``N_BATCHES`` equal
batches, the slope is fitted in each (with its own bump), and the standard error is their
standard deviation over ``sqrt(N_BATCHES)``.
"""

from __future__ import annotations

import itertools

import numpy as np

#: Batches of the batch-means standard error.
N_BATCHES = 16


def bump_weights(t: np.ndarray) -> np.ndarray:
    """``exp(-1 / (u (1 - u)))`` of the record's normalised time ``u`` (0 at both ends)."""
    t = np.asarray(t, dtype=float)
    span = float(t[-1] - t[0]) if t.size > 1 else 0.0
    if span <= 0:
        return np.ones(t.size)
    u = (t - t[0]) / span
    inner = (u > 0) & (u < 1)
    w = np.zeros(t.size)
    w[inner] = np.exp(-1.0 / (u[inner] * (1.0 - u[inner])))
    return w


def slopes(t: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Bump-weighted least-squares slopes of every column of ``S`` (m, k) against ``t`` (m,).

    Columns with a non-finite entry get ``-inf``; fewer than three points, NaN.
    """
    t = np.asarray(t, dtype=float)
    S = np.asarray(S, dtype=float)
    w = bump_weights(t)
    if np.count_nonzero(w) < 2:
        return np.full(S.shape[1], np.nan)
    w = w / w.sum()
    tc = t - w @ t
    denom = float(w @ tc**2)
    if denom <= 0:
        return np.full(S.shape[1], np.nan)
    finite = np.all(np.isfinite(S), axis=0)
    out = np.full(S.shape[1], -np.inf)
    Sf = S[:, finite]
    out[finite] = (w * tc) @ (Sf - w @ Sf) / denom
    return out


def fit_growth(t: np.ndarray, S: np.ndarray, n_batches: int = N_BATCHES
               ) -> tuple[np.ndarray, np.ndarray]:
    """Growth rates and their standard errors (1/s) from ``S`` (m, k) on the grid ``t``.

    Columns with a non-finite entry (a collapsed direction) get ``-inf`` and an error 0;
    fewer than ``4 n_batches`` rows give infinite errors.

    Returns
    -------
    rates, errors : arrays (k,)
    """
    t = np.asarray(t, dtype=float)
    S = np.atleast_2d(np.asarray(S, dtype=float))
    rates = slopes(t, S)
    if len(t) < 4 * n_batches:
        return rates, np.full(S.shape[1], np.inf)
    edges = np.linspace(0, len(t), n_batches + 1).astype(int)
    batch = np.array([slopes(t[a:b], S[a:b]) for a, b in itertools.pairwise(edges)])
    errors = np.where(np.isfinite(rates),
                      np.std(np.where(np.isfinite(batch), batch, 0.0), axis=0, ddof=1)
                      / np.sqrt(n_batches), 0.0)
    return rates, errors
