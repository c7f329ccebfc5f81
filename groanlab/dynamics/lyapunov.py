"""Lyapunov spectra of ODEs ``x' = rhs(t, x, p)`` with Jacobian ``jac(t, x, p)``.

:func:`lyapunov_spectrum` runs Benettin's method (:mod:`groanlab.dynamics.benettin`:
RK4 on the state and the variational equations, QR re-orthonormalisation) on any user
ODE, numba-compiling ``rhs`` and ``jac`` when they are numba-compatible (plain numpy on
arrays) and falling back to Python otherwise. ``n_exponents=1`` gives the maximal
exponent alone, at a fraction of the cost.

Beside the exponents it reports ``jacobian_trace_mean``, the time average of ``tr J``
along the same trajectory: the sum of a full spectrum must equal it (Liouville), a check
on every run. Exponents are in 1/(unit of t), i.e. 1/s, sorted, largest first.

Example (Lorenz)::

    def rhs(t, x, p):
        return np.array([p[0] * (x[1] - x[0]), x[0] * (p[1] - x[2]) - x[1],
                         x[0] * x[1] - p[2] * x[2]])
    spectrum = lyapunov_spectrum(rhs, jac, [1.0, 1.0, 1.0], params=[10, 28, 8 / 3],
                                 duration=1000, transient=20, dt=0.01)
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numba
import numpy as np

from groanlab.dynamics.benettin import bind
from groanlab.errors import ParameterError, RecoveryWarning


@dataclass(frozen=True)
class LyapunovSpectrum:
    """Lyapunov exponents of one trajectory.

    Attributes
    ----------
    exponents : array
        1/s, sorted, largest first.
    jacobian_trace_mean : float
        Time average of ``tr J`` over the measured interval (1/s); equals the sum of a
        full spectrum.
    duration, transient, dt : float
        Measured interval, discarded transient and step (s).
    renorm_every : int
        Steps between re-orthonormalisations.
    history : array (m, k + 1)
        ``(t, running estimates)`` rows: the convergence of each exponent.
    final_state : array
        State at the end (continue a sweep from it).
    backend : str
        ``"numba"`` or ``"python"``.
    notes : list of str
        What the method did that a reader must know (e.g. stick phases).
    """

    exponents: np.ndarray
    jacobian_trace_mean: float
    duration: float
    transient: float
    dt: float
    renorm_every: int
    history: np.ndarray
    final_state: np.ndarray
    backend: str
    notes: list[str] = field(default_factory=list)

    @property
    def sum(self) -> float:
        """Sum of the exponents (1/s)."""
        return float(np.sum(self.exponents))

    @property
    def maximal(self) -> float:
        """The largest exponent (1/s)."""
        return float(self.exponents[0])

    def to_dict(self) -> dict:
        """The JSON of ``groanlab lyapunov``."""
        return {"exponents": list(self.exponents),
                "collapsed_dimensions": int(np.sum(np.isneginf(self.exponents))),
                "jacobian_trace_mean": self.jacobian_trace_mean, "sum": self.sum,
                "full_spectrum": len(self.exponents) == len(self.final_state),
                "duration": self.duration, "transient": self.transient, "dt": self.dt,
                "renorm_every": self.renorm_every, "backend": self.backend,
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


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0:
        raise ParameterError(f"{name} = {value} must be a positive number of seconds")
    return value


def lyapunov_spectrum(rhs: Callable, jac: Callable, x0: Sequence[float], *,
                      params: Sequence[float] = (), duration: float, dt: float,
                      transient: float = 0.0, n_exponents: int | None = None,
                      renorm_every: int = 10, t0: float = 0.0, jit: bool = True,
                      n_history: int = 200) -> LyapunovSpectrum:
    """Lyapunov spectrum of ``x' = rhs(t, x, p)`` by Benettin / QR.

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
    duration : float
        Measured interval (s) after the transient.
    dt : float
        RK4 step (s); choose it well below the fastest time scale.
    transient : float
        Interval integrated first and discarded (s).
    n_exponents : int, optional
        How many exponents (default: all d); 1 gives the maximal exponent alone.
    renorm_every : int
        RK4 steps between QR re-orthonormalisations.
    t0 : float
        Start time (s).
    jit : bool
        Try to numba-compile ``rhs`` and ``jac`` (fall back to Python if they do not
        compile).
    n_history : int
        Running estimates kept for the convergence history.

    Returns
    -------
    LyapunovSpectrum

    Raises
    ------
    ParameterError
        Bad options, a Jacobian of the wrong shape, or a trajectory that diverges
        during the transient.
    """
    x = np.asarray(x0, dtype=np.float64).ravel().copy()
    p = np.asarray(params, dtype=np.float64).ravel().copy()
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise ParameterError("lyapunov: x0 must be a non-empty finite vector")
    d = x.size
    k = d if n_exponents is None else int(n_exponents)
    if not 1 <= k <= d:
        raise ParameterError(f"lyapunov: n_exponents = {n_exponents} must be in 1..{d}")
    if int(renorm_every) < 1:
        raise ParameterError(f"lyapunov: renorm_every = {renorm_every} must be >= 1")
    dt = _check_positive("dt", dt)
    duration = _check_positive("duration", duration)
    transient = float(transient)
    if not math.isfinite(transient) or transient < 0:
        raise ParameterError(f"transient = {transient} must be >= 0 s")
    J0 = np.asarray(jac(t0, x, p))
    f0 = np.asarray(rhs(t0, x, p))
    if J0.shape != (d, d) or f0.shape != (d,):
        raise ParameterError(f"lyapunov: rhs must return shape ({d},) and jac ({d}, {d}), "
                             f"got {f0.shape} and {J0.shape}")
    n_steps = max(round(duration / dt), 1)
    n_transient = round(transient / dt)
    args = (x, p, float(t0), dt, n_transient, n_steps, int(renorm_every), k, int(n_history))
    backend = "python"
    if jit:
        try:
            result = _compiled_kernel(rhs, jac)(*args)
            backend = "numba"
        except (numba.core.errors.NumbaError, TypeError, ValueError):
            result = None
    if backend == "python":
        result = bind(rhs, jac, jit=False)(*args)
    sums, trace_integral, x_end, done, history = result
    if done < 0:
        raise ParameterError(f"lyapunov: the trajectory diverged during the transient "
                             f"(state {x_end})")
    notes = []
    if done < n_steps:
        warnings.warn(f"lyapunov: the trajectory became non-finite after {done * dt:.6g} s; "
                      "exponents are estimated over the finite part", RecoveryWarning,
                      stacklevel=2)
        notes.append(f"stopped after {done * dt:.6g} s: state became non-finite")
    if done == 0:
        raise ParameterError("lyapunov: no finite step after the transient")
    measured = done * dt
    exponents = np.sort(sums / measured)[::-1]
    return LyapunovSpectrum(exponents=exponents, jacobian_trace_mean=trace_integral / measured,
                            duration=measured, transient=n_transient * dt, dt=dt,
                            renorm_every=int(renorm_every), history=np.asarray(history),
                            final_state=np.asarray(x_end), backend=backend, notes=notes)
