"""Dynamics toolbox against plain scipy: Lyapunov spectra, a 1000-value sweep, switch laws.

Run: ``python benchmarks/bench_dynamics.py [--select ROW ...] [--values 1000]``

1. Lorenz (10, 28, 8/3) spectrum over 200 time units: ``lyapunov_spectrum`` (numba
   adaptive Dormand-Prince 5(4) on state and tangent vectors, QR every 0.1) against
   ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-9) on the 12-dimensional variational
   system, QR every 0.1 time units.
2. ``wei-4dof`` at F_N = 980 N, full spectrum (8 exponents) over 2 s of orbit after a
   0.5 s transient, at matched error (CPU time): ``model_lyapunov`` (the adaptive
   tangent kernel on the engine's vector field, QR every 10 / spectral radius of the
   sliding Jacobian) at several ``--rtol`` against Benettin/QR with ``solve_ivp`` (RK45,
   the 72-dimensional variational system written out in numpy, same QR grid, same
   tangent metric) at several ``--baseline-rtol``. Each run's error is measured against
   the closed facts of this orbit: two exponents exactly 0 (the flow direction of the
   periodic orbit and the driveline's rigid-body mode) and the sum equal to the mean
   Jacobian trace. Both records are fitted by the same estimator
   (``lyapunov.fit_record``); the ratio estimate ``S(T) / T`` of each is printed beside
   it. For each groanlab tolerance the ratio is taken against the cheapest baseline run
   that is at least as accurate on both facts.
3. Bifurcation sweep of a smooth friction oscillator (minimal-1dof with tanh-exp
   friction, V = 0.05 m/s) over F = 8..14 N, 1000 values, 3 s transient + 3 s
   recorded, section ``rel_vel`` rising through V: ``groanlab.bifurcation`` (engine:
   Dormand-Prince in numba, events on the dense output; local process pool) against
   ``solve_ivp`` (RK45, same rtol/atol, ``events=`` for the section) on a subsample of
   values, its time extrapolated to the full sweep. On the period-1 values of the
   subsample both find the same section points (the largest difference is printed;
   chaotic values are skipped: two integrators' trajectories diverge there).
4. Switch-law spectra (``minimal-1dof`` and ``seemann-hetzler-2dof`` with Coulomb
   friction, stick-slip cycles): ``switch_lyapunov`` with its defaults (the engine's
   switch model with tangent vectors and saltation matrices, fitted estimator, until
   converged) against the Floquet exponents of the engine's map over one period (exact
   stick, central differences; ``lambda_1 = 0`` exactly), beside the fixed-step RK4
   baseline in Python (``switch_rk4.py``, located mode changes, saltation matrices,
   ratio estimate) at several steps and lengths, CPU time.

``--select lorenz wei sweep switch`` runs some rows only.
"""

from __future__ import annotations

import argparse
import functools
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).parent))
from _util import report, timed
from switch_rk4 import switch_lyapunov as rk4_spectrum

from groanlab.dynamics.bifurcation import RunSettings, bifurcation
from groanlab.dynamics.lyapunov import fit_record, lyapunov_spectrum
from groanlab.dynamics.model_lyapunov import model_lyapunov, qr_interval, tangent_scale
from groanlab.dynamics.sections import Section
from groanlab.dynamics.switch_lyapunov import switch_lyapunov
from groanlab.engine import kernel
from groanlab.engine.arrays import model_arrays
from groanlab.engine.ensemble import rel_vel_section
from groanlab.engine.kernel import SPECIALISE_FROM, Outputs, Tolerances
from groanlab.engine.simulate import initial_state, resolve_method
from groanlab.models import preset
from groanlab.models.friction import mu

LORENZ = np.array([10.0, 28.0, 8.0 / 3.0])
FRICTION = {"mu_k": 0.4, "xi": 2.0 / 3.0, "alpha": 20.0, "sigma": 300.0}
BELT_SPEED = 0.05  # m/s
#: Tolerances of the wei-4dof row: groanlab's (its default first) and the baseline's.
WEI_RTOLS = (1e-8, 1e-7, 1e-6, 1e-5)
WEI_BASELINE_RTOLS = (1e-6, 1e-7, 1e-8, 1e-9)
#: Switch-law models of row 4 and their RK4 steps (factors of the default step).
SWITCH_MODELS = ("minimal-1dof", "seemann-hetzler-2dof")
SWITCH_DT_FACTORS = (4.0, 1.0)
#: Relative step of the central differences of the engine's period map.
FLOQUET_STEP = 1e-5
#: Poincaré-map multipliers below this are collapsed (stick) or the section's own (flow).
COLLAPSED_MULTIPLIER = 1e-3
#: Most section crossings per period of a switch-law cycle looked for.
MAX_CYCLE_CROSSINGS = 64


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


