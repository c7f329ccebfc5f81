"""Baseline of bench_dynamics row 4: switch-law spectra by fixed-step RK4 in Python.

One contact (Coulomb, Stribeck with exact stick); the estimate is the ratio S(T)/T.
The trajectory is integrated with fixed-step RK4 in the current mode (sliding in
direction s = +-1, or stuck); a mode change inside a step is located by bisection on the
RK4 sub-step, the state is stepped exactly to it, and the tangent vectors are mapped by
the saltation matrix

    S = I + (f+ - f-) n^T / (n^T f-),

``n`` the gradient of the event function, ``f-``/``f+`` the vector fields before/after
(Müller 1995; Leine & Nijmeijer 2004). Events: slip -> stick or reversal when ``v_rel``
reaches 0 (stick if the constraint force ``|lambda| <= mu_0 N``); stick -> slip when
``|lambda|`` reaches ``mu_0 N``. Stuck, the dynamics is constrained (``w . q' =
-v_drive``, the friction force is the Lagrange multiplier ``lambda``), with Jacobian
``[[0, I], [-P M^-1 K, -P M^-1 C]]``, ``P = I - M^-1 B w^T / (w . M^-1 B)``.

What entering stick does to the spectrum: the saltation matrix at a stick onset has
rank 2n - 1 (``n^T S = 0``: a perturbation across the constraint ``w . q' = -v_drive``
is annihilated; the stuck system has one DOF fewer). The tangent direction lost there
has the exponent ``-inf``: it is reported as ``-inf`` (JSON ``null``) and counted in
``collapsed_dimensions``, never as NaN; the other exponents are those of the surviving
directions. A stick-slip limit cycle of the Coulomb 1-DOF oscillator therefore has the
spectrum ``(0, -inf)``: the flow direction and the collapsed one. Liouville's identity
(sum = mean trace) does not hold across a collapse; ``jacobian_trace_mean`` is the mean
trace of the mode's Jacobian, reported for reference.
"""

from __future__ import annotations

import math

import numpy as np

from groanlab.dynamics.growth import fit_growth
from groanlab.dynamics.lyapunov import LyapunovSpectrum
from groanlab.engine.arrays import model_arrays
from groanlab.engine.simulate import initial_state
from groanlab.errors import ParameterError
from groanlab.models.friction import LAWS, dmu_dv, mu
from groanlab.models.lumped import Model

STUCK = 0
#: A QR diagonal below this fraction of the largest one after a stick onset: collapsed.
COLLAPSE_RATIO = 1e-9


