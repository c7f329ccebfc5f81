"""Lyapunov spectra of models with smooth friction laws (``tanh-exp``, ``linear``).

The state is ``z = [q, q']`` (2n); the right-hand side and the Jacobian are the engine's
numba functions (:func:`groanlab.engine.arrays.rhs`, :func:`~groanlab.engine.arrays.jacobian`),
run through the same adaptive tangent kernel and measurement loop as user ODEs
(:func:`groanlab.dynamics.lyapunov.run_spectrum`). The transient is settled by the
engine (:mod:`groanlab.dynamics.settle`) before the tangent vectors start.

For a model with a rigid-body mode (``wei-4dof``) one exponent is exactly 0 whatever
the motion (shifting all driveline angles changes nothing), beside the 0 of the flow
direction of a periodic orbit.

Switch laws (Coulomb, Stribeck with exact stick) are handled by
:mod:`groanlab.dynamics.switch_lyapunov`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from groanlab._util import kernel_cache
from groanlab.dynamics.growth import N_BATCHES_REGULAR
from groanlab.dynamics.lyapunov import (
    ATOL,
    QR_SPACING,
    RTOL,
    WALL_BUDGET,
    LyapunovSpectrum,
    check_time,
    run_spectrum,
    spectrum_from,
)
from groanlab.dynamics.runs import default_section
from groanlab.dynamics.settle import settle, settled_point
from groanlab.dynamics.tangent import bind
from groanlab.engine.arrays import jacobian, model_arrays, rhs
from groanlab.engine.simulate import initial_state
from groanlab.errors import ParameterError
from groanlab.models.friction import LAWS
from groanlab.models.lumped import Model

kernel_cache.install()  # before the cache=True kernels below

#: Largest log shrink of a tangent vector between two QR decompositions.
MAX_LOG_SHRINK = 500.0
#: Window of the settle test before a spectrum (s).
SETTLE_WINDOW = 1.0


@numba.njit(cache=True)
def model_rhs(t, z, A):
    """``dz/dt`` of the sliding vector field, as a new array (Benettin's rhs form)."""
    out = np.empty(z.size)
    rhs(z, A, out)
    return out


@numba.njit(cache=True)
def model_jacobian(t, z, A):
    """Jacobian of :func:`model_rhs` at ``z`` (2n x 2n)."""
    out = np.empty((z.size, z.size))
    jacobian(z, A, out)
    return out


#: The tangent kernel on the models' vector field, compiled once and cached on disk.
model_tangent = bind(model_rhs, model_jacobian, jit=True, cache=True, name="model_tangent")


def qr_interval(model: Model, arrays=None) -> float:
    """Default QR interval (s) of a smooth-law model.

    ``QR_SPACING`` over the largest |eigenvalue| of the Jacobian at steady sliding, and
    short enough that the stiffest contraction (the Jacobian at ``v_rel = 0``, where a
    smooth law is steepest) shrinks a tangent vector by at most ``exp(-MAX_LOG_SHRINK)``
    between two QR decompositions (no underflow in stick).
    """
    A = arrays if arrays is not None else model_arrays(model)
    n = model.n_dof
    W = np.array([c.w for c in model.contacts])
    radii = []
    for target in ("sliding", "stuck"):
        z = np.zeros(2 * n)
        if target == "stuck":  # q' with w . q' = -v_drive for every contact (least squares)
            z[n:] = np.linalg.lstsq(W, -A.vd, rcond=None)[0]
        J = model_jacobian(0.0, z, A)
        radii.append(float(np.max(np.abs(np.linalg.eigvals(J)))))
    candidates = [QR_SPACING / radii[0] if radii[0] > 0 else 1e-3,
                  MAX_LOG_SHRINK / radii[1] if radii[1] > 0 else np.inf]
    return float(min(candidates))


def tangent_scale(arrays) -> np.ndarray:
    """Metric of the tangent vectors of ``z = [q, q']``: ``omega_i`` on ``q_i``, 1 on ``q_i'``.

    ``omega_i = sqrt(|(M^-1 K)_ii|)`` (rad/s), the frequency of coordinate ``i`` alone;
    a coordinate without stiffness (a free rigid body) takes the largest of them (1 if
    none). In this metric an undamped mode's linearisation is close to a rotation.
    """
    omega = np.sqrt(np.abs(np.diag(arrays.MiK)))
    fallback = float(omega.max()) if omega.size and omega.max() > 0 else 1.0
    omega = np.where(omega > 0, omega, fallback)
    return np.concatenate([omega, np.ones(omega.size)])


@dataclass(frozen=True)
class SettledState:
    """Where a spectrum starts after a settled transient.

    Attributes
    ----------
    state : array (2n,)
    transient : float
        Time integrated (s).
    regular : bool
        The kept window is periodic or an equilibrium (the error model of
        :func:`groanlab.dynamics.lyapunov.fit_record`).
    notes : list of str
    """

    state: np.ndarray
    transient: float
    regular: bool
    notes: list[str]


def settled_state(model: Model, x0=None, *, rtol: float = RTOL) -> SettledState:
    """The state after a settled transient (:func:`groanlab.dynamics.settle.settle`)."""
    run = settle(model, duration=SETTLE_WINDOW, section=default_section(), x0=x0,
                 rtol=rtol, atol=ATOL)
    transient = run.transient + SETTLE_WINDOW
    status = settled_point(run)["status"]
    regular = run.settled and status in ("periodic", "equilibrium")
    notes = [f"transient settled after {transient:.4g} s ({status})" if run.settled
             else f"transient not settled after {transient:.4g} s"]
    if regular:
        notes.append(f"{status}: standard errors from {N_BATCHES_REGULAR} batches (a bounded "
                     "oscillation about the growth line, not a random walk)")
    return SettledState(run.window.final_state, transient, regular, notes)


@dataclass(frozen=True)
class SpectrumStart:
    """Where a model's spectrum starts measuring.

    Attributes
    ----------
    state : ndarray
        Initial state (default at rest), or the settled one.
    k : int
        Number of exponents (default 2n).
    duration : float or None
        Measured time (s), checked; None: until converged.
    transient : float
        Transient (s): the settled one, or as given (still to be run).
    settled : bool
        ``state`` is past a settled transient (nothing left to run before measuring).
    regular : bool
        The settled trajectory is periodic or an equilibrium.
    notes : list of str
    """

    state: np.ndarray
    k: int
    duration: float | None
    transient: float
    settled: bool
    regular: bool
    notes: list[str]


def spectrum_start(model: Model, x0, n_exponents: int | None, duration: float | None,
                   transient: float | None, rtol: float) -> SpectrumStart:
    """The initial state and checked times of a spectrum; with ``transient`` None the
    transient is settled here (:func:`settled_state`)."""
    z0 = initial_state(model, x0)
    k = z0.size if n_exponents is None else int(n_exponents)
    if not 1 <= k <= z0.size:
        raise ParameterError(f"n_exponents = {n_exponents} must be in 1..{z0.size}")
    duration = check_time("duration", duration)
    transient = check_time("transient", transient, positive=False)
    if transient is not None:
        return SpectrumStart(z0, k, duration, transient, False, False, [])
    settled = settled_state(model, z0, rtol=rtol)
    return SpectrumStart(settled.state, k, duration, settled.transient, True,
                         settled.regular, list(settled.notes))


def model_lyapunov(model: Model, *, duration: float | None = None,
                   transient: float | None = None, dt: float | None = None, x0=None,
                   n_exponents: int | None = None, rtol: float = RTOL,
                   budget: float = WALL_BUDGET) -> LyapunovSpectrum:
    """Lyapunov spectrum (1/s, largest first) of a smooth-law model's trajectory.

    Parameters
    ----------
    model : Model
        Every contact with a smooth law (``tanh-exp`` or ``linear``).
    duration : float, optional
        Measured time (s); default: until converged or ``budget`` s of compute
        (:func:`groanlab.dynamics.lyapunov.run_spectrum`).
    transient : float, optional
        Discarded time (s); default: settled (successive windows of rel_vel maxima
        agree, :mod:`groanlab.dynamics.settle`), integrated by the engine.
    dt : float, optional
        QR interval (s); default :func:`qr_interval`.
    x0 : array (2n,), optional
        Initial state (default: at rest, as :func:`groanlab.simulate`).
    n_exponents : int, optional
        Number of exponents (default 2n; 1 = the maximal exponent alone).
    rtol : float
        Relative tolerance of the state and tangent vectors.

    Returns
    -------
    LyapunovSpectrum
        With ``jacobian_trace_mean`` = time average of
        ``-tr(M^-1 C) + sum_j N_j mu_j'(v_rel_j) w_j . M^-1 B_j``.
    """
    for j, contact in enumerate(model.contacts):
        if LAWS[contact.law].kind != "smooth":
            raise ParameterError(f"model {model.name!r} contact {j}: friction law "
                                 f"{contact.law!r} has exact stick; use "
                                 "groanlab.dynamics.switch_lyapunov.switch_lyapunov")
    A = model_arrays(model)
    qr_dt = check_time("dt", dt) or qr_interval(model, A)
    start = spectrum_start(model, x0, n_exponents, duration, transient, rtol)
    result = run_spectrum(model_tangent, start.state, A, k=start.k, qr_dt=qr_dt,
                          duration=start.duration,
                          transient=0.0 if start.settled else start.transient,
                          rtol=rtol, atol=ATOL, budget=budget, scale=tangent_scale(A),
                          regular=start.regular)
    notes = [*start.notes, f"adaptive Dormand-Prince 5(4) on state and tangent vectors (rtol "
                     f"{rtol:g}), QR every {qr_dt:.4g} s in the metric omega_i q_i, q_i'",
             "smooth friction law: no stick constraint"]
    return spectrum_from(result, transient=start.transient, qr_dt=qr_dt, backend="numba",
                         notes=notes)
