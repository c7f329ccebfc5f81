"""Contact forces and event functions of the switch model (numba).

Modes per contact: 0 smooth law; +1/-1 sliding in that direction under a switch law;
2 stuck. In stick the friction forces ``lambda_S`` of the stuck set S solve
``(W_S M^-1 B_S) lambda_S = -W_S a_free`` so that ``w_j . q'' = 0`` for every stuck ``j``;
the solution is precomputed as a gain matrix whenever the modes change.
"""

from __future__ import annotations

import numba
import numpy as np

from groanlab._util import kernel_cache
from groanlab.models.friction import mu_scalar, slip_magnitude

kernel_cache.install()  # before the cache=True kernels below

#: Event kinds of :func:`contact_event`.
EV_SMOOTH, EV_SLIP, EV_STICK, EV_SECTION = 0, 1, 2, 3


@numba.njit(cache=True, error_model="numpy", inline="always")
def rel_vel(A, y, j):
    """Sliding velocity ``w_j . q' + v_drive_j`` of contact ``j`` at state ``y`` (the size
    from ``y``: a constant where ``y`` is a work array of a shape-specialised kernel)."""
    n = y.size // 2
    vr = A.vd[j]
    for k in range(n):
        vr += A.W[j, k] * y[n + k]
    return vr


@numba.njit(cache=True, error_model="numpy", inline="always")
def contact_mu(A, j, v):
    """mu(v) of contact ``j``'s law (sign(0) = 0 for switch laws)."""
    c = A.coef
    return mu_scalar(A.law[j], c[j, 0], c[j, 1], c[j, 2], c[j, 3], v)


@numba.njit(cache=True, error_model="numpy", inline="always")
def accel(A, y, mode, acc, R, gain):
    """Accelerations ``acc = q''`` and contact forces ``R`` at state ``y`` in ``mode``.

    ``gain`` (nc, n) holds the stick gains of the current stuck set (:func:`stick_gain`):
    the constraint force of stuck contact ``j`` is ``gain[j] . a_free``, with ``a_free``
    the accelerations without the stuck contacts' forces.
    """
    n = acc.size
    nc = R.size
    coef = A.coef
    ns = 0
    for j in range(nc):  # sliding forces first: each array is then written once per entry
        if mode[j] != 2:
            vr = rel_vel(A, y, j)
            if mode[j] == 0:
                R[j] = A.N[j] * mu_scalar(A.law[j], coef[j, 0], coef[j, 1], coef[j, 2],
                                          coef[j, 3], vr)
            else:
                s = float(mode[j])
                R[j] = s * A.N[j] * slip_magnitude(A.law[j], coef[j, 0], coef[j, 1],
                                                   coef[j, 2], coef[j, 3], s * vr)
        else:
            R[j] = 0.0
            ns += 1
    for i in range(n):
        a = A.a0[i]
        for k in range(n):
            a -= A.MiK[i, k] * y[k] + A.MiC[i, k] * y[n + k]
        for j in range(nc):
            a += A.MiB[i, j] * R[j]
        acc[i] = a
    if ns > 0:
        for j in range(nc):
            if mode[j] == 2:
                lam = 0.0
                for k in range(n):
                    lam += gain[j, k] * acc[k]
                R[j] = lam
        for j in range(nc):
            if mode[j] == 2:
                for i in range(n):
                    acc[i] += A.MiB[i, j] * R[j]


@numba.njit(cache=True, error_model="numpy")
def forces(A, y, mode, acc, R, gain):
    """:func:`accel` as a called (not inlined) function: for the cold paths and the samples
    of full outputs."""
    accel(A, y, mode, acc, R, gain)


@numba.njit(cache=True, error_model="numpy", _nrt=True)
def stick_gain(A, mode, gain):
    """Stick gains of the stuck set S = {j: mode[j] == 2}: ``gain_S = -(W_S M^-1 B_S)^-1 W_S``.

    Then ``lambda_S = gain_S . a_free`` makes ``w_j . q'' = 0`` for every stuck ``j``.
    Rows of contacts not stuck are zero. Allocates (``_nrt=True``: also when called from
    the kernel's loop, which is compiled without reference counting). Loops, not array
    expressions: those bring shape checks whose error messages take seconds to compile.
    """
    nc, n = gain.shape
    count = 0
    for j in range(nc):
        count += mode[j] == 2
        for k in range(n):
            gain[j, k] = 0.0
    if count == 0:
        return
    stuck = np.empty(count, dtype=np.int64)
    count = 0
    for j in range(nc):
        if mode[j] == 2:
            stuck[count] = j
            count += 1
    G = np.empty((count, count))
    for a in range(count):
        for b in range(count):
            g = 0.0
            for k in range(n):
                g += A.W[stuck[a], k] * A.MiB[k, stuck[b]]
            G[a, b] = g
    Ginv = np.linalg.inv(G)
    for a in range(count):
        for b in range(count):
            for k in range(n):
                gain[stuck[a], k] -= Ginv[a, b] * A.W[stuck[b], k]


