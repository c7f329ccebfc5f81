"""The simulation engine against scipy's solve_ivp (Python right-hand side), at matched accuracy.

Run: ``python benchmarks/bench_engine.py [--runs 1000] [--ensemble-duration 2]``
(``--ensemble-only``: only item 2; ``--kernels-only``, ``--devices-only``: below)

1. Per trajectory, a work-precision comparison: ``wei-4dof`` (0.2 s at 20 kHz) and a
   1-DOF stick-slip oscillator (``minimal-1dof`` with the smooth ``tanh-exp`` law, 1 s at
   2 kHz). The error is the largest deviation of ``rel_vel`` on the output grid from a
   DOP853 rtol 1e-12 reference, over the range of ``rel_vel``. The engine, twice
   (``groanlab.simulate``: the whole call, recording and features included; and
   ``groanlab.trajectory``: the states on the grid, as ``solve_ivp`` returns them; both
   with the default ``method="auto"``), and ``solve_ivp`` RK45 and LSODA each run over
   the whole of the same tolerance ladder (three per decade from 1e-5 to 1e-11, ``atol =
   rtol 1e-4``; a tighter tolerance can be cheaper where ``auto`` changes method); for
   each target error every method is charged its cheapest run that reaches it (matched
   accuracy), and the ratio of those times is printed. Times are per call in blocks of consecutive
   calls (``_util.per_call``, as ``timeit``), the same for every method.
2. A warm ensemble of ``wei-4dof`` runs (F_N = 300..2000 N, features only) on every core.
3. Right-hand-side evaluations per second: the numba ``rhs`` in a loop, the engine's
   evaluations per second inside the integrator, and the Python right-hand side.
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import sys
import time
from pathlib import Path

import numba
import numpy as np
from scipy.integrate import solve_ivp

import groanlab as gl
from groanlab.engine import kernel
from groanlab.engine.arrays import model_arrays, rhs
from groanlab.engine.dopri import field_of_size, smooth_field
from groanlab.engine.kernel import F_REJECTED, F_RHS, F_STEPS, SPECIALISE_FROM, Outputs
from groanlab.engine.rodas import _factor, _solve
from groanlab.engine.simulate import resolve_method
from groanlab.engine.work import work_arrays
from groanlab.models.friction import fast_tanh, mu_scalar

sys.path.insert(0, str(Path(__file__).parent))
from _util import per_call, report, timed

#: Tolerances tried by every method (three per decade).
LADDER = tuple(10.0 ** (-k / 3) for k in range(15, 34))
#: Target errors (max |rel_vel - reference| / range of rel_vel).
TARGETS = (1e-5, 1e-6, 1e-7, 1e-8)


def python_rhs(model):
    """A plain Python right-hand side (numpy on small arrays), as a scipy user writes it."""
    (c,) = model.contacts
    Mi = np.linalg.inv(model.M)
    MiK, MiC, MiB = Mi @ model.K, Mi @ model.C, Mi @ c.B
    co = c.coefficients
    n = model.n_dof

    def f(t, z):
        v = z[n:]
        vr = c.w @ v + c.v_drive
        mu = co["mu_k"] * (1 + (1 / co["xi"] - 1) * math.exp(-co["alpha"] * abs(vr))) * \
            math.tanh(co["sigma"] * vr)
        return np.concatenate([v, -MiK @ z[:n] - MiC @ v + MiB * (mu * c.normal_force)])
    return f


def rel_vel_of(model, Z):
    (c,) = model.contacts
    return Z[:, model.n_dof:] @ c.w + c.v_drive


def case(label, model, duration, fs):
    """Work-precision of the engine and of solve_ivp RK45/LSODA; ratios at matched error."""
    t = np.arange(math.floor(duration * fs) + 1) / fs
    f = python_rhs(model)
    z0 = np.zeros(2 * model.n_dof)
    ref = solve_ivp(f, (0, t[-1]), z0, method="DOP853", rtol=1e-12, atol=1e-15, t_eval=t)
    v_ref = rel_vel_of(model, ref.y.T)
    scale = np.ptp(v_ref)

    def err(v):
        return float(np.max(np.abs(v - v_ref)) / scale)

    # each run returns (error, statistics) from a result computed in the timed call only
    def engine(rtol):
        rec = gl.simulate(model, duration=duration, fs=fs, rtol=rtol, atol=rtol * 1e-4)
        return lambda: (err(rec["rel_vel"].values / _rel_scale(model)), rec.meta["simulation"])

    def states(rtol):
        tr = gl.trajectory(model, duration=duration, fs=fs, rtol=rtol, atol=rtol * 1e-4)
        return lambda: (err(rel_vel_of(model, tr.y)), tr.stats)

    def baseline(method, rtol):
        sol = solve_ivp(f, (0, t[-1]), z0, method=method, rtol=rtol, atol=rtol * 1e-4,
                        t_eval=t)
        return lambda: (err(rel_vel_of(model, sol.y.T)), sol)

    gl.simulate(model, duration=duration, fs=fs)  # compile / warm
    curves = {"simulate": [], "trajectory": [], "RK45": [], "LSODA": []}
    for name, run in (("simulate", engine), ("trajectory", states)):
        for rtol in LADDER:
            seconds, done = per_call(lambda rtol=rtol, run=run: run(rtol))
            e, sim = done()
            curves[name].append((rtol, e, seconds,
                                 f"{sim['method']}, {sim['steps']} steps "
                                 f"({sim['rodas_steps']} Rodas5P)"))
    for method in ("RK45", "LSODA"):
        for rtol in LADDER:
            first, done = timed(lambda m=method, rtol=rtol: baseline(m, rtol), repeat=1)
            seconds = first if first > 0.5 else min(first, per_call(
                lambda m=method, rtol=rtol: baseline(m, rtol), repeat=2)[0])
            e, sol = done()
            curves[method].append((rtol, e, seconds, f"{sol.nfev} evaluations"))
            if seconds > 60:
                break
    for name, points in curves.items():
        print(f"{label}: {name:6s} " + "; ".join(
            f"rtol {r:.1e}: error {e:.1e} in {s * 1e3:.1f} ms" for r, e, s, _ in points))
    for target in TARGETS:
        best = {}
        for name, points in curves.items():
            ok = [p for p in points if p[1] <= target]
            best[name] = min(ok, key=lambda p: p[2]) if ok else None
        for ours in ("simulate", "trajectory"):
            if best[ours] is None:
                continue
            r, e, ours_s, what = best[ours]
            print(f"{label}, error <= {target:.0e}: gl.{ours} rtol {r:.1e} (error {e:.1e}, "
                  f"{what})")
            for method in ("RK45", "LSODA"):
                if best[method] is None:
                    print(f"  vs {method}: not reached on the ladder")
                    continue
                rb, eb, base_s, what_b = best[method]
                report(f"  {label}: gl.{ours} vs {method} at error <= {target:.0e}", ours_s,
                       base_s, baseline=f"solve_ivp {method} rtol {rb:.1e} (error {eb:.1e}, "
                       f"{what_b})")


def _rel_scale(model):
    # rel_vel sensors are in m/s at the friction radius; the state-space v_rel is w.q' + v_d
    sensor = model.sensors["rel_vel"]
    (c,) = model.contacts
    return float(sensor.offset / c.v_drive)


@numba.njit(cache=True)
def _rhs_loop(A, z, out, count):
    total = 0.0
    for i in range(count):
        z[5] = 1e-9 * i
        rhs(z, A, out)
        total += out[6]
    return total


def rhs_rates(model):
    A = model_arrays(model)
    z, out = np.zeros(2 * model.n_dof), np.zeros(2 * model.n_dof)
    _rhs_loop(A, z, out, 10)
    count = 5_000_000
    loop_s, _ = timed(lambda: _rhs_loop(A, z, out, count), repeat=3)
    f = python_rhs(model)
    py_count = 20_000
    py_s, _ = timed(lambda: [f(0.0, z) for _ in range(py_count)], repeat=3)
    rec = gl.simulate(model, duration=0.2, fs=1000.0)
    sim_s, rec = timed(lambda: gl.simulate(model, duration=0.2, fs=1000.0), repeat=3)
    n_rhs = rec.meta["simulation"]["rhs_evaluations"]
    print(f"rhs evaluations/s: numba rhs loop {count / loop_s / 1e6:.1f} M/s, inside the "
          f"integrator {n_rhs / sim_s / 1e6:.2f} M/s, Python rhs {py_count / py_s / 1e6:.3f} "
          f"M/s (ratio loop/Python x{(count / loop_s) / (py_count / py_s):.0f})")


def ensemble_kernels(model, values, duration):
    """CPU ms per run on one thread: SPECIALISE_FROM - 1 runs (the shape-generic kernel)
    against SPECIALISE_FROM runs (the per-shape kernel), both warm."""
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    per_run = {}
    try:
        for n in (SPECIALISE_FROM - 1, SPECIALISE_FROM):
            picked = values[:: max(1, values.size // n)][:n]
            gl.simulate_ensemble(model, param="F_N", values=picked, duration=0.01)
            cpu0 = time.process_time()
            gl.simulate_ensemble(model, param="F_N", values=picked, duration=duration,
                                 transient=duration / 2, rtol=1e-6, atol=1e-10)
            per_run[n] = (time.process_time() - cpu0) / n * 1e3
    finally:
        numba.set_num_threads(threads)
    print(f"ensemble kernels, one thread: {SPECIALISE_FROM - 1} runs (shape-generic) "
          f"{per_run[SPECIALISE_FROM - 1]:.1f} ms CPU per run, {SPECIALISE_FROM} runs "
          f"(per-shape) {per_run[SPECIALISE_FROM]:.1f} ms CPU per run")


def ensemble(runs, duration):
    model = gl.preset("wei-4dof")
    values = np.linspace(300.0, 2000.0, runs)
    ensemble_kernels(model, values, duration)
    # compile (or load) the shape-specialised kernel that ensembles of this size run
    gl.simulate_ensemble(model, param="F_N", values=values[:SPECIALISE_FROM], duration=0.01)
    start, cpu0 = time.perf_counter(), time.process_time()
    out = gl.simulate_ensemble(model, param="F_N", values=values, duration=duration,
                               transient=duration / 2, rtol=1e-6, atol=1e-10)
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu0
    freq = out.features["stick_slip_frequency_hz"]
    print(f"ensemble: {runs} runs of wei-4dof x {duration:g} s (rtol 1e-6) on "
          f"{numba.get_num_threads()} threads: {elapsed:.2f} s wall, {cpu:.2f} s CPU "
          f"({cpu / runs * 1e3:.1f} ms CPU per run; target 1000 x 2 s in < 15 s wall); "
          f"stick-slip frequency {np.nanmin(freq):.0f}-{np.nanmax(freq):.0f} Hz; "
          f"load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}")


#: The kernels' cases: (label, preset, friction, duration s, fs Hz, rtol).
KERNEL_CASES = (
    ("wei-4dof 0.2 s at 20 kHz, rtol 1e-8", "wei-4dof", None, 0.2, 20000.0, 1e-8),
    ("wei-4dof 0.2 s at 20 kHz, rtol 1e-6", "wei-4dof", None, 0.2, 20000.0, 1e-6),
    ("stiff 1-DOF belt 1 s at 2 kHz, rtol 1e-8", "minimal-1dof", "tanh-exp", 1.0, 2000.0, 1e-8),
    ("stiff 1-DOF belt 1 s at 2 kHz, rtol 1e-9", "minimal-1dof", "tanh-exp", 1.0, 2000.0, 1e-9),
    ("Coulomb 1-DOF belt 2 s at 500 Hz, rtol 1e-8", "minimal-1dof", None, 2.0, 500.0, 1e-8),
)


def _kernel_run(arrays, y0, ns, fs, method, rtol, specialised):
    return kernel.run(arrays, y0, t_end=(ns - 1) / fs, fs=fs, method=method,
                      tolerances=kernel.Tolerances(rtol, rtol * 1e-4),
                      outputs=Outputs(samples=ns), specialised=specialised)


def kernels(repeat):
    """The shape-generic kernel (single runs) against the kernel compiled for the model's
    shape (ensembles, sweeps): one ``trajectory``-like run each (states and stick flags
    on the output grid), alternately in blocks, CPU time of this process per run."""
    for label, name, friction, duration, fs, rtol in KERNEL_CASES:
        model = gl.preset(name, friction=friction) if friction else gl.preset(name)
        arrays = model_arrays(model)
        ns = math.floor(duration * fs + 1e-9) + 1
        y0 = np.zeros(2 * model.n_dof)
        method = resolve_method(model, "auto")

        run = functools.partial(_kernel_run, arrays, y0, ns, fs, method, rtol)

        generic, special = run(False), run(True)
        best = {False: math.inf, True: math.inf}
        for _ in range(repeat):
            for specialised in (False, True):
                best[specialised] = min(best[specialised], per_call(
                    functools.partial(run, specialised), clock=time.process_time)[0])
        same = np.array_equal(generic.out_y, special.out_y)
        scale = np.max(np.abs(special.out_y), axis=0)
        rel = float(np.max(np.abs(generic.out_y - special.out_y) / np.where(scale > 0, scale,
                                                                              1.0)))
        counts = [int(r.feat[k]) for r in (generic, special) for k in (F_STEPS, F_REJECTED, F_RHS)]
        print(f"kernels, {label}: shape-generic {best[False] * 1e3:.3f} ms, per-shape "
              f"{best[True] * 1e3:.3f} ms CPU (generic x{best[False] / best[True]:.2f}); "
              f"states {'bit-identical' if same else f'within {rel:.1e} of the range'}; "
              f"steps/rejected/evaluations {counts[:3]} vs {counts[3:]}")


@numba.njit(inline="always", error_model="numpy")
def _field_of_size(A, z, K, s, R, n):
    """:func:`groanlab.engine.dopri.smooth_field` with the number of DOF ``n`` an argument
    (a constant where the caller passes one): what a literal-size right-hand side gains."""
    coef = A.coef
    for j in range(R.size):
        vr = A.vd[j]
        for k in range(n):
            vr += A.W[j, k] * z[n + k]
        R[j] = mu_scalar(A.law[j], coef[j, 0], coef[j, 1], coef[j, 2], coef[j, 3], vr)
    field_of_size(A, z, K, s, R, n)


@numba.njit(_nrt=False, error_model="numpy")
def _rhs_stages(A, y0, sizes, count, constant_n):
    """``count`` stages of the smooth right-hand side on the kernel's work arrays (each
    stage's state moved by its result, so nothing is hoisted): as the kernel evaluates
    them, or (``constant_n``) with the number of DOF a constant (1 or 4)."""
    w = work_arrays(sizes)
    for i in range(y0.size):
        w.y[i] = y0[i]
    n = y0.size // 2
    total = 0.0
    for _ in range(count):
        if not constant_n:
            smooth_field(A, w.y, w.K, 1, w.R)
        elif n == 1:
            _field_of_size(A, w.y, w.K, 1, w.R, 1)
        else:
            _field_of_size(A, w.y, w.K, 1, w.R, 4)
        total += w.K[1, w.y.size - 1]
        for i in range(w.y.size):
            w.y[i] += 1e-30 * total
    return total


def rhs_stage():
    """Where the shape-generic kernel loses: one stage of the smooth right-hand side with
    the sizes at run time, with the number of DOF a constant, and on the per-shape work
    arrays (sizes constant: loops unrolled, the state in registers), CPU time."""
    count = 300_000
    for label, model in (("wei-4dof", gl.preset("wei-4dof")),
                         ("1-DOF belt", gl.preset("minimal-1dof", friction="tanh-exp"))):
        arrays = model_arrays(model)
        n2 = 2 * model.n_dof
        y0 = np.full(n2, 1e-4)
        y0[n2 // 2:] = 1e-3
        times = []
        for sizes, constant_n in ((kernel.sizes_of(n2, 1), False), (kernel.sizes_of(n2, 1), True),
                                  (kernel.sizes_of(n2, 1, specialised=True), False)):
            _rhs_stages(arrays, y0, sizes, 10, constant_n)
            stages = functools.partial(_rhs_stages, arrays, y0, sizes, count, constant_n)
            times.append(timed(stages, repeat=7, clock=time.process_time)[0] / count * 1e9)
        print(f"kernels, one stage of the smooth right-hand side, {label}: sizes at run time "
              f"{times[0]:.1f} ns, the DOF a constant {times[1]:.1f} ns, per-shape work arrays "
              f"{times[2]:.1f} ns (CPU)")


@numba.njit(cache=True)
def _tanh_chain(count, x, scale, shift, libm):
    """A dependent chain of tanh evaluations (each input the last output): latency."""
    total = 0.0
    for _ in range(count):
        t = math.tanh(x) if libm else fast_tanh(x)
        x = scale * t + shift
        total += t
    return total


@numba.njit(cache=True, inline="always")
def _factor_dividing(G, piv):
    """:func:`groanlab.engine.rodas._factor` with U's pivots kept (divisions)."""
    n = G.shape[0]
    for k in range(n):
        p = k
        big = abs(G[k, k])
        for i in range(k + 1, n):
            if abs(G[i, k]) > big:
                p, big = i, abs(G[i, k])
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                G[k, j], G[p, j] = G[p, j], G[k, j]
        pivot = G[k, k]
        for i in range(k + 1, n):
            G[i, k] /= pivot
            lik = G[i, k]
            for j in range(k + 1, n):
                G[i, j] -= lik * G[k, j]
    return True


