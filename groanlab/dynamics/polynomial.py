"""Characteristic polynomials, Hurwitz determinants and the Liénard–Chipart test, batched.

Every function takes stacks of matrices or coefficient vectors (leading batch axes), so a
stability map over a parameter grid is one call.

The characteristic polynomial is built from the matrix itself, never from its
eigenvalues: each matrix is balanced (a diagonal similarity, :func:`scipy.linalg.matrix_balance`),
time is rescaled by ``s`` (the balanced matrix's infinity norm, an upper bound of the
spectral radius) so that the scaled polynomial's coefficients are O(1), and the
Faddeev–LeVerrier recursion runs on ``A / s``:

    M_0 = 0,  M_k = (A/s) M_{k-1} + c_{k-1} I,  c_k = -tr((A/s) M_k) / k.

The coefficients of ``det(lambda I - A) = a_0 lambda^n + a_1 lambda^(n-1) + ... + a_n`` are
``a_k = c_k s^k`` (``a_0 = 1``).

Hurwitz matrix of ``a_0 .. a_n``: ``H[i, j] = a_(2j - i)`` (1-based, ``a_k = 0`` outside
0..n); ``Delta_k`` is its k-th leading principal minor. For the quartic
``Delta_3 = a_1 a_2 a_3 - a_0 a_3^2 - a_1^2 a_4``.

Liénard–Chipart (Gantmacher, vol. 2, ch. XV §13, first form): with ``a_0 > 0``, all roots
have negative real parts iff ``a_n, a_(n-2), a_(n-4), ... > 0`` and
``Delta_1, Delta_3, Delta_5, ... > 0`` — about half the Hurwitz determinants. Zero roots
(rigid-body modes) make ``a_n = 0``: :func:`strip_zero_roots` factors ``lambda^m`` out
first, and the test is applied to the remaining polynomial (see
:mod:`groanlab.dynamics.stability` for the verdict "marginally stable").
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from groanlab.errors import ParameterError

#: A trailing scaled coefficient is zero (a zero root) when it is below this absolute
#: floor (about 500 machine epsilons: the roundoff of the recursion on O(1) numbers) ...
ZERO_COEFFICIENT_FLOOR = 1e-13
#: ... or when the root it implies, ``|a_k / a_(k-1)|`` in units of the scale ``s``, is
#: below this fraction of the spectral radius.
ZERO_ROOT_RATIO = 1e-9
#: A Hurwitz determinant below this fraction of its Hadamard bound (the product of its
#: rows' norms) is zero to roundoff: a pair of roots on the imaginary axis.
ZERO_DETERMINANT_RATIO = 1e-12


def _balanced(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Balanced copies of a stack of square matrices and their time scales ``s``."""
    flat = A.reshape(-1, *A.shape[-2:])
    out = np.empty_like(flat)
    for i, matrix in enumerate(flat):
        out[i] = scipy.linalg.matrix_balance(matrix, permute=False)[0]
    norms = np.abs(out).sum(axis=-1).max(axis=-1)
    scale = np.where(norms > 0, norms, 1.0)
    return out.reshape(A.shape), scale.reshape(A.shape[:-2])


