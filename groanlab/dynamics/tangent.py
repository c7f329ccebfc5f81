"""State and tangent vectors of ``x' = f(t, x, p)`` by an adaptive Dormand-Prince 5(4).

One kernel, :func:`tangent_kernel`, written once in plain Python; the right-hand side
and Jacobian are its globals ``RHS``/``JAC``, bound by :func:`bind`, so that user ODEs
run compiled or interpreted and a model's vector field runs from numba's disk cache.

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

#: Placeholders: every bound copy of :func:`tangent_kernel` has its own (see :func:`bind`).
RHS = JAC = None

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


def _norm(e, y, ynew, rtol, atol):
    total = 0.0
    for i in range(e.size):
        sc = atol + rtol * max(abs(y.flat[i]), abs(ynew.flat[i]))
        total += (e.flat[i] / sc) ** 2
    return total


def _tangent(J, Q, scale):
    """``D J D^-1 Q`` with ``D = diag(scale)``: the tangent field in scaled coordinates."""
    return (J @ (Q / scale.reshape(-1, 1))) * scale.reshape(-1, 1)


def tangent_kernel(x, Q, p, scale, t, h, rtol, atol, qr_dt, n_rows, max_steps):
    """Advance ``x`` and ``Q`` over ``n_rows`` QR intervals of ``qr_dt`` (see module).

    ``Q`` holds the tangent vectors in the scaled coordinates ``diag(scale) dx``
    (``scale`` (d,) > 0; ones for none): the QR decompositions, and so the log
    stretches, use that norm. Exponents do not depend on it; their convergence does.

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
    rows = np.zeros((n_rows, k + 2))
    S = np.zeros(k)
    trace_integral = 0.0
    trace_at_qr = 0.0
    f1 = RHS(t, x, p)
    J1 = JAC(t, x, p)
    G1 = _tangent(J1, Q, scale)
    row = 0
    steps = 0
    grid = t + qr_dt
    ext = np.zeros(d + d * k)
    ext_new = np.zeros(d + d * k)
    err = np.zeros(d + d * k)
    while row < n_rows:
        if steps >= max_steps:
            return x, Q, t, h, rows[:row], -1
        last = h >= grid - t
        hh = grid - t if last else h
        x2 = x + hh * A21 * f1
        Q2 = Q + hh * A21 * G1
        f2, J2 = RHS(t + C2 * hh, x2, p), JAC(t + C2 * hh, x2, p)
        G2 = _tangent(J2, Q2, scale)
        x3 = x + hh * (A31 * f1 + A32 * f2)
        Q3 = Q + hh * (A31 * G1 + A32 * G2)
        f3, J3 = RHS(t + C3 * hh, x3, p), JAC(t + C3 * hh, x3, p)
        G3 = _tangent(J3, Q3, scale)
        x4 = x + hh * (A41 * f1 + A42 * f2 + A43 * f3)
        Q4 = Q + hh * (A41 * G1 + A42 * G2 + A43 * G3)
        f4, J4 = RHS(t + C4 * hh, x4, p), JAC(t + C4 * hh, x4, p)
        G4 = _tangent(J4, Q4, scale)
        x5 = x + hh * (A51 * f1 + A52 * f2 + A53 * f3 + A54 * f4)
        Q5 = Q + hh * (A51 * G1 + A52 * G2 + A53 * G3 + A54 * G4)
        f5, J5 = RHS(t + C5 * hh, x5, p), JAC(t + C5 * hh, x5, p)
        G5 = _tangent(J5, Q5, scale)
        x6 = x + hh * (A61 * f1 + A62 * f2 + A63 * f3 + A64 * f4 + A65 * f5)
        Q6 = Q + hh * (A61 * G1 + A62 * G2 + A63 * G3 + A64 * G4 + A65 * G5)
        f6, J6 = RHS(t + hh, x6, p), JAC(t + hh, x6, p)
        G6 = _tangent(J6, Q6, scale)
        xn = x + hh * (B1 * f1 + B3 * f3 + B4 * f4 + B5 * f5 + B6 * f6)
        Qn = Q + hh * (B1 * G1 + B3 * G3 + B4 * G4 + B5 * G5 + B6 * G6)
        f7, J7 = RHS(t + hh, xn, p), JAC(t + hh, xn, p)
        G7 = _tangent(J7, Qn, scale)
        ex = hh * (E1 * f1 + E3 * f3 + E4 * f4 + E5 * f5 + E6 * f6 + E7 * f7)
        eQ = hh * (E1 * G1 + E3 * G3 + E4 * G4 + E5 * G5 + E6 * G6 + E7 * G7)
        ext[:d], ext_new[:d], err[:d] = x, xn, ex
        ext[d:], ext_new[d:], err[d:] = Q.ravel(), Qn.ravel(), eQ.ravel()
        total = _norm(err[:d], ext[:d], ext_new[:d], rtol, atol)
        total += _norm(err[d:], ext[d:], ext_new[d:], rtol, rtol)
        e = np.sqrt(total / (d + d * k))
        if not np.isfinite(e):
            if hh < 1e-300 or not np.all(np.isfinite(x)):
                return x, Q, t, h, rows[:row], -1
            h = 0.2 * hh
            continue
        if e <= 1.0:
            trace_integral += hh * (B1 * np.trace(J1) + B3 * np.trace(J3)
                                    + B4 * np.trace(J4) + B5 * np.trace(J5)
                                    + B6 * np.trace(J6))
            t = grid if last else t + hh
            x, Q, f1, J1, G1 = xn, Qn, f7, J7, G7
            steps += 1
            if last or trace_integral - trace_at_qr < -MAX_SHRINK:
                Qr, R = np.linalg.qr(Q)
                Q = np.ascontiguousarray(Qr)
                for i in range(k):
                    S[i] += np.log(abs(R[i, i]))
                trace_at_qr = trace_integral
                G1 = _tangent(J1, Q, scale)
            if last:
                rows[row, 0] = t
                rows[row, 1:k + 1] = S
                rows[row, k + 1] = trace_integral
                row += 1
                grid = t + qr_dt
        factor = 0.9 * max(e, 1e-10) ** -0.2
        hh_next = hh * min(5.0, max(0.2, factor))
        h = hh_next if (e > 1.0 or not last) else max(h, hh_next)
    return x, Q, t, h, rows, steps


#: The error norm and the scaled tangent field compiled (globals of every compiled kernel).
_norm_compiled = numba.njit(cache=True)(_norm)
_tangent_compiled = numba.njit(cache=True)(_tangent)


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
    helpers = ({"_norm": _norm_compiled, "_tangent": _tangent_compiled} if jit
               else {"_norm": _norm, "_tangent": _tangent})
    bound = types.FunctionType(tangent_kernel.__code__,
                               {**globals(), "RHS": rhs, "JAC": jac, **helpers}, name)
    bound.__qualname__ = name
    bound.__doc__ = tangent_kernel.__doc__
    return numba.njit(cache=cache)(bound) if jit else bound
