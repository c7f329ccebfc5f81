"""Exact stick/slip integration of one friction contact with ``scipy.integrate.solve_ivp``.

Structure switching (Seemann-Hetzler eqs. 7-8): in **slip** with direction ``s = +-1``
the friction force is ``R = s mu_slip(|v_rel|) N(t)``; the phase ends when ``v_rel``
reaches 0 (a terminal event). There, the contact sticks if the constraint force needed
to keep ``v_rel = 0`` is at most ``mu_static N``, else it slips on in the other
direction. In **stick** the contact coordinates move with the drive (``w . q' = -v_drive``)
and ``R`` is the constraint force (Lagrange multiplier)
``R = -(w . M^-1 f) / (w . M^-1 B)``, ``f = -C q' - K q``; the phase ends (breakaway) when
``|R|`` reaches ``mu_static N(t)`` (a terminal event) and the contact slips in the
direction of ``R``. Each phase is integrated by DOP853 at tight tolerances from the exact
state at the event; samples come from the dense output at ``k / fs``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from groanlab.errors import GroanlabError
from groanlab.testbench.laws import SwitchLaw
from groanlab.testbench.topologies import Topology

STICK, SLIP_POS, SLIP_NEG = 0, 1, -1


@dataclass(frozen=True)
class Solution:
    """Sampled states of a switched run.

    Attributes
    ----------
    t : ndarray
        Sample times (s).
    q, v, a : ndarray
        Coordinates, velocities, accelerations, shape (n_samples, n_dof) (SI).
    friction_force : ndarray
        R (N) at each sample.
    mode : ndarray of int8
        0 stick, +1 / -1 slip with positive / negative v_rel, per sample.
    events : tuple of (float, str)
        ``(t, "stick")`` at each stick onset, ``(t, "breakaway")`` at each breakaway,
        ``(t, "reversal")`` where slip changes direction.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    friction_force: np.ndarray
    mode: np.ndarray
    events: tuple


class _System:
    """The topology's matrices, law and normal-force history, as numpy callables."""

    def __init__(self, topo: Topology, law: SwitchLaw, normal_force: Callable):
        self.n = topo.n
        self.Mi = np.linalg.inv(topo.M)
        self.MiC, self.MiK = self.Mi @ topo.C, self.Mi @ topo.K
        self.MiB = self.Mi @ topo.B
        self.w, self.vd = topo.w, topo.v_drive
        self.gain = float(self.w @ self.MiB)  # < 0 for a dissipative contact
        if not self.gain < 0:
            raise GroanlabError(f"test bench: {topo.name}: w . M^-1 B = {self.gain:g} must be < 0")
        self.law, self.N = law, normal_force

    def free_accel(self, q, v):
        """M^-1 (-C q' - K q), for q, v of shape (n,) or (n, k)."""
        return -(self.MiC @ v) - self.MiK @ q

    def stick_force(self, q, v):
        return -(self.w @ self.free_accel(q, v)) / self.gain

    def slip_force(self, t, v, s):
        u = np.abs(self.w @ v + self.vd)
        return s * self.law.mu_slip(u) * self.N(t)

    def force(self, t, q, v, mode):
        return self.stick_force(q, v) if mode == STICK else self.slip_force(t, v, mode)

    def rhs(self, mode):
        """``z' = f(t, z)`` of one mode: one matrix product plus the friction term."""
        n = self.n
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n], A[n:, n:] = -self.MiK, -self.MiC
        if mode == STICK:  # R = g . z is linear in the state: the stuck system is linear
            g = np.concatenate([self.w @ self.MiK, self.w @ self.MiC]) / self.gain
            A[n:] += np.outer(self.MiB, g)
            return lambda t, z: A @ z
        e = np.concatenate([np.zeros(n), self.MiB])
        w, vd, mu, N = self.w, self.vd, self.law.mu_slip_scalar, self.N
        return lambda t, z: A @ z + e * (mode * mu(abs(w @ z[n:] + vd)) * N(t))

    def event(self, mode):
        n = self.n
        if mode == STICK:
            def breakaway(t, z):
                return self.law.mu_static * self.N(t) - abs(self.stick_force(z[:n], z[n:]))
            breakaway.terminal, breakaway.direction = True, -1
            return breakaway

        def stop(t, z):
            return mode * (self.w @ z[n:] + self.vd)
        stop.terminal, stop.direction = True, -1
        return stop

    def project_stuck(self, z):
        """z with the velocities moved (in the mass metric) onto ``v_rel = 0``."""
        n = self.n
        v = z[n:]
        err = self.w @ v + self.vd
        return np.concatenate([z[:n], v - self.MiB * err / self.gain])


