"""State and tangent vectors of ``x' = f(t, x, p)`` by an adaptive Dormand-Prince 5(4).

One kernel, :func:`tangent_kernel`, written once in plain Python; the right-hand side
and Jacobian are its globals ``RHS``/``JAC``, bound by :func:`bind`, so that user ODEs
run compiled or interpreted and a model's vector field runs from numba's disk cache. Its
inner products (``STAGE``, ``COMBINE``) are loops where it is compiled and numpy where
it is interpreted, summing in the same order (both give the same numbers).

The extended system ``x' = f``, ``Q' = J(t, x) Q`` (``Q`` d x k) and ``s' = tr J`` is
advanced with the Dormand-Prince 5(4) pair, the step controlled on the state and the
tangent vectors together. The steps land on a grid of spacing ``qr_dt``; there ``Q =
Q R`` (QR decomposition), ``log |R_ii|`` is added to the accumulated stretch ``S_i`` and
the row ``(t, S, s)`` is recorded, for the growth-rate fit of
:mod:`groanlab.dynamics.growth`. Since the trace is integrated with the same stages,
``sum S_i`` and ``s`` agree to the integration error (Liouville).

Between grid points a QR decomposition is also made (without a row) as soon as the
volume has contracted by ``exp(-MAX_SHRINK)`` since the last one (``int tr J dt <
-MAX_SHRINK``): a direction that shrinks much faster than the others is otherwise left
below the integration's relative accuracy inside the first vectors' span, and its log
stretch saturates (a stick phase of a smooth law contracts by ``exp(-400)`` within one
grid interval; the exponent came out at a twelfth of its value).

The tangent vectors live in scaled coordinates ``D dx``, ``D = diag(scale)`` (a constant
change of coordinates leaves the exponents unchanged). For a mechanical state ``[q, q']``
the scale ``omega_i`` on the displacements makes an undamped oscillator's linearisation
a rotation: the log stretch then no longer oscillates by ``log(omega)`` each half
period, and the fitted growth rate converges in a few periods instead of hundreds.
"""

from __future__ import annotations

import types

import numba
import numpy as np

from groanlab._util import kernel_cache

kernel_cache.install()  # before the cache=True kernels below

#: Placeholders: every bound copy of :func:`tangent_kernel` has its own (see :func:`bind`);
#: NORM, STAGE and COMBINE are the compiled or the numpy helpers below.
RHS = JAC = NORM = STAGE = COMBINE = None

C2, C3, C4, C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5 = 71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200
E6, E7 = 22 / 525, -1 / 40
#: Largest volume contraction (log) between two QR decompositions.
MAX_SHRINK = 5.0
#: A step below this fraction of |t| fails the run (step size underflow).
STEP_UNDERFLOW = 1e-14


#: The pair as arrays: stage coefficients (row s: stage s + 1; row 6 the 5th-order
#: weights, so stage 7 is at the new state), nodes, error weights.
TABLEAU = np.zeros((7, 7))
TABLEAU[1, :1] = A21
TABLEAU[2, :2] = A31, A32
TABLEAU[3, :3] = A41, A42, A43
TABLEAU[4, :4] = A51, A52, A53, A54
TABLEAU[5, :5] = A61, A62, A63, A64, A65
TABLEAU[6, :6] = B1, 0.0, B3, B4, B5, B6
NODES = np.array([0.0, C2, C3, C4, C5, 1.0, 1.0])
ERRORS = np.array([E1, 0.0, E3, E4, E5, E6, E7])


def _norm(e, y, ynew, rtol, atol, lo, hi):
    """Sum of squared scaled errors of ``e[lo:hi]`` (the Hairer norm without the mean)."""
    total = 0.0
    for i in range(lo, hi):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        total += (e[i] / sc) ** 2
    return total


def _stage_loops(f, J, Y, scale, d, k, out):
    """``out = [f, D J D^-1 Q]`` for ``Y = [x, Q.ravel()]``; returns ``tr J`` (loops:
    the compiled kernels; zeros of ``J`` skipped)."""
    trace = 0.0
    for i in range(d):
        out[i] = f[i]
        trace += J[i, i]
    out[d:] = 0.0
    for i in range(d):
        for j in range(d):
            a = J[i, j]
            if a != 0.0:
                a *= scale[i] / scale[j]
                for c in range(k):
                    out[d + i * k + c] += a * Y[d + j * k + c]
    return trace


def _stage_numpy(f, J, Y, scale, d, k, out):
    """:func:`_stage_loops` in numpy (the interpreted kernel), its sums in the same order
    (both kernels give the same numbers)."""
    out[:d] = f
    Js = J * (scale.reshape(-1, 1) / scale.reshape(1, -1))
    Q = Y[d:].reshape(d, k)
    G = np.zeros((d, k))
    for j in range(d):
        G += Js[:, j:j + 1] * Q[j]
    out[d:] = G.ravel()
    trace = 0.0
    for i in range(d):
        trace += J[i, i]
    return trace


def _combine_loops(Y, K, weights, hh, out):
    """``out = Y + hh sum_r weights[r] K[r]`` (loops; zero weights skipped)."""
    out[:] = Y
    for r in range(weights.size):
        c = hh * weights[r]
        if c != 0.0:
            for i in range(Y.size):
                out[i] += c * K[r, i]


def _combine_numpy(Y, K, weights, hh, out):
    """:func:`_combine_loops` in numpy, in the same order."""
    out[:] = Y
    for r in range(weights.size):
        c = hh * weights[r]
        if c != 0.0:
            out += c * K[r]