def scipy_model_rows(model, *, transient: float, duration: float, tau: float, rtol: float,
                     scale: np.ndarray) -> np.ndarray:
    """Baseline: Benettin/QR with ``solve_ivp`` on a one-contact tanh-exp model.

    The state and its (2n)^2 variational system written out in numpy, the tangent vectors
    in the metric ``D = diag(scale)`` (``Q' = D J D^-1 Q``) and ``s' = tr J`` beside
    them; RK45 at ``rtol`` (atol 1e-12 on the state, ``rtol`` on Q and s), QR every
    ``tau`` seconds.

    Returns
    -------
    rows : array (m, 2n + 2)
        ``(t, S_1..S_2n, int tr J dt)`` at every QR time (s, 1, 1), as groanlab's
        tangent kernel records them.
    """
    A = model_arrays(model)
    coef = dict(model.contacts[0].coefficients)
    n, d = model.n_dof, 2 * model.n_dof
    b, w = A.MiBN[:, 0], A.W[0]
    D = np.asarray(scale, dtype=float)

    def field(z):
        v = z[n:]
        m, dm = tanh_exp(float(w @ v) + A.vd[0], coef)
        return np.concatenate([v, A.a0 - A.MiK @ z[:n] - A.MiC @ v + b * m]), dm

    J = np.zeros((d, d))
    J[:n, n:] = np.eye(n)
    J[n:, :n] = -A.MiK

    def variational(t, y):
        f, dm = field(y[:d])
        J[n:, n:] = -A.MiC + dm * np.outer(b, w)
        scaled = D[:, None] * J / D[None, :]
        return np.concatenate([f, (scaled @ y[d:-1].reshape(d, d)).ravel(), [np.trace(J)]])

    z = solve_ivp(lambda t, y: field(y)[0], (0, transient), np.zeros(d), rtol=rtol,
                  atol=1e-12).y[:, -1]
    atol = np.concatenate([np.full(d, 1e-12), np.full(d * d + 1, rtol)])
    Q, S, trace, rows = np.eye(d), np.zeros(d), 0.0, []
    for i in range(round(duration / tau)):
        y = solve_ivp(variational, (0, tau), np.concatenate([z, Q.ravel(), [0.0]]),
                      rtol=rtol, atol=atol).y[:, -1]
        z, (Q, R), trace = y[:d], np.linalg.qr(y[d:-1].reshape(d, d)), trace + y[-1]
        S += np.log(np.abs(np.diag(R)))
        rows.append([transient + (i + 1) * tau, *S, trace])
    return np.array(rows)


class SpectrumFigures(NamedTuple):
    """One run's wei-4dof spectrum by two estimators, its errors and its CPU time.

    ``ratio``: Benettin's ``S_i(T) / T``; ``fitted``: the fit over the record's last
    half (:func:`groanlab.dynamics.lyapunov.fit_record`), both sorted (1/s).
    """

    cpu_s: float
    ratio: np.ndarray
    fitted: np.ndarray
    trace_mean: float

    @property
    def zero_error(self) -> float:
        """Largest of ``|lambda_1|, |lambda_2|`` (1/s) of the fitted spectrum: both are
        exactly 0 (the periodic orbit's flow direction, the rigid-body mode)."""
        return float(np.max(np.abs(self.fitted[:2])))

    @property
    def sum_error(self) -> float:
        """``|sum - mean trace| / |mean trace|`` of the fitted spectrum (1)."""
        return abs(float(np.sum(self.fitted)) - self.trace_mean) / abs(self.trace_mean)

    def line(self, name: str) -> str:
        ratio_error = float(np.max(np.abs(self.ratio[:2])))
        return (f"  {name:30s} CPU {self.cpu_s:7.2f} s; fitted {np.round(self.fitted, 3)} "
                f"1/s: |lambda_1,2| <= {self.zero_error:.2e} 1/s, |sum - trace| / |trace| "
                f"{self.sum_error:.1e}; S(T)/T: |lambda_1,2| <= {ratio_error:.3g} 1/s")


