"""Lyapunov spectra of models with smooth friction laws (``tanh-exp``, ``linear``).

The state is ``z = [q, q']`` (2n); the right-hand side and the Jacobian are the engine's
numba functions (:func:`groanlab.engine.arrays.rhs`, :func:`~groanlab.engine.arrays.jacobian`),
run through the same Benettin kernel as user ODEs. The RK4 step is chosen from the
stiffest linearisation the trajectory meets: the Jacobian's spectral radius at steady
sliding and with the contacts at ``v_rel = 0`` (where a smooth law is steepest), times
``1 / STEP_FRACTION``.

For a model with a rigid-body mode (``wei-4dof``) one exponent is exactly 0 whatever
the motion (shifting all driveline angles changes nothing), beside the 0 of the flow
direction of a periodic orbit.

Switch laws (Coulomb, Stribeck with exact stick) are handled by
:mod:`groanlab.dynamics.switch_lyapunov`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from groanlab.dynamics.benettin import bind
from groanlab.dynamics.lyapunov import LyapunovSpectrum
from groanlab.engine.arrays import jacobian, model_arrays, rhs
from groanlab.engine.simulate import initial_state
from groanlab.errors import ParameterError
from groanlab.models.friction import LAWS
from groanlab.models.lumped import Model

#: RK4 step = STEP_FRACTION / (largest |eigenvalue| of the Jacobian met); RK4 is stable
#: for real eigenvalues down to -2.78 / dt.
STEP_FRACTION = 1.0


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


#: Benettin's kernel on the models' vector field, compiled once and cached on disk.
model_benettin = bind(model_rhs, model_jacobian, jit=True, cache=True, name="model_benettin")


def stable_step(model: Model, arrays=None) -> float:
    """RK4 step (s) resolving the stiffest linearisation of a smooth-law model."""
    A = arrays if arrays is not None else model_arrays(model)
    n = model.n_dof
    radius = 0.0
    W = np.array([c.w for c in model.contacts])
    for target in ("sliding", "stuck"):
        z = np.zeros(2 * n)
        if target == "stuck":  # q' with w . q' = -v_drive for every contact (least squares)
            z[n:] = np.linalg.lstsq(W, -A.vd, rcond=None)[0]
        J = model_jacobian(0.0, z, A)
        radius = max(radius, float(np.max(np.abs(np.linalg.eigvals(J)))))
    return STEP_FRACTION / radius if radius > 0 else 1e-3


def model_lyapunov(model: Model, *, duration: float, transient: float = 0.0,
                   dt: float | None = None, x0=None, n_exponents: int | None = None,
                   renorm_every: int = 20, n_history: int = 200) -> LyapunovSpectrum:
    """Lyapunov spectrum (1/s, largest first) of a smooth-law model's trajectory.

    Parameters
    ----------
    model : Model
        Every contact with a smooth law (``tanh-exp`` or ``linear``).
    duration, transient : float
        Measured and discarded time (s).
    dt : float, optional
        RK4 step (s); default :func:`stable_step`.
    x0 : array (2n,), optional
        Initial state (default: at rest, as :func:`groanlab.simulate`).
    n_exponents : int, optional
        Number of exponents (default 2n; 1 = the maximal exponent alone).
    renorm_every : int
        Steps between QR re-orthonormalisations.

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
    z0 = initial_state(model, x0)
    step = float(dt) if dt is not None else stable_step(model, A)
    if not (math.isfinite(step) and step > 0):
        raise ParameterError(f"dt = {dt} must be > 0 s")
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration = {duration} must be > 0 s")
    if not (math.isfinite(transient) and transient >= 0):
        raise ParameterError(f"transient = {transient} must be >= 0 s")
    d = z0.size
    k = d if n_exponents is None else int(n_exponents)
    if not 1 <= k <= d:
        raise ParameterError(f"n_exponents = {n_exponents} must be in 1..{d}")
    n_steps = max(round(duration / step), 1)
    n_transient = round(transient / step)
    sums, trace_integral, z_end, done, history = model_benettin(
        z0, A, 0.0, step, n_transient, n_steps, int(renorm_every), k, int(n_history))
    if done <= 0:
        raise ParameterError(f"model {model.name!r}: the trajectory diverged (dt = {step:.3g} s "
                             "too large?)")
    measured = done * step
    notes = [f"RK4 step {step:.4g} s", "smooth friction law: no stick constraint"]
    return LyapunovSpectrum(np.sort(sums / measured)[::-1], trace_integral / measured,
                            measured, n_transient * step, step, int(renorm_every),
                            np.asarray(history), np.asarray(z_end), "numba", notes)