def tangent_kernel(x, Q, p, scale, t, h, rtol, atol, qr_dt, n_rows, max_steps):
    """Advance ``x`` and ``Q`` over ``n_rows`` QR intervals of ``qr_dt`` (see module).

    ``Q`` holds the tangent vectors in the scaled coordinates ``diag(scale) dx``
    (``scale`` (d,) > 0; ones for none): the QR decompositions, and so the log
    stretches, use that norm. Exponents do not depend on it; their convergence does.
    State and tangent vectors travel as one vector ``Y = [x, Q.ravel()]``; the stages
    ``K`` (7, d + d k) are written in place.

    Returns
    -------
    x, Q : arrays
        State and orthonormal tangent vectors at the end.
    t, h : float
        End time and the next step.
    rows : array (n_rows, k + 2)
        ``(t, S_1..S_k, int tr J dt)`` at each grid time, ``S`` and the trace integral
        counted from the call's start.
    steps : int
        Accepted steps; ``-1`` if the state became non-finite or ``max_steps`` ran out
        (``rows`` then filled up to the failure).
    """
    d, k = Q.shape
    n = d + d * k
    rows = np.zeros((n_rows, k + 2))
    S = np.zeros(k)
    Y, Ys, err, origin = np.empty(n), np.empty(n), np.empty(n), np.zeros(n)
    Y[:d] = x
    Y[d:] = Q.ravel()
    K = np.zeros((7, n))
    traces = np.zeros(7)
    traces[0] = STAGE(RHS(t, Y[:d], p), JAC(t, Y[:d], p), Y, scale, d, k, K[0])
    trace_integral = trace_at_qr = 0.0
    row = steps = 0
    grid = t + qr_dt
    status = 0
    while row < n_rows:
        if steps >= max_steps:
            status = -1
            break
        last = h >= grid - t
        hh = grid - t if last else h
        if not last and hh < STEP_UNDERFLOW * abs(t):  # a blow-up: t cannot advance
            status = -1
            break
        for s in range(1, 7):
            COMBINE(Y, K, TABLEAU[s, :s], hh, Ys)
            ts = t + NODES[s] * hh
            traces[s] = STAGE(RHS(ts, Ys[:d], p), JAC(ts, Ys[:d], p), Ys, scale, d, k, K[s])
        COMBINE(origin, K, ERRORS, hh, err)  # the error estimate
        total = NORM(err, Y, Ys, rtol, atol, 0, d) + NORM(err, Y, Ys, rtol, rtol, d, n)
        e = np.sqrt(total / n)
        if not np.isfinite(e):
            if hh < 1e-300 or not np.all(np.isfinite(Y[:d])):
                status = -1
                break
            h = 0.2 * hh
            continue
        if e <= 1.0:
            trace_integral += hh * (B1 * traces[0] + B3 * traces[2] + B4 * traces[3]
                                    + B5 * traces[4] + B6 * traces[5])
            t = grid if last else t + hh
            Y[:] = Ys
            K[0, :] = K[6, :]
            traces[0] = traces[6]
            steps += 1
            if last or trace_integral - trace_at_qr < -MAX_SHRINK:
                Qr, R = np.linalg.qr(Y[d:].reshape(d, k))
                Y[d:] = np.ascontiguousarray(Qr).ravel()
                for i in range(k):
                    S[i] += np.log(abs(R[i, i]))
                trace_at_qr = trace_integral
                traces[0] = STAGE(K[0, :d].copy(), JAC(t, Y[:d], p), Y, scale, d, k, K[0])
            if last:
                rows[row, 0] = t
                rows[row, 1:k + 1] = S
                rows[row, k + 1] = trace_integral
                row += 1
                grid = t + qr_dt
        factor = 0.9 * max(e, 1e-10) ** -0.2
        hh_next = hh * min(5.0, max(0.2, factor))
        h = hh_next if (e > 1.0 or not last) else max(h, hh_next)
    x_end, Q_end = Y[:d].copy(), Y[d:].reshape(d, k).copy()
    return x_end, Q_end, t, h, rows[:row], (steps if status == 0 else -1)


#: The helpers compiled (globals of every compiled kernel).
_COMPILED_HELPERS = {"NORM": numba.njit(cache=True)(_norm),
                     "STAGE": numba.njit(cache=True)(_stage_loops),
                     "COMBINE": numba.njit(cache=True)(_combine_loops)}
_PYTHON_HELPERS = {"NORM": _norm, "STAGE": _stage_numpy, "COMBINE": _combine_numpy}


def bind(rhs, jac, *, jit: bool, cache: bool = False, name: str = "tangent_bound"):
    """:func:`tangent_kernel` with ``RHS = rhs`` and ``JAC = jac``.

    Parameters
    ----------
    rhs, jac : callables ``(t, x, p) -> array``
        Python functions (``jit=False``) or numba dispatchers (``jit=True``).
    jit : bool
        Compile the bound kernel with numba.
    cache : bool
        Cache the compiled kernel on disk (module-level numba functions only); ``name``
        then names the cache entry uniquely.
    name : str
        Qualified name of the bound kernel.
    """
    helpers = _COMPILED_HELPERS if jit else _PYTHON_HELPERS
    bound = types.FunctionType(tangent_kernel.__code__,
                               {**globals(), "RHS": rhs, "JAC": jac, **helpers}, name)
    bound.__qualname__ = name
    bound.__doc__ = tangent_kernel.__doc__
    return numba.njit(cache=cache)(bound) if jit else bound
