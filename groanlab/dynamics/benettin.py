"""Benettin's algorithm: the variational equations integrated with RK4, QR every few steps.

One kernel, :func:`benettin_kernel`, written once in plain Python. The right-hand side
and the Jacobian are the globals ``RHS`` and ``JAC`` of the kernel; :func:`bind` makes a
copy of the kernel with its own ``RHS``/``JAC`` (same code object, new globals), to be
run interpreted (plain Python callables), compiled by numba (numba functions), or
compiled and cached on disk (fixed, importable numba functions such as a model's vector
field: a kernel with function-typed *arguments* could not be cached).

For ``x' = f(t, x, p)`` with Jacobian ``J = df/dx``, ``k`` tangent vectors ``Q`` (d x k,
orthonormal columns) follow ``Q' = J(t, x) Q`` by the same RK4 step as ``x``. Every
``renorm_every`` steps ``Q = Q R`` (QR decomposition) and ``log |R_ii|`` is added to the
i-th sum; ``lambda_i = sum_i / T``. ``tr J`` is integrated with the RK4 weights of the
same stages, so ``sum lambda_i`` (k = d) and the mean trace agree to the integration
error (Liouville: ``log det Phi(T) = int tr J dt``).
"""

from __future__ import annotations

import types

import numba
import numpy as np

#: Placeholders: every bound copy of :func:`benettin_kernel` has its own (see :func:`bind`).
RHS = JAC = None


def benettin_kernel(x0, p, t0, dt, n_transient, n_steps, renorm_every, k, n_history):
    """Lyapunov exponents of ``x' = RHS(t, x, p)`` by Benettin's method (RK4 + QR).

    ``RHS(t, x, p) -> (d,)`` and ``JAC(t, x, p) -> (d, d)`` are globals (see :func:`bind`).

    Parameters
    ----------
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
        k1 = RHS(t, x, p)
        k2 = RHS(t + half, x + half * k1, p)
        k3 = RHS(t + half, x + half * k2, p)
        k4 = RHS(t + dt, x + dt * k3, p)
        if step > 0:  # measuring: the tangent vectors ride on the same stages
            J1 = JAC(t, x, p)
            J2 = JAC(t + half, x + half * k1, p)
            J3 = JAC(t + half, x + half * k2, p)
            J4 = JAC(t + dt, x + dt * k3, p)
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


def bind(rhs, jac, *, jit: bool, cache: bool = False, name: str = "benettin_bound"):
    """:func:`benettin_kernel` with ``RHS = rhs`` and ``JAC = jac``.

    Parameters
    ----------
    rhs, jac : callables ``(t, x, p) -> array``
        Python functions (``jit=False``) or numba dispatchers (``jit=True``).
    jit : bool
        Compile the bound kernel with numba.
    cache : bool
        Cache the compiled kernel on disk (only for module-level numba functions that
        every process can import); ``name`` then names the cache entry uniquely.
    name : str
        Qualified name of the bound kernel.

    Returns
    -------
    callable
        ``kernel(x0, p, t0, dt, n_transient, n_steps, renorm_every, k, n_history)``.
    """
    bound = types.FunctionType(benettin_kernel.__code__,
                               {**globals(), "RHS": rhs, "JAC": jac}, name)
    bound.__qualname__ = name
    bound.__doc__ = benettin_kernel.__doc__
    return numba.njit(cache=cache)(bound) if jit else bound