class _Switched:
    """Vector fields, Jacobians and event functions of a one-contact switch model."""

    def __init__(self, model: Model) -> None:
        if len(model.contacts) != 1:
            raise ParameterError(f"model {model.name!r}: switch-law Lyapunov spectra need "
                                 f"exactly one contact, it has {len(model.contacts)}")
        contact = model.contacts[0]
        if LAWS[contact.law].kind != "switch":
            raise ParameterError(f"model {model.name!r}: law {contact.law!r} is smooth; use "
                                 "model_lyapunov")
        A = model_arrays(model)
        self.A, self.n = A, model.n_dof
        self.w, self.b = A.W[0], A.MiB[:, 0]
        self.wb = float(self.w @ self.b)
        self.P = np.eye(self.n) - np.outer(self.b, self.w) / self.wb
        self.N, self.mu0, self.vd = float(A.N[0]), float(A.mu0[0]), float(A.vd[0])
        self.law, self.coefficients = contact.law, dict(contact.coefficients)

    def v_rel(self, z):
        return float(self.w @ z[self.n:]) + self.vd

    def free_acc(self, z):
        n = self.n
        return self.A.a0 - self.A.MiK @ z[:n] - self.A.MiC @ z[n:]

    def constraint_force(self, z):
        return -float(self.w @ self.free_acc(z)) / self.wb

    def field(self, z, mode):
        n, out = self.n, np.empty_like(z)
        out[:n] = z[n:]
        if mode == STUCK:
            out[n:] = self.free_acc(z) + self.b * self.constraint_force(z)
        else:
            # the slip branch, continued to v_rel = 0 (mu() of a switch law is 0 there)
            speed = max(abs(self.v_rel(z)), 1e-300)
            force = mode * self.N * abs(float(mu(self.law, speed, **self.coefficients)))
            out[n:] = self.free_acc(z) + self.b * force
        return out

    def jacobian(self, z, mode):
        n = self.n
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        if mode == STUCK:
            J[n:, :n] = -self.P @ self.A.MiK
            J[n:, n:] = -self.P @ self.A.MiC
        else:
            slope = self.N * float(dmu_dv(self.law, self.v_rel(z), **self.coefficients))
            J[n:, :n] = -self.A.MiK
            J[n:, n:] = -self.A.MiC + slope * np.outer(self.b, self.w)
        return J

    def event(self, z, mode):
        """> 0 while the mode holds."""
        if mode == STUCK:
            return self.mu0 * self.N - abs(self.constraint_force(z))
        return mode * self.v_rel(z)

    def event_normal(self, z, mode):
        n = self.n
        if mode == STUCK:
            grad = np.concatenate([self.w @ self.A.MiK, self.w @ self.A.MiC]) / self.wb
            return -math.copysign(1.0, self.constraint_force(z)) * grad
        return np.concatenate([np.zeros(n), mode * self.w])

    def next_mode(self, z, mode):
        if mode != STUCK:
            return STUCK if abs(self.constraint_force(z)) <= self.mu0 * self.N else -mode
        return 1 if self.constraint_force(z) > 0 else -1

    def initial_mode(self, z):
        v = self.v_rel(z)
        if v != 0.0:
            return 1 if v > 0 else -1
        if abs(self.constraint_force(z)) <= self.mu0 * self.N:
            return STUCK
        return 1 if self.constraint_force(z) > 0 else -1


def _rk4(sys_, z, Q, mode, h):
    f = sys_.field
    k1 = f(z, mode)
    k2 = f(z + 0.5 * h * k1, mode)
    k3 = f(z + 0.5 * h * k2, mode)
    k4 = f(z + h * k3, mode)
    J1, J2 = sys_.jacobian(z, mode), sys_.jacobian(z + 0.5 * h * k1, mode)
    J3, J4 = sys_.jacobian(z + 0.5 * h * k2, mode), sys_.jacobian(z + h * k3, mode)
    G1 = J1 @ Q
    G2 = J2 @ (Q + 0.5 * h * G1)
    G3 = J3 @ (Q + 0.5 * h * G2)
    G4 = J4 @ (Q + h * G3)
    trace = h / 6 * (np.trace(J1) + 2 * np.trace(J2) + 2 * np.trace(J3) + np.trace(J4))
    return (z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), Q + h / 6 * (G1 + 2 * G2 + 2 * G3 + G4),
            trace)


def _step(sys_, z, Q, mode, h):
    """One step of length h with at most a few mode changes; returns the new state."""
    left, trace, events = h, 0.0, []
    while left > 0:
        z1, Q1, tr = _rk4(sys_, z, Q, mode, left)
        if sys_.event(z1, mode) > 0 or (sys_.event(z, mode) <= 0 and len(events) > 0):
            return z1, Q1, mode, trace + tr, events
        lo, hi = 0.0, left
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if sys_.event(_rk4(sys_, z, Q, mode, mid)[0], mode) > 0:
                lo = mid
            else:
                hi = mid
        z, Q, tr = _rk4(sys_, z, Q, mode, hi)
        trace += tr
        left -= hi
        new = sys_.next_mode(z, mode)
        if new == STUCK:  # land exactly on the constraint
            z[sys_.n:] -= sys_.w * sys_.v_rel(z) / float(sys_.w @ sys_.w)
        n_vec = sys_.event_normal(z, mode)
        f_minus, f_plus = sys_.field(z, mode), sys_.field(z, new)
        denom = float(n_vec @ f_minus)
        if denom != 0.0:
            Q = Q + np.outer(f_plus - f_minus, n_vec @ Q) / denom
        events.append(new)
        mode = new
        if len(events) > 8:
            raise ParameterError("switch Lyapunov: more than 8 mode changes in one step "
                                 "(reduce dt)")
    return z, Q, mode, trace, events


