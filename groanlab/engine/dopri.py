"""Dormand–Prince 5(4) step, error norm and 4th-order dense output (numba).

Coefficients: J. R. Dormand, P. J. Prince, J. Comput. Appl. Math. 6 (1980) 19-26; the
dense output is Shampine's continuous extension as used by scipy's ``RK45``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from groanlab._util import kernel_cache
from groanlab.engine.contacts import accel, rel_vel
from groanlab.models.friction import mu_and_slope, mu_scalar

kernel_cache.install()  # before the cache=True kernels below

#: Where the stability region of Dormand-Prince 5(4) meets the negative real axis (h lambda).
STABILITY_BOUNDARY = 3.3068

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.array([
    [0, 0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]])
_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])


@numba.njit(cache=True, error_model="numpy", inline="always")
def stage_input(y, K, A, s, h, out):
    """``out = y + h sum_{r < s} A[s, r] K[r]``: where an explicit method's stage ``s`` is
    evaluated (``A`` its tableau; the newest stage is added last, so the sum of the older
    ones is ready before it)."""
    for i in range(y.size):
        acc = 0.0
        for r in range(s):
            acc += A[s, r] * K[r, i]
        out[i] = y[i] + h * acc


@numba.njit(cache=True, error_model="numpy", inline="always")
def dopri_step(A, w, h, smooth):
    """One step of size ``h`` from ``w.y`` (slope ``w.f0``): ``w.ynew``, error ``w.err``,
    slope ``w.f1``; ``w.K`` (7, 2n) receives the stages (for :func:`interpolant`).

    ``A`` the model (:class:`~groanlab.engine.arrays.ModelArrays`), ``w`` the kernel's
    work arrays (:class:`~groanlab.engine.work.Work`). ``smooth`` a literal: True for a
    model whose contacts all use smooth laws (every mode 0: :func:`smooth_field`, no mode
    tests, no stick forces), False for the switch model (:func:`accel` in ``w.mode``).
    """
    y, K, ynew = w.y, w.K, w.ynew
    m = y.size
    n = m // 2
    for i in range(m):
        K[0, i] = w.f0[i]
    for s in range(1, 7):
        stage_input(y, K, _A, s, h, ynew)
        if smooth:
            smooth_field(A, ynew, K, s, w.R)
        else:
            accel(A, ynew, w.mode, w.acc, w.R, w.gain)
            for i in range(n):
                K[s, i] = ynew[n + i]
                K[s, n + i] = w.acc[i]
    for i in range(m):
        e = 0.0
        for s in range(7):
            e += _E[s] * K[s, i]
        w.err[i] = h * e
        w.f1[i] = K[6, i]


@numba.njit(cache=True, error_model="numpy")
def switch_step(A, w, h):
    """:func:`dopri_step` of the switch model, called (not inlined): its stages hold
    mode tests and stick forces, and the kernel keeps only the smooth path inline."""
    dopri_step(A, w, h, False)


@numba.njit(cache=True, error_model="numpy", inline="always")
def smooth_field(A, z, K, s, R):
    """Row ``s`` of ``K`` = ``[q', q'']`` at ``z`` with every contact on its smooth law.

    The contacts' friction coefficients ``mu_j`` go to ``R``, and their accelerations are
    ``A.MiBN R`` (``MiBN = M^-1 B diag(N)``): one product less in the chain of dependent
    operations that is a stage.
    """
    coef = A.coef
    for j in range(R.size):
        vr = rel_vel(A, z, j)
        R[j] = mu_scalar(A.law[j], coef[j, 0], coef[j, 1], coef[j, 2], coef[j, 3], vr)
    field_of_coefficients(A, z, K, s, R)


@numba.njit(cache=True, error_model="numpy", inline="always")
def smooth_field_slope(A, z, K, s, R, S):
    """:func:`smooth_field`, and each contact's slope ``S_j = mu_j'(v_rel)`` at ``z`` (s/m
    or s/rad), from the same exponentials."""
    coef = A.coef
    for j in range(R.size):
        vr = rel_vel(A, z, j)
        mu, dmu = mu_and_slope(A.law[j], coef[j, 0], coef[j, 1], coef[j, 2], coef[j, 3], vr)
        R[j] = mu
        S[j] = dmu
    field_of_coefficients(A, z, K, s, R)


@numba.njit(cache=True, error_model="numpy", inline="always")
def field_of_coefficients(A, z, K, s, R):
    """Row ``s`` of ``K`` = ``[q', q'']`` at ``z``, the contacts adding ``A.MiBN R`` (``R``
    their friction coefficients)."""
    field_of_size(A, z, K, s, R, z.size // 2)


@numba.njit(cache=True, error_model="numpy", inline="always")
def field_of_size(A, z, K, s, R, n):
    """:func:`field_of_coefficients` of a model of ``n`` DOF (``n`` a constant where the
    caller passes one: loops of constant trip count; ``bench_engine.py --kernels-only``
    measures what that gains on the shape-generic kernel's arrays)."""
    for i in range(n):
        a = A.a0[i]
        for k in range(n):
            a -= A.MiK[i, k] * z[k] + A.MiC[i, k] * z[n + k]
        for j in range(R.size):
            a += A.MiBN[i, j] * R[j]
        K[s, i] = z[n + i]
        K[s, n + i] = a


@numba.njit(cache=True, error_model="numpy", inline="always")
def error_norm(err, y, ynew, rtol, atol):
    """RMS of ``err / (atol + rtol max(|y|, |ynew|))``."""
    total = 0.0
    for i in range(y.size):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        total += (err[i] / sc) ** 2
    return math.sqrt(total / y.size)


@numba.njit(cache=True, error_model="numpy", inline="always")
def interpolant(K, Q):
    """Dense-output coefficients ``Q = K^T P`` of the last step (columns 0-3; the higher
    ones, used by DOP853's 7th-order output, are set to zero)."""
    for i in range(Q.shape[0]):
        for j in range(4):
            acc = 0.0
            for s in range(7):
                acc += K[s, i] * _P[s, j]
            Q[i, j] = acc
        for j in range(4, Q.shape[1]):
            Q[i, j] = 0.0


@numba.njit(cache=True, error_model="numpy", inline="always")
def dense(y0, Q, h, theta, out):
    """State ``y0 + h theta (Q0 + theta Q1 + ...)`` at ``t0 + theta h`` on the last step's
    dense output (Horner over the columns of ``Q``: 4th order, or DOP853's 7th)."""
    last = Q.shape[1] - 1
    for i in range(y0.size):
        p = Q[i, last]
        for j in range(last - 1, -1, -1):
            p = p * theta + Q[i, j]
        out[i] = y0[i] + h * theta * p


@numba.njit(cache=True, error_model="numpy", inline="always")
def stiffness_ratio(K):
    """``h rho`` of the last step: Hairer's estimate of the stiffness met (DOPRI5's ``iasti``).

    ``rho = |f(y7) - f(y6)| / |y7 - y6|`` from the last two stages, both at ``t + h``
    (E. Hairer, G. Wanner, *Solving ODEs II*, sec. IV.2): about the largest eigenvalue
    magnitude the step has met; ``h rho`` near the stability boundary (3.3) means the
    step is limited by stability, not by accuracy.
    """
    num = den = 0.0
    for i in range(K.shape[1]):
        d = K[6, i] - K[5, i]
        num += d * d
        dy = 0.0
        for s in range(6):
            dy += (_A[6, s] - _A[5, s]) * K[s, i]
        den += dy * dy
    if den == 0.0:
        return 0.0
    return math.sqrt(num / den)
