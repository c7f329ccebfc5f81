"""Rodas5P: a stiffly accurate, L-stable Rosenbrock 5(4) step with a 4th-order dense output.

For models whose contacts all use smooth laws (``tanh-exp``, ``linear``): their steep
friction slope around ``v_rel = 0`` (``N mu'(0) / m`` of 1e4-1e5 1/s) makes an explicit
method stability-bound during the stick phases, where a Rosenbrock method steps at the
accuracy the tolerance asks for. The engine's kernel uses this step instead of
Dormand-Prince for such models (``method="auto"``, see :mod:`groanlab.engine.simulate`).

Method: G. Steinebach, "Construction of Rosenbrock-Wanner method Rodas5P and numerical
benchmarks within the Julia Differential Equations package", BIT Numer. Math. 63 (2023)
27; the coefficients are the paper's, in the transformed form of E. Hairer, G. Wanner,
*Solving ODEs II*, sec. IV.7 (no matrix-vector products with the Jacobian)::

    (I / (h gamma) - J) k_i = f(y0 + sum_j a_ij k_j) + sum_j (c_ij / h) k_j,  i = 1..8
    y1 = y0 + sum_j a_8j k_j + k_8             (stiffly accurate; error estimate k_8)
    y(theta) = (1 - theta) y0 + theta [y1 + (1 - theta)(D1 + theta (D2 + theta D3))],
    D_r = sum_i h_ri k_i.

The model is autonomous (constant drives), so the time-derivative terms vanish. The
Jacobian is exact (:func:`groanlab.models.friction.dmu_scalar`), as a Rosenbrock method
needs for its order. For the second-order structure ``z = [q, v]``,
``J = [[0, I], [-M^-1 K, Jv]]`` with ``Jv = -M^-1 C + sum_j N_j mu_j' M^-1 B_j w_j^T``,
each 2n x 2n stage system is reduced to one n x n system::

    (I - g Jv + g^2 M^-1 K) k_v = g (r_v - g M^-1 K r_q),   k_q = g (r_q + k_v),   g = h gamma

(factored divided by g: ``(I / g - Jv + g M^-1 K) k_v = r_v - g M^-1 K r_q``), so one LU
of an n x n matrix per step serves all eight stages.
"""

from __future__ import annotations

import numba
import numpy as np

from groanlab._util import kernel_cache
from groanlab.engine.contacts import rel_vel
from groanlab.engine.dopri import smooth_field, smooth_field_slope
from groanlab.models.friction import dmu_scalar

kernel_cache.install()  # before the cache=True kernels below

#: Stages of the method.
STAGES = 8
_GAMMA = 0.21193756319429014
_A = np.array([
    [0, 0, 0, 0, 0, 0, 0],
    [3.0, 0, 0, 0, 0, 0, 0],
    [2.849394379747939, 0.45842242204463923, 0, 0, 0, 0, 0],
    [-6.954028509809101, 2.489845061869568, -10.358996098473584, 0, 0, 0, 0],
    [2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641,
     0, 0, 0],
    [-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
     0.030198172008377946, 0, 0],
    [-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
     0.030198172008377946, 1.0, 0],
    [-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
     0.030198172008377946, 1.0, 1.0]])
_C = np.array([
    [0, 0, 0, 0, 0, 0, 0],
    [-14.155112264123755, 0, 0, 0, 0, 0, 0],
    [-17.97296035885952, -2.859693295451294, 0, 0, 0, 0, 0],
    [147.12150275711716, -1.41221402718213, 71.68940251302358, 0, 0, 0, 0],
    [165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306,
     0, 0, 0],
    [24.854864614690072, -3.0009227002832186, 47.4931110020768, 5.5814197821558125,
     -0.6610691825249471, 0, 0],
    [30.91273214028599, -3.1208243349937974, 77.79954646070892, 34.28646028294783,
     -19.097331116725623, -28.087943162872662, 0],
    [37.80277123390563, -3.2571969029072276, 112.26918849496327, 66.9347231244047,
     -40.06618937091002, -54.66780262877968, -9.48861652309627]])
