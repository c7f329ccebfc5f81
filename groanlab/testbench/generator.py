"""The reference generator: a topology, a switch law, constant or modulated normal force.

**Continuous groan**: constant normal force N0; the run starts stuck (the contact
coordinates moving with the drive, springs relaxed), so stick-slip sets in at once, and
the first ``transient`` seconds are dropped.

**Bursty groan** (``burst_rate_hz``): the normal force is modulated slowly,
``N(t) = N0 (1 + depth sin(2 pi f_b t))``. With Stribeck friction the steady sliding is
unstable while the friction slope times the normal force outweighs the damping (``N``
high) and the system grows into stick-slip; when ``N`` is low the stick-slip cycle
cannot be sustained (its stick phase needs a force drop ``(mu_H - mu_G) N`` large
against the drive speed) and the vibration decays towards sliding. So stick-slip comes
in bursts, one per modulation period. (Coulomb friction has no slope: its steady sliding
is stable at any N, so an N-modulated Coulomb contact does not re-enter stick-slip.)

**Steady sliding** (``start="sliding"``): the run starts at the steady-sliding
equilibrium with a small velocity perturbation ``kick`` (m/s or rad/s on the contact);
when steady sliding is stable it never sticks.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from groanlab.errors import ParameterError
from groanlab.testbench.laws import switch_law
from groanlab.testbench.switching import SLIP_POS, STICK, Solution, integrate
from groanlab.testbench.topologies import Topology, topology
from groanlab.testbench.truth import GROAN_BAND_HZ, Truth, truth_of


@dataclass(frozen=True)
class BenchRun:
    """A test-bench run: sampled truth signals and their ground truth (SI units).

    Attributes
    ----------
    topology : str
        Topology (preset) name.
    law : dict
        ``{"law": name, **coefficients}``.
    params : dict
        Structural parameters (SI, preset names).
    fs : float
        Sample rate (Hz).
    t : ndarray
        Sample times (s, from the end of the transient).
    pad_accel, disc_accel : ndarray
        Pad and disc tangential accelerations (m/s^2).
    rel_vel : ndarray
        Sliding velocity (m/s; rad/s for ``wei-4dof``).
    friction_force, normal_force : ndarray
        R and N (N).
    stick : ndarray of bool
        Stick flag per sample.
    truth : Truth
        Ground truth from the integrator's events.
    events : tuple of (float, str)
        ``(t, "stick" | "breakaway" | "reversal")`` after the transient (s).
    settings : dict
        How it was made (duration, transient, modulation, start, tolerances).
    """

    topology: str
    law: dict
    params: dict
    fs: float
    t: np.ndarray = field(repr=False)
    pad_accel: np.ndarray = field(repr=False)
    disc_accel: np.ndarray = field(repr=False)
    rel_vel: np.ndarray = field(repr=False)
    friction_force: np.ndarray = field(repr=False)
    normal_force: np.ndarray = field(repr=False)
    stick: np.ndarray = field(repr=False)
    truth: Truth
    settings: dict
    events: tuple = field(default=(), repr=False)

    def to_dict(self) -> dict:
        """Summary without the arrays: topology, law, params, fs, settings, truth."""
        return {"topology": self.topology, "law": dict(self.law), "params": dict(self.params),
                "fs_hz": self.fs, "settings": dict(self.settings),
                "truth": self.truth.to_dict()}


def _initial_state(topo: Topology, law, start: str, kick: float) -> tuple[np.ndarray, int]:
    n = topo.n
    if start == "stick":
        v = -topo.v_drive * (topo.w @ np.linalg.inv(topo.M)) / float(
            topo.w @ np.linalg.solve(topo.M, topo.w))
        return np.concatenate([np.zeros(n), v]), STICK
    if start == "sliding":
        force = float(law.mu_slip(abs(topo.v_drive))) * topo.normal_force
        q = np.linalg.lstsq(topo.K, topo.B * force, rcond=None)[0]
        v = kick * np.linalg.solve(topo.M, topo.w) / float(topo.w @ np.linalg.solve(topo.M,
                                                                                    topo.w))
        return np.concatenate([q, v]), SLIP_POS
    raise ParameterError(f"test bench: start must be 'stick' or 'sliding', not {start!r}")


def generate(name: str, *, law: str = "coulomb", coefficients: Mapping[str, float],
             params: Mapping[str, float] | None = None, duration: float, fs: float,
             transient: float = 0.5, burst_rate_hz: float | None = None,
             modulation_depth: float = 0.5, start: str = "stick", kick: float = 0.0,
             band_hz=GROAN_BAND_HZ, rtol: float = 1e-9) -> BenchRun:
    """Run topology ``name`` with a switch law and return the sampled truth.

    Parameters
    ----------
    name : str
        ``minimal-1dof``, ``caliper-disc-2dof``, ``seemann-hetzler-2dof`` or ``wei-4dof``.
    law : str
        ``coulomb`` or ``stribeck``.
    coefficients : mapping
        The law's coefficients (``mu_s, mu_k`` or ``mu_H, mu_G, c_mu``).
    params : mapping, optional
        Structural parameters over the topology's defaults (SI, preset names).
    duration : float
        Seconds kept (s).
    fs : float
        Sample rate of the truth (Hz).
    transient : float
        Seconds simulated before and dropped (s).
    burst_rate_hz : float, optional
        Normal-force modulation rate f_b (Hz) for bursty groan; None: constant N.
    modulation_depth : float
        Relative modulation depth (0..1) of N.
    start : str
        ``"stick"`` or ``"sliding"`` (see the module docstring).
    kick : float
        Initial sliding-velocity perturbation for ``start="sliding"`` (m/s or rad/s).
    band_hz : tuple of float
        Band of the groan-frequency truth (Hz).
    rtol : float
        Relative tolerance of the integrator.
    """
    topo = topology(name, params)
    friction = switch_law(law, coefficients)
    if duration <= 0 or fs <= 0 or transient < 0:
        raise ParameterError("test bench: duration and fs must be > 0, transient >= 0")
    if burst_rate_hz is not None and not (burst_rate_hz > 0 and 0 <= modulation_depth < 1):
        raise ParameterError("test bench: burst_rate_hz must be > 0 and 0 <= depth < 1")
    n0 = topo.normal_force

    def normal_force(t, f_b=burst_rate_hz, depth=modulation_depth):
        if f_b is None:
            return n0 if np.ndim(t) == 0 else np.full(np.shape(t), n0)
        return n0 * (1.0 + depth * np.sin(2 * np.pi * f_b * t))

    z0, mode0 = _initial_state(topo, friction, start, kick)
    n_skip = round(transient * fs)
    total = (n_skip + round(duration * fs)) / fs
    sol: Solution = integrate(topo, friction, duration=total, fs=fs, z0=z0, mode0=mode0,
                              normal_force=normal_force, rtol=rtol)
    t0 = n_skip / fs
    keep = slice(n_skip, None)
    pad = sol.a[keep] @ topo.pad
    events = [(t - t0, kind) for t, kind in sol.events if t >= t0]
    stuck = sol.mode[keep] == STICK
    truth = truth_of(events, duration=total - t0, stuck_at_start=bool(stuck[0]) if stuck.size
                     else False, pad_accel=pad, fs=fs, band_hz=band_hz)
    settings = {"duration_s": total - t0, "transient_s": t0, "start": start, "kick": kick,
                "modulation_rate_hz": burst_rate_hz,
                "modulation_depth": modulation_depth if burst_rate_hz else 0.0,
                "rtol": rtol, "integrator": "scipy solve_ivp DOP853, stick/slip events",
                "n_events": len(sol.events)}
    return BenchRun(topology=name, law=friction.to_dict(), params=dict(topo.params), fs=fs,
                    t=sol.t[keep] - t0, pad_accel=pad, disc_accel=sol.a[keep] @ topo.disc,
                    rel_vel=sol.v[keep] @ topo.w + topo.v_drive,
                    friction_force=sol.friction_force[keep],
                    normal_force=normal_force(sol.t[keep]), stick=stuck, truth=truth,
                    settings=settings, events=tuple(events))