def _next_mode(system: _System, t: float, z: np.ndarray, mode: int) -> int:
    n = system.n
    if mode == STICK:
        return SLIP_POS if system.stick_force(z[:n], z[n:]) > 0 else SLIP_NEG
    if abs(system.stick_force(z[:n], z[n:])) <= system.law.mu_static * system.N(t):
        return STICK
    return -mode


def integrate(topo: Topology, law: SwitchLaw, *, duration: float, fs: float,
              z0: np.ndarray, mode0: int, normal_force: Callable | None = None,
              rtol: float = 1e-9, atol_scale: float = 1e-10,
              max_events: int = 200_000) -> Solution:
    """Integrate the switched system from ``z0 = [q, q']`` in ``mode0`` over ``duration``.

    Parameters
    ----------
    topo : Topology
        Equations of motion.
    law : SwitchLaw
        Friction law.
    duration : float
        Seconds simulated (samples at ``k / fs``, ``0 <= k / fs < duration``).
    fs : float
        Output rate (Hz).
    z0 : ndarray
        Initial coordinates and velocities (SI).
    mode0 : int
        Initial mode (0 stick, +1/-1 slip).
    normal_force : callable, optional
        ``N(t)`` in N (default: the topology's constant normal force).
    rtol, atol_scale : float
        DOP853 tolerances; the absolute tolerance of each state is ``atol_scale`` times
        its typical size (``|z0|`` and the drive speed).
    max_events : int
        Guard against chattering (error beyond it).
    """
    N = normal_force or (lambda t, value=topo.normal_force: value)
    system = _System(topo, law, N)
    n = topo.n
    t_out = np.arange(round(duration * fs)) / fs
    z_out = np.empty((t_out.size, 2 * n))
    mode_out = np.empty(t_out.size, dtype=np.int8)
    scale = np.maximum(np.abs(z0), abs(topo.v_drive) * np.r_[np.full(n, 1e-3), np.ones(n)])
    atol = atol_scale * np.maximum(scale, 1e-12)
    events, t, z, mode, k, step = [], 0.0, np.asarray(z0, float), mode0, 0, None
    while t < duration and k < t_out.size:
        if mode == STICK:
            z = system.project_stuck(z)
        sol = solve_ivp(system.rhs(mode), (t, duration), z, method="DOP853", rtol=rtol,
                        atol=atol, events=system.event(mode), dense_output=True,
                        first_step=step)
        if sol.t.size > 2:  # the next phase starts with the step this one settled on
            step = min(float(np.diff(sol.t[-3:-1])[0]), duration - sol.t[-1]) or None
        if sol.status == -1:
            raise GroanlabError(f"test bench: integration failed at t = {t:g} s: {sol.message}")
        t_end = sol.t_events[0][0] if sol.status == 1 else duration
        j = int(np.searchsorted(t_out, t_end, side="left"))
        if j > k:
            z_out[k:j] = sol.sol(t_out[k:j]).T
            mode_out[k:j] = mode
            k = j
        if sol.status != 1:
            break
        z, t = sol.y_events[0][0], t_end
        new = _next_mode(system, t, z, mode)
        kind = "breakaway" if mode == STICK else ("stick" if new == STICK else "reversal")
        events.append((float(t), kind))
        mode = new
        if len(events) > max_events:
            raise GroanlabError(f"test bench: more than {max_events} stick/slip events "
                                f"(chattering near t = {t:g} s)")
    q, v = z_out[:, :n], z_out[:, n:]
    force = np.empty(t_out.size)
    stuck = mode_out == STICK
    force[stuck] = system.stick_force(q[stuck].T, v[stuck].T)
    for s in (SLIP_POS, SLIP_NEG):
        sel = mode_out == s
        force[sel] = system.slip_force(t_out[sel], v[sel].T, s)
    a = system.free_accel(q.T, v.T).T + np.outer(force, system.MiB)
    return Solution(t_out, q, v, a, force, mode_out, tuple(events))