def characteristic_polynomial(A: np.ndarray, *, scaled: bool = False):
    """Coefficients of ``det(lambda I - A)``, highest power first, for a stack of matrices.

    Parameters
    ----------
    A : array (..., n, n)
        Real state matrices (e.g. the Jacobian of steady sliding, units 1/s).
    scaled : bool
        Also return the time scale ``s`` and the scaled coefficients ``a_k / s^k``.

    Returns
    -------
    coefficients : array (..., n + 1)
        ``a_0 = 1, a_1, ..., a_n``; ``a_k`` has units 1/s^k.
    scaled_coefficients, scale : arrays, only with ``scaled=True``
        ``a_k / s^k`` (dimensionless, O(1)) and ``s`` (1/s).
    """
    A = np.asarray(A, dtype=float)
    if A.ndim < 2 or A.shape[-1] != A.shape[-2]:
        raise ParameterError(f"characteristic_polynomial: expected square matrices, "
                             f"got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ParameterError("characteristic_polynomial: the matrix has NaN or inf entries")
    n = A.shape[-1]
    balanced, scale = _balanced(A)
    As = balanced / scale[..., None, None]
    eye = np.eye(n)
    c = np.zeros((*A.shape[:-2], n + 1))
    c[..., 0] = 1.0
    Mk = np.zeros_like(As)
    for k in range(1, n + 1):
        Mk = As @ Mk + c[..., k - 1, None, None] * eye
        c[..., k] = -np.trace(As @ Mk, axis1=-2, axis2=-1) / k
    powers = scale[..., None] ** np.arange(n + 1)
    coefficients = c * powers
    if scaled:
        return coefficients, c, scale
    return coefficients


def hurwitz_matrix(coefficients: np.ndarray) -> np.ndarray:
    """Hurwitz matrices ``H[i, j] = a_(2j - i)`` (1-based) of polynomials, batched.

    Parameters
    ----------
    coefficients : array (..., n + 1)
        ``a_0 .. a_n``, highest power first.

    Returns
    -------
    array (..., n, n)
    """
    a = np.asarray(coefficients, dtype=float)
    n = a.shape[-1] - 1
    i = np.arange(1, n + 1)[:, None]
    j = np.arange(1, n + 1)[None, :]
    k = 2 * j - i
    valid = (k >= 0) & (k <= n)
    H = np.where(valid, a[..., np.clip(k, 0, n)], 0.0)
    return H


def hurwitz_determinants(coefficients: np.ndarray) -> np.ndarray:
    """Leading principal minors ``Delta_1 .. Delta_n`` of the Hurwitz matrix, batched.

    Parameters
    ----------
    coefficients : array (..., n + 1)
        ``a_0 .. a_n``, highest power first.

    Returns
    -------
    array (..., n)
        ``Delta_k`` for k = 1..n (``Delta_n = a_n Delta_(n-1)``).
    """
    H = hurwitz_matrix(coefficients)
    n = H.shape[-1]
    return np.stack([np.linalg.det(H[..., :k, :k]) for k in range(1, n + 1)], axis=-1)


def hurwitz_determinant_bounds(coefficients: np.ndarray) -> np.ndarray:
    """Hadamard bounds ``prod_i ||row_i||`` of ``Delta_1 .. Delta_n``, batched (>= |Delta_k|)."""
    H = hurwitz_matrix(coefficients)
    n = H.shape[-1]
    return np.stack([np.prod(np.linalg.norm(H[..., :k, :k], axis=-1), axis=-1)
                     for k in range(1, n + 1)], axis=-1)


def strip_zero_roots(scaled_coefficients: np.ndarray, *,
                     floor: float = ZERO_COEFFICIENT_FLOOR,
                     ratio: float = ZERO_ROOT_RATIO) -> tuple[np.ndarray, int]:
    """Factor ``lambda^m`` out of one polynomial whose trailing coefficients vanish.

    Parameters
    ----------
    scaled_coefficients : array (n + 1,)
        Scaled coefficients (O(1), see :func:`characteristic_polynomial`).
    floor, ratio : float
        A trailing coefficient counts as zero when ``|a_k| <= floor`` or
        ``|a_k| <= ratio * |a_(k-1)|`` (a root below ``ratio`` times the scale ``s``).

    Returns
    -------
    reduced : array (n - m + 1,)
        Coefficients of the polynomial divided by ``lambda^m``.
    m : int
        Number of zero roots factored out.
    """
    a = np.asarray(scaled_coefficients, dtype=float)
    n = a.shape[-1] - 1
    m = 0
    while m < n and (abs(a[n - m]) <= floor or abs(a[n - m]) <= ratio * abs(a[n - m - 1])):
        m += 1
    return a[: n + 1 - m], m


def lienard_chipart(coefficients: np.ndarray) -> dict[str, np.ndarray]:
    """The Liénard–Chipart conditions of polynomials (first form), batched.

    Parameters
    ----------
    coefficients : array (..., n + 1)
        ``a_0 .. a_n``, highest power first, ``a_0 > 0`` expected.

    Returns
    -------
    dict
        Condition name -> value array (...): ``"a0"``, then ``"a<n>"``, ``"a<n-2>"``, ...
        and ``"H1"``, ``"H3"``, ... (Hurwitz determinants). Stability iff every value is
        positive; see :func:`is_hurwitz`.
    """
    a = np.asarray(coefficients, dtype=float)
    n = a.shape[-1] - 1
    conditions = {"a0": a[..., 0]}
    for k in range(n, 0, -2):
        conditions[f"a{k}"] = a[..., k]
    if n >= 1:
        dets = hurwitz_determinants(a)
        for k in range(1, n + 1, 2):
            conditions[f"H{k}"] = dets[..., k - 1]
    return conditions


def is_hurwitz(coefficients: np.ndarray) -> np.ndarray:
    """True where every root of the polynomial has a negative real part (Liénard–Chipart).

    Parameters
    ----------
    coefficients : array (..., n + 1)
        ``a_0 .. a_n``; pass scaled coefficients for badly scaled polynomials (the verdict
        is invariant under ``lambda -> s lambda``, s > 0).

    Returns
    -------
    bool array (...)
        A Hurwitz determinant that is zero to roundoff (below
        :data:`ZERO_DETERMINANT_RATIO` of its Hadamard bound) does not pass: roots on
        the imaginary axis are not in the open left half-plane.
    """
    conditions = lienard_chipart(coefficients)
    passed = np.logical_and.reduce([value > 0 for value in conditions.values()])
    a = np.asarray(coefficients, dtype=float)
    n = a.shape[-1] - 1
    if n < 1:
        return passed
    bounds = hurwitz_determinant_bounds(a)
    for k in range(1, n + 1, 2):
        passed &= conditions[f"H{k}"] > ZERO_DETERMINANT_RATIO * bounds[..., k - 1]
    return passed
