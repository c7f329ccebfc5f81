"""Benettin's algorithm: the variational equations integrated with RK4, QR every few steps.

One kernel, :func:`benettin_kernel`, written once in plain Python and compiled with
numba (``benettin_kernel_jit``) when the right-hand side and the Jacobian are numba
functions; with plain Python callables the same source runs interpreted.

For ``x' = f(t, x, p)`` with Jacobian ``J = df/dx``, ``k`` tangent vectors ``Q`` (d x k,
orthonormal columns) follow ``Q' = J(t, x) Q`` by the same RK4 step as ``x``. Every
``renorm_every`` steps ``Q = Q R`` (QR decomposition) and ``log |R_ii|`` is added to the
i-th sum; ``lambda_i = sum_i / T``. ``tr J`` is integrated with the RK4 weights of the
same stages, so ``sum lambda_i`` (k = d) and the mean trace agree to the integration
error (Liouville: ``log det Phi(T) = int tr J dt``).
"""

from __future__ import annotations

import numba
import numpy as np


def benettin_kernel(rhs, jac, x0, p, t0, dt, n_transient, n_steps, renorm_every, k,
                    n_history):
    """Lyapunov exponents of ``x' = rhs(t, x, p)`` by Benettin's method (RK4 + QR).

    Parameters
    ----------
    rhs, jac : callables ``(t, x, p) -> array``
        Right-hand side (d,) and Jacobian (d, d).
    x0 : array (d,)
        Initial state; ``p`` : parameter array.
    t0, dt : float
        Start time and step (s).
    n_transient, n_steps : int
        Steps discarded before (state only), and used for, the exponents.
    renorm_every : int
        Steps between QR re-orthonormalisations.
    k : int
        Number of exponents (tangent vectors), 1 <= k <= d.
    n_history : int
        Number of running estimates to keep (evenly spaced re-orthonormalisations).

    Returns
    -------
    sums : array (k,)
        Accumulated ``log |R_ii|``.
    trace_integral : float
        ``int tr J dt`` over the measured steps.
    x : array (d,)
        Final state.
    steps_done : int
        Measured steps completed (fewer than ``n_steps`` if the state became non-finite;
        -1 if that happened during the transient).
    history : array (n_history, k + 1)
        Rows ``(t - t_start, running estimates of the k exponents)``.
    """
    x = x0.copy()
    t = t0
    d = x.size
    Q = np.eye(d)[:, :k].copy()
    sums = np.zeros(k)
    trace_integral = 0.0
    n_renorm = max(n_steps // renorm_every, 1)
    history_every = max(n_renorm // max(n_history, 1), 1)
    history = np.zeros((max(n_history, 0), k + 1))
    filled = 0
    renorms = 0
    half = 0.5 * dt
    for step in range(-n_transient + 1, n_steps + 1):
        k1 = rhs(t, x, p)
        k2 = rhs(t + half, x + half * k1, p)
        k3 = rhs(t + half, x + half * k2, p)
        k4 = rhs(t + dt, x + dt * k3, p)
        if step > 0:  # measuring: the tangent vectors ride on the same stages
            J1 = jac(t, x, p)
            J2 = jac(t + half, x + half * k1, p)
            J3 = jac(t + half, x + half * k2, p)
            J4 = jac(t + dt, x + dt * k3, p)
            G1 = J1 @ Q
            G2 = J2 @ (Q + half * G1)
            G3 = J3 @ (Q + half * G2)
            G4 = J4 @ (Q + dt * G3)
            Q = Q + dt / 6.0 * (G1 + 2.0 * G2 + 2.0 * G3 + G4)
            trace_integral += dt / 6.0 * (np.trace(J1) + 2.0 * np.trace(J2)
                                          + 2.0 * np.trace(J3) + np.trace(J4))
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        t += dt
        if step <= 0:
            if not np.all(np.isfinite(x)):
                return sums, 0.0, x, -1, history[:0]
            continue
        if step % renorm_every == 0 or step == n_steps:
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(Q))):
                return sums, trace_integral, x, step - 1, history[:filled]
            Q, R = np.linalg.qr(Q)
            Q = np.ascontiguousarray(Q)
            for i in range(k):
                sums[i] += np.log(abs(R[i, i]))
            renorms += 1
            if renorms % history_every == 0 and filled < n_history:
                history[filled, 0] = step * dt
                history[filled, 1:] = sums / (step * dt)
                filled += 1
    return sums, trace_integral, x, n_steps, history[:filled]


benettin_kernel_jit = numba.njit(cache=True)(benettin_kernel)
