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

The standard error is the batch-means one: the record is cut into ``n_batches`` equal
batches, the slope is fitted in each (with its own bump), and the standard error is their
standard deviation over ``sqrt(n_batches)``. That is the random-walk model of a chaotic
motion, whose batches are independent estimates; ``N_BATCHES`` of them. On a periodic
orbit the batches' scatter is the fit's truncation error at the batch length, which falls
faster than any power of it, while the whole record's error is smaller still: there
``N_BATCHES_REGULAR`` batches, each a quarter of the record, bound it.

Exponents of one Oseledets space (a complex Floquet pair; the flow direction and a
rigid-body mode) are equal: only the sum of their log stretches is defined, its split
among the Gram-Schmidt vectors wanders with the rotation inside the space.
:func:`tie_degenerate` reports such a group by the mean of its summed stretch.
"""

from __future__ import annotations

import itertools

import numpy as np

#: Batches of the batch-means standard error (random-walk model: chaotic motion).
N_BATCHES = 16
#: Batches on a periodic orbit (bounded oscillation about the line).
N_BATCHES_REGULAR = 4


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


def tie_degenerate(t: np.ndarray, S: np.ndarray, rates: np.ndarray, errors: np.ndarray,
                   tie: float, n_batches: int = N_BATCHES) -> tuple[np.ndarray, np.ndarray]:
    """Groups of exponents closer than ``tie`` (1/s) reported as one of multiplicity m.

    Adjacent exponents (in decreasing order) within ``tie`` of each other form a group;
    each member gets the group's summed stretch fitted and divided by m, and its standard
    error over m. Collapsed (``-inf``) exponents stay alone.

    Parameters
    ----------
    t, S : arrays (m,), (m, k)
        The record fitted by :func:`fit_growth`.
    rates, errors : arrays (k,)
        Its result (1/s).
    tie : float
        Largest difference of two exponents of one group (1/s).

    Returns
    -------
    rates, errors : arrays (k,)
        In the input's order.
    """
    rates, errors = np.array(rates, dtype=float), np.array(errors, dtype=float)
    groups: list[list[int]] = []
    for i in np.argsort(-rates, kind="stable"):
        if groups and np.isfinite(rates[i]) and rates[groups[-1][-1]] - rates[i] <= tie:
            groups[-1].append(int(i))
        else:
            groups.append([int(i)])
    for group in (g for g in groups if len(g) > 1):
        rate, error = fit_growth(t, np.sum(np.asarray(S)[:, group], axis=1)[:, None],
                                 n_batches)
        rates[group], errors[group] = rate[0] / len(group), error[0] / len(group)
    return rates, errors