def figures_of(rows: np.ndarray, cpu_s: float) -> SpectrumFigures:
    """Both estimators of the QR rows ``(t, S_1..S_k, int tr J dt)``."""
    k = rows.shape[1] - 2
    rates, _, trace_mean, _ = fit_record(rows, k)
    span = rows[-1, 0] - rows[0, 0] + (rows[1, 0] - rows[0, 0])
    return SpectrumFigures(cpu_s, np.sort(rows[-1, 1:k + 1] / span)[::-1],
                           np.sort(rates)[::-1], trace_mean)


def wei_spectrum_row(ours_rtols: Sequence[float], base_rtols: Sequence[float]) -> None:
    """Row 2: the wei-4dof spectrum over 2 s of orbit, groanlab against solve_ivp.

    Each run's error is measured against the closed facts (two exponents exactly 0, the
    sum equal to the mean Jacobian trace). For each groanlab tolerance the ratio is
    taken against the cheapest baseline run whose errors are no larger (CPU time).
    """
    model = preset("wei-4dof", F_N=980.0)
    transient, duration = 0.5, 2.0
    A = model_arrays(model)
    scale, tau = tangent_scale(A), qr_interval(model, A)
    ours, base = {}, {}
    for rtol in ours_rtols:
        run = functools.partial(model_lyapunov, model, duration=duration,
                                transient=transient, rtol=rtol)
        cpu, spectrum = timed(run, repeat=2, warmup=1, clock=time.process_time)
        ours[rtol] = SpectrumFigures(cpu, np.sort(spectrum.history[-1, 1:])[::-1],
                                     spectrum.exponents, spectrum.jacobian_trace_mean)
        print(ours[rtol].line(f"groanlab rtol {rtol:g}"), flush=True)
    for rtol in base_rtols:
        run = functools.partial(scipy_model_rows, model, transient=transient,
                                duration=duration, tau=tau, rtol=rtol, scale=scale)
        cpu, rows = timed(run, repeat=1, clock=time.process_time)
        base[rtol] = figures_of(rows, cpu)
        print(base[rtol].line(f"solve_ivp RK45 rtol {rtol:g}"), flush=True)
    for rtol, mine in ours.items():
        matched = [f for f in base.values()
                   if f.zero_error <= mine.zero_error and f.sum_error <= mine.sum_error]
        if not matched:
            print(f"  groanlab rtol {rtol:g}: no baseline run as accurate (tighten it)")
            continue
        cheapest = min(matched, key=lambda f: f.cpu_s)
        report(f"wei-4dof Lyapunov spectrum (8 exponents), {duration:g} s of orbit, "
               f"groanlab rtol {rtol:g}, matched error, CPU time", mine.cpu_s,
               cheapest.cpu_s, baseline="solve_ivp RK45 + QR")


def poincare_return(arrays, y0: np.ndarray, *, plane, method: str, t_max: float,
                    skip: float, rtol: float, crossing: int = 1) -> tuple[float, np.ndarray]:
    """The engine's ``crossing``-th section crossing after ``skip`` seconds from ``y0``:
    (t, state)."""
    run = kernel.run(arrays, y0, t_end=t_max, fs=1.0, method=method,
                     tolerances=Tolerances(rtol, 1e-14),
                     outputs=Outputs(section_points=crossing, t_record=skip), section=plane)
    if len(run.sec) < crossing:
        raise RuntimeError(f"fewer than {crossing} section crossings within {t_max} s")
    return float(run.sec[crossing - 1, 0]), run.sec[crossing - 1, 1:].copy()


def cycle_crossings(arrays, y: np.ndarray, *, plane, method: str, rtol: float,
                    most: int = MAX_CYCLE_CROSSINGS) -> tuple[int, float]:
    """Crossings of the section per period of the cycle through ``y`` (a crossing), and
    the period (s): the first later crossing whose state is ``y`` again (1e-6 of its
    size)."""
    run = kernel.run(arrays, y, t_end=10.0, fs=1.0, method=method,
                     tolerances=Tolerances(rtol, 1e-14),
                     outputs=Outputs(section_points=most, t_record=1e-4), section=plane)
    size = np.maximum(np.abs(y), 1e-3 * np.max(np.abs(y)))
    for i, row in enumerate(run.sec):
        if np.all(np.abs(row[1:] - y) <= 1e-6 * size):
            return i + 1, float(row[0])
    raise RuntimeError(f"the orbit does not close within {most} section crossings")


