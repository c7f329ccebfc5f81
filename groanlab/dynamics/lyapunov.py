"""Lyapunov spectra of ODEs ``x' = rhs(t, x, p)`` with Jacobian ``jac(t, x, p)``.

:func:`lyapunov_spectrum` integrates the state and the tangent vectors with an adaptive
Dormand-Prince 5(4) (:mod:`groanlab.dynamics.tangent`), re-orthonormalises them by QR
on a time grid and fits each exponent as the bump-weighted least-squares slope of its
accumulated log stretch (:mod:`groanlab.dynamics.growth`: super-convergent on a regular
motion), with a batch-means standard error, over the record's last half: during the
first the tangent vectors still turn towards the Oseledets directions (the mixing of two
exponents decays like ``exp(-(lambda_i - lambda_j) t)``, 0.2 s for wei-4dof's 0 and
-4.7 1/s), which inflates an early batch by O(1 / batch length). Exponents closer than
the convergence target are one exponent of multiplicity m
(:func:`groanlab.dynamics.growth.tie_degenerate`). By default
it runs until every exponent's standard error is at most
``CONVERGENCE_FRACTION * max(|lambda_1|, LAMBDA_FLOOR)`` or the next doubling of the
record would overrun ``WALL_BUDGET`` seconds of compute (``stopped_by``: ``"converged"``
or ``"budget"``; ``"duration"`` for a fixed ``duration``). :func:`run_spectrum` is the
loop, shared with models (:func:`groanlab.dynamics.model_lyapunov.model_lyapunov`).

Beside the exponents it reports ``jacobian_trace_mean``, the fitted growth rate of
``int tr J dt`` along the same trajectory: the sum of a full spectrum must equal it
(Liouville), a check on every run. Exponents are in 1/(unit of t), i.e. 1/s, sorted,
largest first.

Example (Lorenz)::

    def rhs(t, x, p):
        return np.array([p[0] * (x[1] - x[0]), x[0] * (p[1] - x[2]) - x[1],
                         x[0] * x[1] - p[2] * x[2]])
    spectrum = lyapunov_spectrum(rhs, jac, [1.0, 1.0, 1.0], params=[10, 28, 8 / 3],
                                 transient=20)
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from groanlab.dynamics.growth import N_BATCHES, N_BATCHES_REGULAR, fit_growth, tie_degenerate
from groanlab.dynamics.tangent import bind
from groanlab.errors import GroanlabWarning, ParameterError

#: Convergence: every standard error <= CONVERGENCE_FRACTION * max(|lambda_1|, LAMBDA_FLOOR).
CONVERGENCE_FRACTION = 0.05
LAMBDA_FLOOR = 0.1
#: Compute budget of a run until converged (s of wall time).
WALL_BUDGET = 60.0
#: Default QR interval: QR_SPACING / spectral radius of the Jacobian at the start.
QR_SPACING = 10.0
#: Fewest QR rows a fit uses (before it may stop).
MIN_ROWS = 8 * N_BATCHES
#: Fraction of the record left out of the fit while the tangent vectors align.
ALIGNMENT_FRACTION = 0.5
#: Integrator tolerances on the state (the tangent vectors use rtol on both).
RTOL, ATOL = 1e-8, 1e-12
#: Running estimates kept for the convergence history.
N_HISTORY = 200
MAX_STEPS_PER_ROW = 1_000_000


@dataclass(frozen=True)
class LyapunovSpectrum:
    """Lyapunov exponents of one trajectory.

    Attributes
    ----------
    exponents : array
        1/s, sorted, largest first (``-inf``: a collapsed direction).
    uncertainties : array
        Standard error of each exponent (1/s, same order).
    jacobian_trace_mean : float
        Mean of ``tr J`` over the measured interval (1/s); equals the sum of a full
        spectrum.
    duration, transient, dt : float
        Measured interval, discarded transient and QR interval (s).
    stopped_by : str
        ``"converged"``, ``"budget"`` (wall budget spent first) or ``"duration"``.
    history : array (m, k + 1)
        ``(t, running estimates)`` rows: the convergence of each exponent.
    final_state : array
        State at the end (continue a sweep from it).
    backend : str
        ``"numba"`` or ``"python"``.
    notes : list of str
        What the method did that a reader must know.
    """

    exponents: np.ndarray
    uncertainties: np.ndarray
    jacobian_trace_mean: float
    duration: float
    transient: float
    dt: float
    stopped_by: str
    history: np.ndarray
    final_state: np.ndarray
    backend: str
    notes: list[str] = field(default_factory=list)
    compute_s: float = 0.0

    @property
    def sum(self) -> float:
        """Sum of the exponents (1/s)."""
        return float(np.sum(self.exponents))

    @property
    def maximal(self) -> float:
        """The largest exponent (1/s)."""
        return float(self.exponents[0])

    def to_dict(self) -> dict:
        """The JSON of ``groanlab lyapunov`` (``-inf`` becomes ``null``)."""
        return {"exponents": list(self.exponents), "uncertainties": list(self.uncertainties),
                "collapsed_dimensions": int(np.sum(np.isneginf(self.exponents))),
                "jacobian_trace_mean": self.jacobian_trace_mean, "sum": self.sum,
                "full_spectrum": len(self.exponents) == len(self.final_state),
                "duration": self.duration, "transient": self.transient, "dt": self.dt,
                "stopped_by": self.stopped_by, "compute_s": self.compute_s,
                "backend": self.backend,
                "history": {"t": list(self.history[:, 0]),
                            "exponents": self.history[:, 1:].tolist()},
                "notes": list(self.notes)}


#: Compiled kernels of user functions already seen in this process: (rhs, jac) -> kernel.
_COMPILED: dict[tuple[Callable, Callable], Callable] = {}


def _jit(fn: Callable) -> Callable:
    if isinstance(fn, numba.core.registry.CPUDispatcher):
        return fn
    return numba.njit(fn)


def _compiled_kernel(rhs: Callable, jac: Callable) -> Callable:
    """The numba kernel bound to ``rhs``/``jac``, compiled once per process."""
    key = (rhs, jac)
    if key not in _COMPILED:
        _COMPILED[key] = bind(_jit(rhs), _jit(jac), jit=True)
    return _COMPILED[key]


def check_time(name: str, value: float | None, *, positive: bool = True) -> float | None:
    """``value`` as a float of seconds, or a ParameterError naming it."""
    if value is None:
        return None
    value = float(value)
    if not math.isfinite(value) or value < 0 or (positive and value == 0):
        kind = "positive" if positive else "non-negative"
        raise ParameterError(f"{name} = {value} must be a {kind} number of seconds")
    return value


def convergence_target(rates: np.ndarray) -> float:
    """Largest standard error (1/s): CONVERGENCE_FRACTION * max(|lambda_1|, LAMBDA_FLOOR)."""
    finite = rates[np.isfinite(rates)]
    top = abs(float(finite.max())) if finite.size else 0.0
    return CONVERGENCE_FRACTION * max(top, LAMBDA_FLOOR)


def converged(rates: np.ndarray, errors: np.ndarray) -> bool:
    """Whether every finite exponent's standard error meets the convergence target."""
    finite = np.isfinite(rates)
    return bool(np.all(errors[finite] <= convergence_target(rates)))


