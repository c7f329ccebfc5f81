"""Wei et al. (2015) eqs. 3-8 written out for scipy, independent of groanlab's engine.

``wei_field(p)`` is the right-hand side of ``z = [theta_1..4, omega_1..4]`` with the
paper's friction law (eq. 4, tanh-exp); ``rel_vel_maxima`` integrates it with LSODA
and locates the maxima of the sliding velocity ``r_b (V/R + omega_2 - omega_4)`` as
events of its derivative (a downward zero of the relative acceleration).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


def wei_field(p):
    """``f(t, z)`` of Wei's model; ``p`` holds the preset's parameters and law values."""
    omega = p["V"] / p["R"]
    J1, J2, J3, J4 = p["J1"], p["J2"], p["J3"], p["J4"]

    def mu(v):
        decay = 1.0 + (1.0 / p["xi"] - 1.0) * math.exp(-p["alpha"] * abs(v))
        return p["mu_k"] * decay * math.tanh(p["sigma"] * v)

    def accelerations(z):
        th1, th2, th3, th4, w1, w2, w3, w4 = z
        torque = p["F_N"] * p["r_b"] * mu(omega + w2 - w4)  # eq. 4 in rad/s
        a1 = -(p["d1"] * w1 + p["c1"] * (w1 - w2) + p["k1"] * (th1 - th2)) / J1
        a2 = (-torque - p["c1"] * (w2 - w1) - p["c2"] * (w2 - w3) - p["k1"] * (th2 - th1)
              - p["k2"] * (th2 - th3)) / J2
        a3 = (torque - p["c2"] * (w3 - w2) - p["k2"] * (th3 - th2)) / J3
        a4 = (torque - p["c3"] * w4 - p["k3"] * th4) / J4
        return a1, a2, a3, a4

    def f(t, z):
        return [z[4], z[5], z[6], z[7], *accelerations(z)]

    f.accelerations = accelerations
    return f


def rel_vel_maxima(p, *, duration: float, keep_after: float, z0=None,
                   method: str = "LSODA") -> np.ndarray:
    """Maxima of ``rel_vel`` (m/s) after ``keep_after`` seconds of an LSODA run."""
    f = wei_field(p)
    omega = p["V"] / p["R"]

    def rel_acc(t, z):
        a = f.accelerations(z)
        return a[1] - a[3]
    rel_acc.direction = -1
    z0 = np.zeros(8) if z0 is None else np.asarray(z0, float)
    sol = solve_ivp(f, (0.0, duration), z0, method=method, rtol=1e-10, atol=1e-12,
                    events=rel_acc)
    t, z = sol.t_events[0], sol.y_events[0]
    keep = t >= keep_after
    return p["r_b"] * (omega + z[keep, 5] - z[keep, 7])


def smallest_period(x: np.ndarray, tol: float, max_period: int = 64) -> int | None:
    """Smallest p with ``|x[i + p] - x[i]| <= tol`` for all i (three cycles seen)."""
    for period in range(1, min(max_period, len(x) // 3) + 1):
        if np.all(np.abs(x[period:] - x[:-period]) <= tol):
            return period
    return None