_H = np.array([
    [25.948786856663858, -2.5579724845846235, 10.433815404888879, -2.3679251022685204,
     0.524948541321073, 1.1241088310450404, 0.4272876194431874, -0.17202221070155493],
    [-9.91568850695171, -0.9689944594115154, 3.0438037242978453, -24.495224566215796,
     20.176138334709044, 15.98066361424651, -6.789040303419874, -6.710236069923372],
    [11.419903575922262, 2.8879645146136994, 72.92137995996029, 80.12511834622643,
     -52.072871366152654, -59.78993625266729, -0.15582684282751913, 4.883087185713722]])


@numba.njit(cache=True, error_model="numpy", inline="always")
def _factor(G, piv):
    """LU with partial pivoting of ``G`` (n x n) in place; ``piv`` the row swaps.

    The diagonal holds the reciprocals of U's pivots, so that each of the eight solves
    per step multiplies instead of dividing. Returns False if ``G`` is singular (a zero
    pivot).
    """
    n = G.shape[0]
    for k in range(n):
        p = k
        big = abs(G[k, k])
        for i in range(k + 1, n):
            if abs(G[i, k]) > big:
                p, big = i, abs(G[i, k])
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                G[k, j], G[p, j] = G[p, j], G[k, j]
        inv = 1.0 / G[k, k]
        for i in range(k + 1, n):
            G[i, k] *= inv
            lik = G[i, k]
            for j in range(k + 1, n):
                G[i, j] -= lik * G[k, j]
        G[k, k] = inv
    return True


