"""Dormand–Prince 8(5,3) step, error norm and 7th-order dense output (numba): DOP853.

E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential Equations I*, 2nd
ed., sec. II.10 (Hairer's Fortran code DOP853). The coefficient tables are scipy's
(``scipy.integrate._ivp.dop853_coefficients``, transcribed from that code), used here as
they are; the error norm and the dense output follow scipy's ``DOP853``, so a run takes
the steps ``solve_ivp(method="DOP853")`` takes (a test checks it).

For models whose contacts all use smooth laws (like Rodas5P): an 8th-order step needs
far fewer steps than Dormand–Prince 5(4) at tight tolerances (the error falls as h^8),
which ``method="auto"`` uses at ``rtol <=`` :data:`HIGH_ORDER_RTOL`. The dense output
(three more stages, only on steps that need it) is rewritten in the kernel's form
``y0 + h theta (Q0 + theta Q1 + ... + theta^6 Q6)``, so events, sections and outputs
stay one code path.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.polynomial import polynomial as npoly
from scipy.integrate._ivp import dop853_coefficients as _coefficients

from groanlab._util import kernel_cache
from groanlab.engine.dopri import smooth_field, stage_input

kernel_cache.install()  # before the cache=True kernels below

#: Stages of a step (the 13th, f(t + h, y_new), is the next step's first: FSAL).
STAGES = _coefficients.N_STAGES
#: Stages of a step with its dense output.
STAGES_DENSE = _coefficients.N_STAGES_EXTENDED
#: Where DOP853's stability region meets the negative real axis (h lambda; Dormand-Prince
#: 5(4): 3.31), which scales the stiffness switch of ``method="auto"``.
STABILITY_BOUNDARY = 6.3939
#: ``method="auto"`` uses DOP853 instead of Dormand–Prince 5(4) at this rtol and below:
#: measured on ``wei-4dof`` and a stiff 1-DOF belt (``benchmarks/bench_engine.py``), DOP853
#: reaches a given error faster there; at looser tolerances, the default 1e-8 included,
#: Dormand-Prince does (the friction laws' steep transitions cap the higher order's gain).
HIGH_ORDER_RTOL = 5e-9

_A = np.ascontiguousarray(_coefficients.A, dtype=np.float64)  # (16, 16), extra stages too
_B = np.ascontiguousarray(_coefficients.B, dtype=np.float64)
_E3 = np.ascontiguousarray(_coefficients.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(_coefficients.E5, dtype=np.float64)
_D = np.ascontiguousarray(_coefficients.D, dtype=np.float64)  # (4, 16)


def _power_basis() -> np.ndarray:
    """``T`` (7, 7): monomial coefficients ``theta^j`` of the interpolant's basis ``B_k``.

    scipy's dense output is ``y0 + theta (F0 + (1 - theta)(F1 + theta (F2 + (1 - theta)
    (F3 + theta (F4 + (1 - theta)(F5 + theta F6))))))``, i.e. ``y0 + theta sum_k F_k
    B_k(theta)`` with ``B_k`` the products of the factors in front of ``F_k``.
    """
    t, one_minus_t = np.array([0.0, 1.0]), np.array([1.0, -1.0])
    basis, product = [], np.array([1.0])
    for k in range(_coefficients.INTERPOLATOR_POWER):
        if k > 0:
            product = npoly.polymul(product, one_minus_t if k % 2 == 1 else t)
        basis.append(product)
    T = np.zeros((len(basis), len(basis)))
    for k, b in enumerate(basis):
        T[: b.size, k] = b
    return T


_T = _power_basis()
#: Number of dense-output coefficients per state (the kernel's ``Q`` has this many).
DENSE_TERMS = _T.shape[0]


@numba.njit(cache=True, error_model="numpy", inline="always")
def dop853_step(A, w, h):
    """One step of size ``h`` from ``w.y`` (slope ``w.f0``): ``w.ynew`` and its slope
    ``w.f1``.

    Every contact in mode 0 (smooth laws; the contract of
    :func:`~groanlab.engine.dopri.dopri_step`). ``w.K`` (>= 16, 2n) receives the stages;
    rows 0-12 are used here (row 12 = ``f1``).
    """
    y, f0, K, ynew, f1, R = w.y, w.f0, w.K, w.ynew, w.f1, w.R
    m = y.size
    for i in range(m):
        K[0, i] = f0[i]
    for s in range(1, STAGES):
        stage_input(y, K, _A, s, h, ynew)
        smooth_field(A, ynew, K, s, R)
    for i in range(m):
        acc = 0.0
        for r in range(STAGES):
            acc += _B[r] * K[r, i]
        ynew[i] = y[i] + h * acc
    smooth_field(A, ynew, K, STAGES, R)
    for i in range(m):
        f1[i] = K[STAGES, i]


@numba.njit(cache=True, error_model="numpy", inline="always")
def dop853_error(K, h, y, ynew, rtol, atol):
    """scipy's DOP853 error norm: the 5th-order estimate corrected by the 3rd-order one."""
    m = y.size
    e5 = e3 = 0.0
    for i in range(m):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        a5 = a3 = 0.0
        for r in range(STAGES + 1):
            a5 += _E5[r] * K[r, i]
            a3 += _E3[r] * K[r, i]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * m)


@numba.njit(cache=True, error_model="numpy", inline="always")
def dop853_interpolant(A, w, h):
    """Dense-output coefficients ``w.Q`` (2n, 7) of the last step (three more stages).

    ``w.F`` (>= 7, 2n) and ``w.ytmp`` (2n) are work space; ``w.K`` rows 13-15 receive the
    extra stages.
    """
    K, y, ynew, Q, ytmp, F, R = w.K, w.y, w.ynew, w.Q, w.ytmp, w.F, w.R
    m = y.size
    for s in range(STAGES + 1, STAGES_DENSE):
        stage_input(y, K, _A, s, h, ytmp)
        smooth_field(A, ytmp, K, s, R)
    for i in range(m):
        dy = ynew[i] - y[i]
        F[0, i] = dy
        F[1, i] = h * K[0, i] - dy
        F[2, i] = 2.0 * dy - h * (K[STAGES, i] + K[0, i])
        for d in range(4):
            acc = 0.0
            for r in range(STAGES_DENSE):
                acc += _D[d, r] * K[r, i]
            F[3 + d, i] = h * acc
    for i in range(m):
        for j in range(DENSE_TERMS):
            acc = 0.0
            for k in range(DENSE_TERMS):
                acc += _T[j, k] * F[k, i]
            Q[i, j] = acc / h
