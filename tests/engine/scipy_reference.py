"""Independent reference runs with scipy (DOP853, tight tolerances) for the engine tests.

``switch_run`` is a from-scratch switch model for one contact with a Coulomb or Stribeck
law (solve_ivp with terminal events: v_rel = 0 in slip, |lambda| = mu_s N in stick);
``wei_run`` integrates Wei's eqs. 3-8 written out by hand with the tanh-exp law. Both
return the stick onsets and the time in stick after a transient. ``linear_2dof`` and
``eigen_solution`` are a damped linear model without contacts and its exact free response.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

RTOL, ATOL = 1e-11, 1e-14


def linear_2dof():
    """Two coupled damped oscillators, no contact; sensors ``q0`` (m) and ``v1`` (m/s)."""
    from groanlab.models.lumped import Model, Sensor

    M = np.array([[2.0, 0.3], [0.3, 1.0]])
    K = np.array([[3000.0, -1000.0], [-1000.0, 1500.0]])
    C = np.array([[1.2, -0.4], [-0.4, 0.8]])
    sensors = {"q0": Sensor(None, "m", q=[1.0, 0.0]), "v1": Sensor(None, "m/s", v=[0.0, 1.0])}
    return Model("linear-2dof", ("a", "b"), M, C, K, np.zeros(2), (), sensors)


def eigen_solution(model, x0, t):
    """Exact free response ``expm(A t) x0`` (len(t), 2n) of a model without contacts."""
    import scipy.linalg

    n = model.n_dof
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(model.M, model.K), -np.linalg.solve(model.M, model.C)]])
    return np.array([scipy.linalg.expm(A * ti) @ x0 for ti in t])


def switch_run(model, *, duration: float, transient: float):
    (c,) = model.contacts
    Mi = np.linalg.inv(model.M)
    n = model.n_dof
    w, B, N, vd = c.w, c.B, c.normal_force, c.v_drive
    co = dict(c.coefficients)
    if c.law == "coulomb":
        mu_s, slip_mu = co["mu_s"], (lambda u: co["mu_k"])
    else:
        mu_s = co["mu_H"]
        slip_mu = lambda u: (co["mu_H"] - co["mu_G"]) * math.exp(-co["c_mu"] * u) + co["mu_G"]  # noqa: E731
    g = w @ Mi @ B

    def free(y):
        return Mi @ (model.f_ext - model.C @ y[n:] - model.K @ y[:n])

    def lam(y):
        return -(w @ free(y)) / g

    def f_slip(s):
        def f(t, y):
            vr = w @ y[n:] + vd
            return np.concatenate([y[n:], free(y) + Mi @ B * (s * N * slip_mu(s * vr))])
        return f

    def f_stick(t, y):
        return np.concatenate([y[n:], free(y) + Mi @ B * lam(y)])

    y, t = np.zeros(2 * n), 0.0
    vr0 = vd
    state = 1 if vr0 > 0 else -1
    onsets, stick_time, since = [], 0.0, None
    while t < duration:
        if state == 0:
            ev = lambda t, y: mu_s * N - abs(lam(y))  # noqa: E731
            fun = f_stick
        else:
            s = state
            ev = lambda t, y, s=s: s * (w @ y[n:] + vd)  # noqa: E731
            fun = f_slip(state)
        ev.terminal, ev.direction = True, -1
        sol = solve_ivp(fun, (t, duration), y, method="DOP853", rtol=RTOL, atol=ATOL,
                        events=ev, first_step=1e-9 if state else None)
        t, y = sol.t[-1], sol.y[:, -1]
        if sol.status != 1:
            break
        if state == 0:  # breakaway
            state = 1 if lam(y) > 0 else -1
            if since is not None and t > transient:
                stick_time += t - max(since, transient)
            since = None
        else:  # v_rel reached 0
            y[n:] -= Mi @ w * ((w @ y[n:] + vd) / (w @ Mi @ w))
            if abs(lam(y)) <= mu_s * N:
                state, since = 0, t
                if t >= transient:
                    onsets.append(t)
            else:
                state = -state
    if since is not None:
        stick_time += duration - max(since, transient)
    return np.array(onsets), stick_time / (duration - transient)


def wei_run(p, *, duration: float, transient: float, threshold: float):
    J1, J2, J3, J4 = p["J1"], p["J2"], p["J3"], p["J4"]
    omega = p["V"] / p["R"]

    def mu(v):
        return p["mu_k"] * (1 + (1 / p["xi"] - 1) * math.exp(-p["alpha"] * abs(v))) * \
            math.tanh(p["sigma"] * v)

    def f(t, z):
        th1, th2, th3, th4, w1, w2, w3, w4 = z
        Tb = p["F_N"] * mu(omega + w2 - w4) * p["r_b"]
        a1 = -(p["d1"] * w1 + p["c1"] * (w1 - w2) + p["k1"] * (th1 - th2)) / J1
        a2 = (-Tb - p["c1"] * (w2 - w1) - p["c2"] * (w2 - w3) - p["k1"] * (th2 - th1)
              - p["k2"] * (th2 - th3)) / J2
        a3 = (Tb - p["c2"] * (w3 - w2) - p["k2"] * (th3 - th2)) / J3
        a4 = (Tb - p["c3"] * w4 - p["k3"] * th4) / J4
        return [w1, w2, w3, w4, a1, a2, a3, a4]

    def enter(t, z):
        return abs(omega + z[5] - z[7]) - threshold
    enter.direction = -1

    def leave(t, z):
        return abs(omega + z[5] - z[7]) - threshold
    leave.direction = 1
    sol = solve_ivp(f, (0.0, duration), np.zeros(8), method="DOP853", rtol=1e-10, atol=1e-13,
                    events=(enter, leave))
    on, off = sol.t_events
    on, off = on[on >= transient], off[off >= transient]
    stuck = 0.0
    for a in on:
        later = off[off > a]
        stuck += (later[0] if later.size else duration) - a
    if off.size and (not on.size or off[0] < on[0]):
        stuck += off[0] - transient
    return on, stuck / (duration - transient)