@numba.njit(cache=True, error_model="numpy")
def contact_event(A, j, kind, y, mode, plane, acc, R, gain):
    """Event function (crossing zero = event) of contact ``j`` or of the section.

    ``EV_SMOOTH``: ``|v_rel| - threshold`` (< 0 stuck); ``EV_SLIP``: ``s v_rel`` (> 0
    while sliding in direction s); ``EV_STICK``: ``mu_0 N - |lambda|`` (>= 0 while the
    stick holds); ``EV_SECTION``: ``plane.normal . y - plane.offset``. Not inlined: only
    :func:`light_event` is evaluated on every step.
    """
    if kind == EV_STICK:
        forces(A, y, mode, acc, R, gain)
        return A.mu0[j] * A.N[j] - abs(R[j])
    return light_event(A, j, kind, y, mode, plane)


@numba.njit(cache=True, error_model="numpy", inline="always")
def light_event(A, j, kind, y, mode, plane):
    """:func:`contact_event` for the kinds that need no forces (smooth, slip, section)."""
    if kind == EV_SECTION:
        g = -plane.offset
        for k in range(y.size):
            g += plane.normal[k] * y[k]
        return g
    vr = rel_vel(A, y, j)
    if kind == EV_SLIP:
        return float(mode[j]) * vr
    return abs(vr) - A.thr[j]


@numba.njit(cache=True, error_model="numpy")
def project_stuck(A, y, j):
    """Make ``v_rel_j = 0`` exactly by the mass-weighted projection of ``q'``."""
    n = A.W.shape[1]
    vr = rel_vel(A, y, j)
    denom = 0.0
    for a in range(n):
        for b in range(n):
            denom += A.W[j, a] * A.Mi[a, b] * A.W[j, b]
    for a in range(n):
        corr = 0.0
        for b in range(n):
            corr += A.Mi[a, b] * A.W[j, b]
        y[n + a] -= corr * vr / denom


@numba.njit(cache=True, error_model="numpy")
def initial_modes(A, y, mode, fresh, acc, R, gain):
    """The modes at the start: every switch contact from its sliding velocity (at ``v_rel
    = 0`` it starts stuck), smooth contacts mode 0; then :func:`settle_modes`."""
    for j in range(R.size):
        if A.switch[j] == 0:
            mode[j] = 0
            continue
        vr = rel_vel(A, y, j)
        if abs(vr) <= 1e-15 * (1.0 + abs(A.vd[j])):
            project_stuck(A, y, j)
            mode[j] = 2
        else:
            mode[j] = 1 if vr > 0.0 else -1
    settle_modes(A, y, mode, fresh, acc, R, gain)


@numba.njit(cache=True, error_model="numpy")
def settle_modes(A, y, mode, fresh, acc, R, gain):
    """Consistent modes at state ``y``: stuck contacts whose force exceeds mu_0 N start
    sliding (a function of its own, not a flag: numba compiles a function once per
    literal argument)."""
    nc = R.size
    for _ in range(nc + 1):
        stick_gain(A, mode, gain)
        forces(A, y, mode, acc, R, gain)
        changed = False
        for j in range(nc):
            if mode[j] == 2 and abs(R[j]) > A.mu0[j] * A.N[j] * (1.0 + 1e-12):
                mode[j] = 1 if R[j] > 0.0 else -1
                fresh[j] = True
                changed = True
        if not changed:
            return


@numba.njit(cache=True, error_model="numpy")
def sample_flags(A, y, mode, flag):
    """Stick flag per contact: the switch state, or ``|v_rel| < threshold`` (smooth laws)."""
    for j in range(mode.size):
        if mode[j] == 0:
            flag[j] = abs(rel_vel(A, y, j)) < A.thr[j]
        else:
            flag[j] = mode[j] == 2