def switch_lyapunov(model: Model, *, duration: float, transient: float = 0.0,
                    dt: float | None = None, x0=None,
                    renorm_every: int = 10) -> LyapunovSpectrum:
    """Lyapunov spectrum (1/s, largest first) of a one-contact switch-law model.

    Parameters
    ----------
    model : Model
        One contact with a ``coulomb`` or ``stribeck`` law.
    duration, transient : float
        Measured and discarded time (s).
    dt : float, optional
        RK4 step (s); default 1/200 of the shortest undamped period.
    x0 : array (2n,), optional
        Initial state (default at rest).
    renorm_every : int
        Steps between QR re-orthonormalisations (also after every stick onset).

    Returns
    -------
    LyapunovSpectrum
        Collapsed directions (stick onsets) have exponent ``-inf``; ``notes`` says how
        many and how many stick onsets were met.
    """
    sys_ = _Switched(model)
    z = initial_state(model, x0)
    if dt is None:
        omega = math.sqrt(float(np.max(np.abs(np.linalg.eigvals(sys_.A.MiK)))) or 1.0)
        dt = 2 * math.pi / omega / 200
    if not (math.isfinite(duration) and duration > 0 and dt > 0 and transient >= 0):
        raise ParameterError("switch Lyapunov: duration and dt must be > 0, transient >= 0")
    mode = sys_.initial_mode(z)
    d = z.size
    Q = np.eye(d)
    for _ in range(round(transient / dt)):
        z, _, mode, _, _ = _step(sys_, z, np.zeros((d, 0)), mode, dt)
    sums, collapsed = np.zeros(d), np.zeros(d, dtype=bool)
    trace_integral, onsets = 0.0, 0
    n_steps = max(round(duration / dt), 1)
    history, rows = [], []
    for step in range(1, n_steps + 1):
        z, Q, mode, tr, events = _step(sys_, z, Q, mode, dt)
        trace_integral += tr
        onsets += events.count(STUCK)
        if step % renorm_every == 0 or events or step == n_steps:
            Q, R = np.linalg.qr(Q)
            diag = np.abs(np.diag(R))
            lost = diag <= COLLAPSE_RATIO * max(diag.max(), 1e-300)
            collapsed |= lost
            sums[~lost] += np.log(diag[~lost])
            rows.append([step * dt, *sums])
            if step % max(n_steps // 200, 1) == 0:
                history.append([step * dt, *np.where(collapsed, -np.inf, sums / (step * dt))])
    measured = n_steps * dt
    grid = np.array(rows).reshape(-1, d + 1)
    errors = fit_growth(grid[:, 0], grid[:, 1:])[1]  # batch-means errors of the rates
    exponents = np.where(collapsed, -np.inf, sums / measured)
    errors = np.where(collapsed, 0.0, errors)
    order = np.argsort(-exponents, kind="stable")
    notes = [f"RK4 step {dt:.4g} s with located mode changes and saltation matrices",
             f"{onsets} stick onsets; {int(collapsed.sum())} collapsed direction(s) "
             "(exponent -inf: the stuck system has one DOF fewer)"]
    return LyapunovSpectrum(exponents[order], errors[order], trace_integral / measured,
                            measured, round(transient / dt) * dt, dt, "duration",
                            np.array(history).reshape(-1, d + 1), z, "python", notes)