def engine_floquet(model, *, transient: float, rtol: float = 1e-12,
                   step: float = FLOQUET_STEP) -> tuple[np.ndarray, float]:
    """Reference spectrum of a switch-law stick-slip cycle from the engine's Poincaré map.

    The engine (exact stick, located switches) integrates to the cycle; the Jacobian of
    the map over one period, from a crossing of ``rel_vel`` rising through the sliding
    speed to the crossing where the state comes back (:func:`cycle_crossings`), is taken
    by central differences (relative step ``step``); its eigenvalues are the Floquet
    multipliers but the flow's (1, absorbed by the section) and the stick collapse's (0;
    the differences' round-off puts it near 1e-11 / ``step``, below COLLAPSED_MULTIPLIER).
    Exponents ``log |mu| / T``, beside the flow direction's exact 0.

    Returns
    -------
    exponents : array (2n,)
        1/s, largest first: 0, the finite ones, then ``-inf`` for each multiplier below
        COLLAPSED_MULTIPLIER beyond the section's.
    period : float
        The cycle's period (s).
    """
    A = model_arrays(model)
    plane, method = rel_vel_section(model), resolve_method(model)
    y = poincare_return(A, initial_state(model), plane=plane, method=method,
                        t_max=transient + 10.0, skip=transient, rtol=rtol)[1]
    crossings, period = cycle_crossings(A, y, plane=plane, method=method, rtol=rtol)
    d = y.size
    size = np.maximum(np.abs(y), 1e-3 * np.max(np.abs(y)))
    M = np.empty((d, d))
    for i in range(d):
        dy = np.zeros(d)
        dy[i] = step * size[i]
        ends = [poincare_return(A, y + sign * dy, plane=plane, method=method, t_max=10.0,
                                skip=1e-4, rtol=rtol, crossing=crossings)[1]
                for sign in (1, -1)]
        M[:, i] = (ends[0] - ends[1]) / (2 * dy[i])
    mu = np.sort(np.abs(np.linalg.eigvals(M)))[::-1]
    print(f"  Poincare-map multipliers |mu| {mu} ({crossings} section crossings per period)")
    finite = mu[mu > COLLAPSED_MULTIPLIER][:d - 1]
    exponents = np.concatenate([[0.0], np.log(finite) / period,
                                np.full(d - 1 - finite.size, -np.inf)])
    return np.sort(exponents)[::-1], period


def switch_row(model_name: str, dt_factors: Sequence[float]) -> None:
    """Row 4: a switch-law spectrum with defaults against the engine's Floquet exponents,
    beside the fixed-step RK4 baseline.

    The reference: :func:`engine_floquet` (engine, rtol 1e-12). ``switch_lyapunov`` runs
    with its defaults (settled transient, until converged); the baseline
    (``benchmarks/switch_rk4.py``: RK4 in Python with located mode changes and saltation
    matrices, ratio estimate S(T)/T) 2 s after 1 s at each step factor x its default
    step, and 8 s after 2 s at its default step. Each is scored by the largest
    difference of the finite exponents from the reference (the same exponents must be
    -inf), with its CPU time.
    """
    model = preset(model_name)
    cpu, (reference, period) = timed(lambda: engine_floquet(model, transient=3.0),
                                     repeat=1, clock=time.process_time)
    print(f"  {model_name}: engine Floquet reference {np.round(reference, 4)} 1/s "
          f"(period {period * 1e3:.4g} ms, CPU {cpu:.2f} s)")
    finite = np.isfinite(reference)

    def error(exponents: np.ndarray) -> float:
        if not np.array_equal(np.isfinite(exponents), finite):
            return math.inf
        return float(np.max(np.abs(exponents[finite] - reference[finite])))

    switch_lyapunov(model, duration=0.1, transient=0.0)  # compile (or load) the kernel
    ours_cpu, ours = timed(lambda: switch_lyapunov(model), repeat=1, clock=time.process_time)
    ours_error = error(ours.exponents)
    print(f"  groanlab (defaults): CPU {ours_cpu:6.2f} s, exponents "
          f"{np.round(ours.exponents, 6)} +- {np.round(ours.uncertainties, 6)}, "
          f"stopped by {ours.stopped_by} after {ours.duration:.4g} s measured, "
          f"largest difference from the reference {ours_error:.3g} 1/s", flush=True)
    default = rk4_spectrum(model, duration=1e-3).dt
    runs = [(factor * default, 2.0, 1.0) for factor in dt_factors] + [(default, 8.0, 2.0)]
    for dt, duration, transient in runs:
        cpu, s = timed(functools.partial(rk4_spectrum, model, duration=duration,
                                         transient=transient, dt=dt),
                       repeat=1, clock=time.process_time)
        print(f"  RK4 step {dt:.3g} s, {duration:g} s after {transient:g} s: CPU "
              f"{cpu:6.2f} s (x{cpu / ours_cpu:.3g} groanlab's), exponents "
              f"{np.round(s.exponents, 4)}, largest difference from the reference "
              f"{error(s.exponents):.3g} 1/s (x{error(s.exponents) / max(ours_error, 1e-300):.3g}"
              " groanlab's)", flush=True)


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