@numba.njit(cache=True, error_model="numpy", inline="always")
def _solve(G, piv, b):
    """Solve ``LU x = b`` in place on ``b`` (the factors and reciprocal pivots of
    :func:`_factor`)."""
    n = G.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= G[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= G[i, j] * b[j]
        b[i] = s * G[i, i]  # the pivot's reciprocal (see _factor)


@numba.njit(cache=True, error_model="numpy", inline="always")
def rodas_step(A, w, h):
    """One Rodas5P step of size ``h`` from ``w.y`` (slope ``w.f0``): ``w.ynew``, ``w.err``,
    ``w.f1``.

    Same contract as :func:`groanlab.engine.dopri.dopri_step` with ``smooth`` (every
    contact on its smooth law). ``w.S`` (nc) holds the laws' slopes at ``y``
    (:func:`contact_slopes`; the Jacobian); ``w.S1`` receives them at ``ynew`` (from the
    evaluation of ``f1``: the next step's, shared exponentials). ``w.K`` (8, 2n) receives
    the stage increments (for :func:`rodas_interpolant`); ``w.F``, ``w.G`` (n, n),
    ``w.piv``, ``w.ytmp``, ``w.bv`` and ``w.R`` are work space. Returns False if the stage
    matrix is singular (the caller then shrinks the step).
    """
    y, f0, S, K, F, G, piv, u, bv, ynew, err, f1, S1, R = (
        w.y, w.f0, w.S, w.K, w.F, w.G, w.piv, w.ytmp, w.bv, w.ynew, w.err, w.f1, w.S1, w.R)
    MiK, MiC, MiBN, W = A.MiK, A.MiC, A.MiBN, A.W
    m = y.size  # sizes from the work arrays: constants in a shape-specialised kernel
    n = m // 2
    nc = R.size
    g = h * _GAMMA
    inv_h = 1.0 / h
    # G = I / g - Jv + g MiK, with Jv = -MiC + sum_j S_j MiBN_j w_j^T at y: the reduced
    # stage matrix over g, so that each stage solves for k_v directly (one product less
    # on the chain of dependent operations that is a stage)
    for i in range(n):
        for k in range(n):
            G[i, k] = MiC[i, k] + g * MiK[i, k]
        G[i, i] += 1.0 / g
    for j in range(nc):
        for i in range(n):
            gb = S[j] * MiBN[i, j]
            for k in range(n):
                G[i, k] -= gb * W[j, k]
    if not _factor(G, piv):
        return False
    for i in range(m):
        F[0, i] = f0[i]
    for s in range(STAGES):
        if s > 0:
            for i in range(m):
                acc = y[i]
                for r in range(s):
                    acc += _A[s, r] * K[r, i]
                u[i] = acc
            smooth_field(A, u, F, s, R)
        # right-hand side r = f(u) + sum_r C[s, r] / h k_r, then the reduced solve
        for i in range(m):
            acc = 0.0
            for r in range(s):
                acc += _C[s, r] * K[r, i]
            u[i] = F[s, i] + acc * inv_h
        for i in range(n):
            acc = u[n + i]
            for k in range(n):
                acc -= g * MiK[i, k] * u[k]
            bv[i] = acc
        _solve(G, piv, bv)
        for i in range(n):
            K[s, n + i] = bv[i]
            K[s, i] = g * (u[i] + bv[i])
    last = STAGES - 1
    for i in range(m):
        acc = y[i]
        for r in range(last):
            acc += _A[last, r] * K[r, i]
        ynew[i] = acc + K[last, i]
        err[i] = K[last, i]
    smooth_field_slope(A, ynew, F, 0, R, S1)
    for i in range(m):
        f1[i] = F[0, i]
    return True


@numba.njit(cache=True, error_model="numpy", inline="always")
def contact_slopes(A, y, S):
    """``S_j = mu_j'(v_rel_j)`` at ``y`` (s/m or s/rad): with ``A.MiBN``, the friction part
    of the Jacobian."""
    coef = A.coef
    for j in range(S.size):
        vr = rel_vel(A, y, j)
        S[j] = dmu_scalar(A.law[j], coef[j, 0], coef[j, 1], coef[j, 2], coef[j, 3], vr)


@numba.njit(cache=True, error_model="numpy", inline="always")
def rodas_interpolant(K, y, ynew, h, Q):
    """Dense output of the last step as ``Q`` (2n, 4), in :func:`~groanlab.engine.dopri.dense` form.

    ``y(theta) = y0 + h theta (Q0 + theta Q1 + theta^2 Q2 + theta^3 Q3)`` equals Rodas5P's
    ``(1 - theta) y0 + theta [y1 + (1 - theta)(D1 + theta (D2 + theta D3))]``.
    """
    for i in range(y.size):
        d1 = d2 = d3 = 0.0
        for s in range(STAGES):
            d1 += _H[0, s] * K[s, i]
            d2 += _H[1, s] * K[s, i]
            d3 += _H[2, s] * K[s, i]
        Q[i, 0] = (ynew[i] - y[i] + d1) / h
        Q[i, 1] = (d2 - d1) / h
        Q[i, 2] = (d3 - d2) / h
        Q[i, 3] = -d3 / h
        for j in range(4, Q.shape[1]):
            Q[i, j] = 0.0


@numba.njit(cache=True, error_model="numpy", inline="always")
def spectral_radius_step(A, S, p, Jp):
    """One power iteration on the Jacobian at a state: ``p <- J p / |J p|``; returns
    ``|J p|`` (1/s).

    ``S`` holds the laws' slopes at that state (:func:`contact_slopes`).
    Called once per step with the same ``p`` (unit 2n-vector), it tracks the largest
    eigenvalue magnitude of ``J`` along the trajectory (for complex pairs, a value of
    that order): the stiffness test of the method switch in the kernel.
    """
    MiK, MiC, MiBN, W = A.MiK, A.MiC, A.MiBN, A.W
    m = p.size
    n = m // 2
    for i in range(n):
        Jp[i] = p[n + i]
        acc = 0.0
        for k in range(n):
            acc -= MiK[i, k] * p[k] + MiC[i, k] * p[n + k]
        Jp[n + i] = acc
    for j in range(S.size):
        wp = 0.0
        for k in range(n):
            wp += W[j, k] * p[n + k]
        for i in range(n):
            Jp[n + i] += MiBN[i, j] * S[j] * wp
    norm = 0.0
    for i in range(m):
        norm += Jp[i] * Jp[i]
    norm = np.sqrt(norm)
    if norm > 0.0:
        for i in range(m):
            p[i] = Jp[i] / norm
    return norm
