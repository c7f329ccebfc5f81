"""Growth rates fitted to accumulated log stretches, with batch-means standard errors.

For one tangent direction the QR re-orthonormalisations give the accumulated log
stretch ``S(t_j) = sum log |R_ii|`` on a time grid. The exponent is the least-squares
slope of ``S`` against ``t`` (not ``S(T) / T``: a bounded oscillation of ``S``, as in a
lightly damped or non-normal linearisation, biases the ratio by ``O(1/T)`` and the
slope by ``O(1/T^2)``). Its standard error is the batch-means one: the record is cut
into ``N_BATCHES`` equal batches, the slope is fitted in each, and the standard error is
their standard deviation over ``sqrt(N_BATCHES)`` (for a chaotic stretch rate, whose
``S`` wanders like a random walk about ``lambda t``, this estimates the slope's
scatter; for a regular one it is an upper bound).
"""

from __future__ import annotations

import itertools

import numpy as np

#: Batches of the batch-means standard error.
N_BATCHES = 16


def slopes(t: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Least-squares slopes of every column of ``S`` (m, k) against ``t`` (m,)."""
    t = np.asarray(t, dtype=float)
    tc = t - t.mean()
    denom = float(tc @ tc)
    if denom <= 0:
        return np.full(S.shape[1], np.nan)
    S = np.asarray(S, dtype=float)
    finite = np.all(np.isfinite(S), axis=0)
    out = np.full(S.shape[1], -np.inf)
    out[finite] = tc @ (S[:, finite] - S[:, finite].mean(axis=0)) / denom
    return out


def fit_growth(t: np.ndarray, S: np.ndarray, n_batches: int = N_BATCHES
               ) -> tuple[np.ndarray, np.ndarray]:
    """Growth rates and their standard errors (1/s) from ``S`` (m, k) on the grid ``t``.

    Columns with a non-finite entry (a collapsed direction) get ``-inf`` and an error 0.

    Returns
    -------
    rates, errors : arrays (k,)
    """
    t = np.asarray(t, dtype=float)
    S = np.atleast_2d(np.asarray(S, dtype=float))
    rates = slopes(t, S)
    if len(t) < 2 * n_batches:
        return rates, np.full(S.shape[1], np.inf)
    edges = np.linspace(0, len(t), n_batches + 1).astype(int)
    batch = np.array([slopes(t[a:b], S[a:b]) for a, b in itertools.pairwise(edges)])
    errors = np.where(np.isfinite(rates),
                      np.std(np.where(np.isfinite(batch), batch, 0.0), axis=0, ddof=1)
                      / np.sqrt(n_batches), 0.0)
    return rates, errors