def fit_record(rows: np.ndarray, k: int, *, regular: bool = False
               ) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Exponents, standard errors and mean trace from the QR rows ``(t, S_1..S_k, s)``.

    The first ``ALIGNMENT_FRACTION`` of the rows is left out; ``regular`` (a periodic
    orbit or an equilibrium) takes ``N_BATCHES_REGULAR`` batches, else ``N_BATCHES``.

    Returns
    -------
    rates, errors : arrays (k,)
        Unsorted (1/s); degenerate groups tied (:func:`tie_degenerate`).
    trace_mean : float
        Fitted growth of ``int tr J dt`` (1/s).
    n_rows : int
        Rows fitted.
    """
    kept = rows[int(ALIGNMENT_FRACTION * len(rows)):]
    n_batches = N_BATCHES_REGULAR if regular else N_BATCHES
    t, S = kept[:, 0], kept[:, 1:k + 1]
    rates, errors = fit_growth(t, S, n_batches)
    rates, errors = tie_degenerate(t, S, rates, errors, convergence_target(rates), n_batches)
    trace_mean = float(fit_growth(t, kept[:, k + 1:k + 2], n_batches)[0][0])
    return rates, errors, trace_mean, len(kept)


def _history(rows: np.ndarray, k: int) -> np.ndarray:
    pick = np.unique(np.linspace(0, len(rows) - 1, min(N_HISTORY, len(rows))).astype(int))
    t = rows[pick, 0] - rows[0, 0] + (rows[1, 0] - rows[0, 0] if len(rows) > 1 else 0.0)
    return np.column_stack([t, rows[pick, 1:k + 1] / np.maximum(t, 1e-300)[:, None]])


def _record_length(t: np.ndarray, qr_dt: float) -> float:
    """Measured time (s) of rows at times ``t``: their count times their mean spacing
    (``qr_dt`` for a single row)."""
    if len(t) < 2:
        return float(qr_dt)
    return float((t[-1] - t[0]) * len(t) / (len(t) - 1))


def run_spectrum(kernel: Callable, x0: np.ndarray, p, *, k: int, qr_dt: float,
                 duration: float | None, transient: float, t0: float = 0.0,
                 rtol: float = RTOL, atol: float = ATOL, budget: float = WALL_BUDGET,
                 scale: np.ndarray | None = None, regular: bool = False
                 ) -> tuple[np.ndarray, np.ndarray, float, float, str, np.ndarray,
                            np.ndarray, float]:
    """The measurement loop: transient, then QR rows until converged, budget or duration.

    ``scale`` (d,) is the diagonal metric of the tangent vectors
    (:func:`groanlab.dynamics.tangent.tangent_kernel`); default ones. ``regular``: the
    trajectory is known periodic (the error model of :func:`fit_record`).

    Returns
    -------
    rates, errors : arrays (k,)
        Unsorted exponents and standard errors (1/s).
    trace_mean : float
    measured : float
        Measured time (s).
    stopped_by : str
    history : array
    x : array
        Final state.
    compute : float
        Wall time spent (s), the kernel's compilation left out.
    """
    d = x0.size
    x, t, h = x0.copy(), float(t0), qr_dt / 10
    scale = np.ones(d) if scale is None else np.asarray(scale, dtype=np.float64)
    kernel(x, np.eye(d)[:, :k].copy(), p, scale, t, h, rtol, atol, qr_dt, 0, 0)  # compile
    start = time.perf_counter()
    if transient > 0:
        n = max(round(transient / qr_dt), 1)
        x, _, t, h, _, steps = kernel(x, np.eye(d)[:, :k].copy(), p, scale, t, h, rtol, atol,
                                      transient / n, n, MAX_STEPS_PER_ROW * n)
        if steps < 0:
            raise ParameterError("lyapunov: the trajectory diverged during the transient")
    Q = np.eye(d)[:, :k].copy()
    chunks, offset = [], np.zeros(k + 1)
    total = 0 if duration is None else max(round(duration / qr_dt), 1)
    chunk = MIN_ROWS if duration is None else total
    stopped_by = "duration"
    while True:
        x, Q, t, h, rows, steps = kernel(x, Q, p, scale, t, h, rtol, atol, qr_dt, chunk,
                                         MAX_STEPS_PER_ROW * chunk)
        rows = rows.copy()
        rows[:, 1:] += offset
        chunks.append(rows)
        if steps < 0:
            raise ParameterError(f"lyapunov: the trajectory became non-finite (or took too "
                                 f"many steps) at t = {t:.6g} s")
        offset = rows[-1, 1:].copy()
        all_rows = np.concatenate(chunks)
        rates, errors, trace_mean, n_fitted = fit_record(all_rows, k, regular=regular)
        if duration is not None:
            break
        if converged(rates, errors) and n_fitted >= MIN_ROWS:
            stopped_by = "converged"
            break
        if 2 * (time.perf_counter() - start) > budget:  # doubling would overrun it
            stopped_by = "budget"
            break
        chunk = len(all_rows)  # double the record
    return (rates, errors, trace_mean, _record_length(all_rows[:, 0], qr_dt),
            stopped_by, _history(all_rows, k), x, time.perf_counter() - start)


def default_qr_interval(J0: np.ndarray) -> float:
    """QR interval (s): QR_SPACING over the spectral radius of ``J0`` (1 if it is 0)."""
    radius = float(np.max(np.abs(np.linalg.eigvals(J0)))) if J0.size else 0.0
    return QR_SPACING / radius if radius > 0 else 1.0


def spectrum_from(result: tuple, *, transient: float, qr_dt: float, backend: str,
                  notes: list[str]) -> LyapunovSpectrum:
    """A sorted :class:`LyapunovSpectrum` from :func:`run_spectrum`'s result."""
    rates, errors, trace_mean, measured, stopped_by, history, x, compute = result
    if np.any(np.isnan(rates) | (np.isinf(errors) & np.isfinite(rates))):
        rows = max(round(measured / qr_dt), 1)
        fitted = rows - int(ALIGNMENT_FRACTION * rows)
        warnings.warn(GroanlabWarning(
            f"lyapunov: the {measured:.3g} s record ({fitted} QR intervals of {qr_dt:.3g} s "
            "fitted) is too short to fit growth rates with standard errors: give a longer "
            "--duration, or none to run until converged"), stacklevel=2)
    order = np.argsort(-rates, kind="stable")
    notes = [*notes, f"fitted over the last {1 - ALIGNMENT_FRACTION:.0%} of the "
                     f"{measured:.4g} s record (the tangent vectors align during the first)"]
    return LyapunovSpectrum(rates[order], errors[order], trace_mean, measured, transient,
                            qr_dt, stopped_by, history, np.asarray(x), backend, notes,
                            compute)


