"""Dynamics toolbox against plain scipy: a Lyapunov spectrum and a 1000-value sweep.

Run: ``python benchmarks/bench_dynamics.py [--values 1000] [--baseline-values 20]``

1. Lorenz (10, 28, 8/3) spectrum over 200 time units: ``lyapunov_spectrum`` (numba
   adaptive Dormand-Prince 5(4) on state and tangent vectors, QR every 0.1) against
   ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-9) on the 12-dimensional variational
   system, QR every 0.1 time units.
2. ``wei-4dof`` at F_N = 980 N, full spectrum (8 exponents) over 2 s of orbit after a
   0.5 s transient: ``model_lyapunov`` (the same kernel on the engine's vector field,
   QR every 10 / spectral radius of the sliding Jacobian) against Benettin/QR with
   ``solve_ivp`` (RK45, rtol 1e-8, the 72-dimensional variational system written out
   in numpy, same QR grid). Both fit the same quantity; the largest difference of the
   exponents is printed beside the spread of the spectrum.
3. Bifurcation sweep of a smooth friction oscillator (minimal-1dof with tanh-exp
   friction, V = 0.05 m/s) over F = 8..14 N, 1000 values, 3 s transient + 3 s
   recorded, section ``rel_vel`` rising through V: ``groanlab.bifurcation`` (engine:
   Dormand-Prince in numba, events on the dense output; local process pool) against
   ``solve_ivp`` (RK45, same rtol/atol, ``events=`` for the section) on a subsample of
   values, its time extrapolated to the full sweep. On the period-1 values of the
   subsample both find the same section points (the largest difference is printed;
   chaotic values are skipped: two integrators' trajectories diverge there).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).parent))
from _util import report, timed

from groanlab.dynamics.bifurcation import RunSettings, bifurcation
from groanlab.dynamics.lyapunov import lyapunov_spectrum
from groanlab.dynamics.model_lyapunov import model_lyapunov
from groanlab.dynamics.sections import Section
from groanlab.engine.arrays import model_arrays
from groanlab.engine.kernel import SPECIALISE_FROM
from groanlab.models import preset
from groanlab.models.friction import mu

LORENZ = np.array([10.0, 28.0, 8.0 / 3.0])
FRICTION = {"mu_k": 0.4, "xi": 2.0 / 3.0, "alpha": 20.0, "sigma": 300.0}
BELT_SPEED = 0.05  # m/s


def lorenz_rhs(t, x, p):
    return np.array([p[0] * (x[1] - x[0]), x[0] * (p[1] - x[2]) - x[1],
                     x[0] * x[1] - p[2] * x[2]])


def lorenz_jac(t, x, p):
    return np.array([[-p[0], p[0], 0.0], [p[1] - x[2], -1.0, -x[0]], [x[1], x[0], -p[2]]])


def scipy_lyapunov(duration: float, tau: float = 0.1) -> np.ndarray:
    """Baseline: solve_ivp on (x, Q) between QR re-orthonormalisations every ``tau``."""
    def variational(t, y):
        x, Q = y[:3], y[3:].reshape(3, 3)
        return np.concatenate([lorenz_rhs(t, x, LORENZ), (lorenz_jac(t, x, LORENZ) @ Q).ravel()])

    x = solve_ivp(lambda t, y: lorenz_rhs(t, y, LORENZ), (0, 20), [1.0, 1.0, 1.0],
                  rtol=1e-9, atol=1e-12).y[:, -1]
    Q = np.eye(3)
    sums = np.zeros(3)
    for _ in range(round(duration / tau)):
        y = solve_ivp(variational, (0, tau), np.concatenate([x, Q.ravel()]), rtol=1e-9,
                      atol=1e-12).y[:, -1]
        x, (Q, R) = y[:3], np.linalg.qr(y[3:].reshape(3, 3))
        sums += np.log(np.abs(np.diag(R)))
    return np.sort(sums / duration)[::-1]


def tanh_exp(v: float, c: dict) -> tuple[float, float]:
    """Wei's law (eq. 4) and its slope at ``v``, written out."""
    decay = 1.0 + (1.0 / c["xi"] - 1.0) * math.exp(-c["alpha"] * abs(v))
    th = math.tanh(c["sigma"] * v)
    d_decay = -c["alpha"] * math.copysign(1.0, v) * (decay - 1.0)
    return (c["mu_k"] * decay * th,
            c["mu_k"] * (d_decay * th + decay * c["sigma"] * (1.0 - th * th)))


def scipy_model_lyapunov(model, *, transient: float, duration: float,
                         tau: float) -> np.ndarray:
    """Baseline: Benettin/QR with solve_ivp on a one-contact tanh-exp model's (z, Q)."""
    A = model_arrays(model)
    coef = dict(model.contacts[0].coefficients)
    n = model.n_dof
    b, w = A.MiBN[:, 0], A.W[0]

    def field(z):
        v = z[n:]
        m, dm = tanh_exp(float(w @ v) + A.vd[0], coef)
        return np.concatenate([v, A.a0 - A.MiK @ z[:n] - A.MiC @ v + b * m]), dm

    def variational(t, y):
        f, dm = field(y[:2 * n])
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        J[n:, :n] = -A.MiK
        J[n:, n:] = -A.MiC + dm * np.outer(b, w)
        return np.concatenate([f, (J @ y[2 * n:].reshape(2 * n, 2 * n)).ravel()])

    z = solve_ivp(lambda t, y: field(y)[0], (0, transient), np.zeros(2 * n), rtol=1e-8,
                  atol=1e-12).y[:, -1]
    Q = np.eye(2 * n)
    sums = np.zeros(2 * n)
    for _ in range(round(duration / tau)):
        y = solve_ivp(variational, (0, tau), np.concatenate([z, Q.ravel()]), rtol=1e-8,
                      atol=1e-12).y[:, -1]
        z, (Q, R) = y[:2 * n], np.linalg.qr(y[2 * n:].reshape(2 * n, 2 * n))
        sums += np.log(np.abs(np.diag(R)))
    return np.sort(sums / duration)[::-1]