@numba.njit(cache=True, inline="always")
def _solve_dividing(G, piv, b):
    """:func:`groanlab.engine.rodas._solve` dividing by U's pivots."""
    n = G.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= G[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= G[i, j] * b[j]
        b[i] = s / G[i, i]


@numba.njit(cache=True)
def _rodas_solves(G0, count, reciprocal):
    """One LU and Rodas5P's eight solves per step, each solve's input the last output."""
    n = G0.shape[0]
    G, piv, b = np.empty((n, n)), np.empty(n, dtype=np.int64), np.ones(n)
    total = 0.0
    for _ in range(count):
        G[:, :] = G0
        if reciprocal:
            _factor(G, piv)
        else:
            _factor_dividing(G, piv)
        for _ in range(8):
            if reciprocal:
                _solve(G, piv, b)
            else:
                _solve_dividing(G, piv, b)
            b[0] += 1.0
        total += b[0]
        b[:] = 1.0
    return total


def devices():
    """Each speed device of the engine against the plain form, as it runs today."""
    count = 2_000_000
    for label, x, scale, shift in (("|x| <= 1 (stick)", 0.3, 0.8, 0.05),
                                   ("|x| > 1 (slip)", 3.0, 0.5, 2.5)):
        times = {}
        for libm in (False, True):
            _tanh_chain(10, x, scale, shift, libm)
            chain = functools.partial(_tanh_chain, count, x, scale, shift, libm)
            times[libm], _ = timed(chain, repeat=5, clock=time.process_time)
        print(f"devices, tanh in a dependent chain, {label}: fast_tanh "
              f"{times[False] / count * 1e9:.1f} ns, libm tanh {times[True] / count * 1e9:.1f} "
              f"ns per evaluation (CPU)")
    grid = np.linspace(-19.5, 19.5, 400_001)
    worst = max(abs(fast_tanh(v) - math.tanh(v)) / max(abs(math.tanh(v)), 1e-300)
                for v in grid[::97])
    print(f"devices, fast_tanh against libm on [-19.5, 19.5]: within {worst:.1e} relative")
    steps = 200_000
    for n in (1, 4):
        rng = np.random.default_rng(1)
        G0 = np.eye(n) * 4.0 + rng.uniform(-1, 1, (n, n))
        times = {}
        for reciprocal in (True, False):
            _rodas_solves(G0, 10, reciprocal)
            solves = functools.partial(_rodas_solves, G0, steps, reciprocal)
            times[reciprocal], _ = timed(solves, repeat=5, clock=time.process_time)
        print(f"devices, Rodas5P's LU and 8 solves, {n} DOF: reciprocal pivots "
              f"{times[True] / steps * 1e9:.0f} ns, dividing {times[False] / steps * 1e9:.0f} "
              f"ns per step (CPU)")
    high_order()


def high_order():
    """DOP853 against Dormand-Prince 5(4) on wei-4dof at matched error (auto's switch at
    rtol <= 5e-9): the cheapest rtol of each method on the ladder that reaches each target."""
    model, duration, fs = gl.preset("wei-4dof"), 0.2, 20000.0
    t = np.arange(math.floor(duration * fs) + 1) / fs
    ref = solve_ivp(python_rhs(model), (0, t[-1]), np.zeros(2 * model.n_dof), method="DOP853",
                    rtol=1e-12, atol=1e-15, t_eval=t)
    v_ref = rel_vel_of(model, ref.y.T)
    scale = np.ptp(v_ref)
    for target in (1e-6, 1e-7, 1e-8):
        best = {}
        for method in ("dopri5", "dop853"):
            for rtol in LADDER[3:]:
                def run(m=method, r=rtol):
                    return gl.trajectory(model, duration=duration, fs=fs, rtol=r, atol=r * 1e-4,
                                         method=m)
                tr = run()
                e = float(np.max(np.abs(rel_vel_of(model, tr.y) - v_ref)) / scale)
                if e <= target:
                    seconds, _ = per_call(run, clock=time.process_time)
                    if method not in best or seconds < best[method][0]:
                        best[method] = (seconds, rtol, e)
        print(f"devices, wei-4dof 0.2 s, error <= {target:.0e}: " + "; ".join(
            f"{m} rtol {r:.1e} (error {e:.1e}) {s * 1e3:.2f} ms" for m, (s, r, e) in best.items())
            + " (CPU)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--ensemble-duration", type=float, default=2.0)
    parser.add_argument("--kernels-only", action="store_true",
                        help="only the shape-generic kernel against the per-shape one")
    parser.add_argument("--devices-only", action="store_true",
                        help="only the speed devices against their plain forms")
    parser.add_argument("--ensemble-only", action="store_true",
                        help="only the ensemble (wall and CPU time)")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    print(f"load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    if args.ensemble_only:
        ensemble(args.runs, args.ensemble_duration)
        return
    if not args.kernels_only:
        devices()
    if args.devices_only:
        return
    kernels(args.repeat)
    rhs_stage()
    if args.kernels_only:
        return
    case("wei-4dof 0.2 s", gl.preset("wei-4dof"), 0.2, 20000.0)
    case("1-DOF stick-slip (tanh-exp) 1 s", gl.preset("minimal-1dof", friction="tanh-exp"),
         1.0, 2000.0)
    rhs_rates(gl.preset("wei-4dof"))
    ensemble(args.runs, args.ensemble_duration)


if __name__ == "__main__":
    main()