def lyapunov_spectrum(rhs: Callable, jac: Callable, x0: Sequence[float], *,
                      params: Sequence[float] = (), duration: float | None = None,
                      dt: float | None = None, transient: float = 0.0,
                      n_exponents: int | None = None, t0: float = 0.0, jit: bool = True,
                      rtol: float = RTOL, atol: float = ATOL,
                      budget: float = WALL_BUDGET) -> LyapunovSpectrum:
    """Lyapunov spectrum of ``x' = rhs(t, x, p)`` (adaptive tangent integration + QR).

    Parameters
    ----------
    rhs : callable ``(t, x, p) -> array (d,)``
        Right-hand side; ``p`` is ``params`` as a float64 array.
    jac : callable ``(t, x, p) -> array (d, d)``
        Jacobian ``d rhs / d x``.
    x0 : sequence of float (d,)
        Initial state.
    params : sequence of float
        Parameters passed as ``p``.
    duration : float, optional
        Measured interval (s) after the transient; default: until converged (every
        standard error <= 0.05 max(|lambda_1|, 0.1 1/s)) or ``budget`` s of compute.
    dt : float, optional
        QR re-orthonormalisation interval (s); default 10 / spectral radius of the
        Jacobian at ``x0``. The integration step is adaptive.
    transient : float
        Interval integrated first and discarded (s).
    n_exponents : int, optional
        How many exponents (default: all d); 1 gives the maximal exponent alone.
    t0 : float
        Start time (s).
    jit : bool
        Try to numba-compile ``rhs`` and ``jac`` (fall back to Python if they do not
        compile).
    rtol, atol : float
        Tolerances of the state (the tangent vectors are held to ``rtol``).
    budget : float
        Wall-time budget (s) of a run until converged.

    Returns
    -------
    LyapunovSpectrum

    Raises
    ------
    ParameterError
        Bad options, a Jacobian of the wrong shape, or a trajectory that diverges.
    """
    x = np.asarray(x0, dtype=np.float64).ravel().copy()
    p = np.asarray(params, dtype=np.float64).ravel().copy()
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise ParameterError("lyapunov: x0 must be a non-empty finite vector")
    d = x.size
    k = d if n_exponents is None else int(n_exponents)
    if not 1 <= k <= d:
        raise ParameterError(f"lyapunov: n_exponents = {n_exponents} must be in 1..{d}")
    duration = check_time("duration", duration)
    transient = check_time("transient", transient, positive=False) or 0.0
    J0 = np.asarray(jac(t0, x, p))
    f0 = np.asarray(rhs(t0, x, p))
    if J0.shape != (d, d) or f0.shape != (d,):
        raise ParameterError(f"lyapunov: rhs must return shape ({d},) and jac ({d}, {d}), "
                             f"got {f0.shape} and {J0.shape}")
    qr_dt = check_time("dt", dt) or default_qr_interval(J0)
    options: dict[str, Any] = dict(k=k, qr_dt=qr_dt, duration=duration, transient=transient, t0=t0,
                   rtol=rtol, atol=atol, budget=budget)
    result, backend = None, "python"
    if jit:
        try:
            result = run_spectrum(_compiled_kernel(rhs, jac), x, p, **options)
            backend = "numba"
        except (numba.core.errors.NumbaError, TypeError, ValueError):
            result = None
    if result is None:
        result = run_spectrum(bind(rhs, jac, jit=False), x, p, **options)
    return spectrum_from(result, transient=transient, qr_dt=qr_dt, backend=backend,
                         notes=[f"adaptive Dormand-Prince 5(4) on state and tangent vectors "
                                f"(rtol {rtol:g}), QR every {qr_dt:.4g} s"])