def wei_spectrum_row() -> None:
    """Row 2: the wei-4dof spectrum over 2 s of orbit, groanlab against solve_ivp."""
    model = preset("wei-4dof", F_N=980.0)
    transient, duration = 0.5, 2.0
    run = lambda: model_lyapunov(model, duration=duration, transient=transient)  # noqa: E731
    ours_s, ours = timed(run, repeat=2, warmup=1)
    base_s, base = timed(lambda: scipy_model_lyapunov(model, transient=transient,
                                                       duration=duration, tau=ours.dt),
                         repeat=1)
    print(f"  exponents groanlab {np.round(ours.exponents, 2)}\n"
          f"            scipy    {np.round(base, 2)}\n"
          f"  largest difference {np.max(np.abs(ours.exponents - base)):.3g} 1/s "
          f"(spectrum spans {np.ptp(base):.4g} 1/s)")
    report(f"wei-4dof Lyapunov spectrum (8 exponents), {duration:g} s of orbit", ours_s,
           base_s, baseline="solve_ivp RK45 + QR")


def scipy_sections(F: float, transient: float, recorded: float) -> np.ndarray:
    """Baseline: one value of the sweep with solve_ivp and an event for the section."""
    model = preset("minimal-1dof", friction="tanh-exp", F=F, V=BELT_SPEED, **FRICTION)
    p = model.params
    m, k, c, V = p["m"], p["k"], p["c"], p["V"]

    def rhs(t, y):
        v_rel = V - y[1]
        friction = float(mu("tanh-exp", v_rel, **FRICTION)) * F
        return [y[1], (friction - c * y[1] - k * y[0]) / m]

    def section(t, y):  # rel_vel = V - x' rising through V: x' falling through 0
        return -y[1]
    section.direction = 1
    sol = solve_ivp(rhs, (0, transient + recorded), [0.0, 0.0], rtol=1e-8, atol=1e-12,
                    events=section)
    t_ev, y_ev = sol.t_events[0], np.reshape(sol.y_events[0], (-1, 2))
    return y_ev[t_ev >= transient, 0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--values", type=int, default=1000)
    parser.add_argument("--baseline-values", type=int, default=20)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()

    duration = 200.0
    run = lambda: lyapunov_spectrum(lorenz_rhs, lorenz_jac, [1.0, 1.0, 1.0],  # noqa: E731
                                    params=LORENZ, duration=duration, transient=20.0, dt=0.1)
    ours_s, ours = timed(run, repeat=3, warmup=1)
    base_s, base = timed(lambda: scipy_lyapunov(duration), repeat=1)
    print(f"  exponents groanlab {np.round(ours.exponents, 3)}, scipy {np.round(base, 3)}")
    report(f"Lorenz Lyapunov spectrum, {duration:g} time units", ours_s, base_s,
           baseline="solve_ivp RK45 + QR")
    wei_spectrum_row()

    values = np.linspace(8.0, 14.0, args.values)
    model = preset("minimal-1dof", friction="tanh-exp", V=BELT_SPEED, **FRICTION)
    settings = RunSettings(duration=3.0, transient=3.0, section=Section("crossing"))
    # compile (or load) the kernels: the shape-specialised one is what sweeps of at least
    # SPECIALISE_FROM values run
    bifurcation(model, "F", values[:SPECIALISE_FROM], settings=settings, workers=1,
                progress=None)
    start = time.perf_counter()
    sweep = bifurcation(model, "F", values, settings=settings, workers=args.workers,
                        progress=None)
    ours_s = time.perf_counter() - start
    subsample = np.linspace(0, args.values - 1, args.baseline_values).round().astype(int)
    start = time.perf_counter()
    baseline_points = [scipy_sections(values[i], 3.0, 3.0) for i in subsample]
    base_s = (time.perf_counter() - start) * args.values / len(subsample)
    worst, compared = 0.0, 0
    for i, points in zip(subsample, baseline_points):  # chaotic values diverge: skip them
        ours_points = sweep.points[i].section
        if sweep.points[i].period == 1 and len(points) == len(ours_points):
            worst = max(worst, float(np.max(np.abs(points - ours_points))))
            compared += 1
    print(f"  period-1 values of the subsample compared: {compared}; largest section-point "
          f"difference {worst:.3g} m")
    report(f"{args.values}-value bifurcation sweep (baseline: {len(subsample)} values, "
           "extrapolated)", ours_s, base_s, baseline="solve_ivp RK45 + events")


if __name__ == "__main__":
    main()