def lorenz_row() -> None:
    """Row 1: the Lorenz spectrum over 200 time units, groanlab against solve_ivp."""
    duration = 200.0
    run = lambda: lyapunov_spectrum(lorenz_rhs, lorenz_jac, [1.0, 1.0, 1.0],  # noqa: E731
                                    params=LORENZ, duration=duration, transient=20.0, dt=0.1)
    ours_s, ours = timed(run, repeat=3, warmup=1)
    base_s, base = timed(lambda: scipy_lyapunov(duration), repeat=1)
    print(f"  exponents groanlab {np.round(ours.exponents, 3)}, scipy {np.round(base, 3)}")
    report(f"Lorenz Lyapunov spectrum, {duration:g} time units", ours_s, base_s,
           baseline="solve_ivp RK45 + QR")


def sweep_row(n_values: int, baseline_values: int, workers: int | None) -> None:
    """Row 3: a bifurcation sweep of ``n_values`` values against solve_ivp with events."""
    values = np.linspace(8.0, 14.0, n_values)
    model = preset("minimal-1dof", friction="tanh-exp", V=BELT_SPEED, **FRICTION)
    settings = RunSettings(duration=3.0, transient=3.0, section=Section("crossing"))
    # compile (or load) the kernels: the shape-specialised one is what sweeps of at least
    # SPECIALISE_FROM values run
    bifurcation(model, "F", values[:SPECIALISE_FROM], settings=settings, workers=1,
                progress=None)
    start = time.perf_counter()
    sweep = bifurcation(model, "F", values, settings=settings, workers=workers,
                        progress=None)
    ours_s = time.perf_counter() - start
    subsample = np.linspace(0, n_values - 1, baseline_values).round().astype(int)
    start = time.perf_counter()
    baseline_points = [scipy_sections(values[i], 3.0, 3.0) for i in subsample]
    base_s = (time.perf_counter() - start) * n_values / len(subsample)
    worst, compared = 0.0, 0
    for i, points in zip(subsample, baseline_points):  # chaotic values diverge: skip them
        ours_points = sweep.points[i].section
        if sweep.points[i].period == 1 and len(points) == len(ours_points):
            worst = max(worst, float(np.max(np.abs(points - ours_points))))
            compared += 1
    print(f"  period-1 values of the subsample compared: {compared}; largest section-point "
          f"difference {worst:.3g} m")
    report(f"{n_values}-value bifurcation sweep (baseline: {len(subsample)} values, "
           "extrapolated)", ours_s, base_s, baseline="solve_ivp RK45 + events")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--values", type=int, default=1000)
    parser.add_argument("--baseline-values", type=int, default=20)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--select", nargs="+", choices=("lorenz", "wei", "sweep", "switch"),
                        default=("lorenz", "wei", "sweep", "switch"), help="rows to run")
    parser.add_argument("--rtol", type=float, nargs="+", default=WEI_RTOLS,
                        help="groanlab tolerances of the wei-4dof row")
    parser.add_argument("--baseline-rtol", type=float, nargs="+", default=WEI_BASELINE_RTOLS,
                        help="solve_ivp tolerances of the wei-4dof row")
    args = parser.parse_args()
    if "lorenz" in args.select:
        lorenz_row()
    if "wei" in args.select:
        wei_spectrum_row(args.rtol, args.baseline_rtol)
    if "sweep" in args.select:
        sweep_row(args.values, args.baseline_values, args.workers)
    if "switch" in args.select:
        for name in SWITCH_MODELS:
            switch_row(name, SWITCH_DT_FACTORS)


if __name__ == "__main__":
    main()
