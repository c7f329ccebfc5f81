"""Lyapunov spectra of switch-law models (Coulomb, Stribeck with exact stick).

The state and the tangent vectors are integrated by the engine's switch model
(:func:`groanlab.engine.variational.switch_tangent`: its adaptive Dormand-Prince 5(4)
steps, mode changes located on the dense output, saltation matrices at every stick ->
slip and slip -> stick event, the stuck dynamics' own Jacobian), and measured by the
loop and estimator every spectrum shares (:func:`groanlab.dynamics.lyapunov.run_spectrum`:
QR rows on a time grid, bump-weighted fitted growth rates with batch-means standard
errors, run until converged or the wall budget). The transient is settled as for smooth
laws (:func:`groanlab.dynamics.model_lyapunov.settled_state`).

What entering stick does to the spectrum: the saltation matrix at a stick onset has
rank 2n - 1 (``n^T S = 0``: a perturbation across the constraint ``w . q' = -v_drive``
is annihilated; the stuck system has one DOF fewer). The lost direction has exponent
``-inf``: reported as ``-inf`` (JSON ``null``) and counted in ``collapsed_dimensions``,
never as NaN; the others are those of the surviving directions. A stick-slip limit cycle
of the Coulomb 1-DOF oscillator has the spectrum ``(0, -inf)``: the flow direction and
the collapsed one. ``jacobian_trace_mean`` is the fitted growth of ``int tr J dt +
sum log |det S|`` (Liouville's identity across switches: the sum of a full spectrum); a
stick onset makes both ``-inf``. Without stick (steady sliding, slip with reversals) they
are finite and equal.
"""

from __future__ import annotations

import numpy as np

from groanlab.dynamics.lyapunov import (
    ATOL,
    MAX_STEPS_PER_ROW,
    RTOL,
    WALL_BUDGET,
    LyapunovSpectrum,
    check_time,
    run_spectrum,
    spectrum_from,
)
from groanlab.dynamics.model_lyapunov import (
    qr_interval,
    spectrum_start,
    tangent_scale,
)
from groanlab.engine.arrays import ModelArrays, model_arrays
from groanlab.engine.kernel import sizes_of
from groanlab.engine.loop import Out, Plane
from groanlab.engine.variational import (
    N_STATS,
    S_EVENTS,
    S_ONSETS,
    UNSET,
    Carry,
    Grid,
    switch_tangent,
)
from groanlab.engine.work import N_FEATURES
from groanlab.errors import ParameterError
from groanlab.models.friction import LAWS
from groanlab.models.lumped import Model

#: The probe of the motion after the transient: its length (s, at least PROBE_ROWS QR
#: intervals) and the stick onsets of contact 0 that make the rows those onsets.
PROBE_SECONDS, PROBE_ROWS, PROBE_ONSETS = 2.0, 10, 2


class SwitchKernel:
    """:func:`~groanlab.engine.variational.switch_tangent` with the call of
    :func:`groanlab.dynamics.tangent.tangent_kernel` (what ``run_spectrum`` calls).

    The contact modes travel from one call to the next in ``carry``
    (:class:`~groanlab.engine.variational.Carry`), whose ``stats`` count mode changes,
    stick onsets, collapses and steps (``S_*``) over every call.
    """

    def __init__(self, arrays: ModelArrays, *, onset_rows: bool = False) -> None:
        n, nc = arrays.Mi.shape[0], arrays.W.shape[0]
        d = 2 * n
        self.arrays = arrays
        self.carry = Carry(np.full(nc, UNSET, dtype=np.int64), np.zeros(nc, dtype=np.bool_),
                           np.zeros(N_STATS, dtype=np.int64))
        self.out = Out(np.empty((0, d)), np.empty((0, n)), np.empty((0, nc)),
                       np.empty((0, nc), dtype=np.int8), np.empty((0, 3)),
                       np.empty((0, d + 1)), np.zeros(N_FEATURES))
        self.plane = Plane(np.zeros(d), 0.0, 0)
        self.sizes = sizes_of(d, nc)
        self.onset_rows = onset_rows

    @property
    def stats(self) -> np.ndarray:
        """Counts over every call (``S_*``)."""
        return self.carry.stats

    def copy(self) -> SwitchKernel:
        """A kernel in the same modes, counting afresh."""
        twin = SwitchKernel(self.arrays, onset_rows=self.onset_rows)
        twin.carry.mode[:], twin.carry.fresh[:] = self.carry.mode, self.carry.fresh
        return twin

    def _run(self, x, Q, scale, grid: Grid):
        return switch_tangent(self.arrays, np.array(x, dtype=np.float64), Q, self.carry,
                              np.asarray(scale, dtype=np.float64), grid, self.out,
                              self.plane, self.sizes)

    def advance(self, z: np.ndarray, seconds: float, scale: np.ndarray, *, rtol: float,
                spacing: float) -> np.ndarray:
        """The state ``seconds`` after ``z`` (one tangent vector, grid rows ``spacing``
        s apart): a transient, or a probe of the motion."""
        n = max(round(seconds / spacing), 1)
        grid = Grid(0.0, spacing / 10, float(rtol), ATOL, seconds / n, n,
                    MAX_STEPS_PER_ROW * n, False)
        x, _, _, _, _, steps = self._run(z, np.eye(z.size)[:, :1].copy(), scale, grid)
        if steps < 0:
            raise ParameterError("lyapunov: the trajectory diverged (or took too many "
                                 f"steps) within {seconds:g} s")
        return x

    def __call__(self, x, Q, p, scale, t, h, rtol, atol, qr_dt, n_rows, max_steps):
        """Advance over ``n_rows`` QR intervals (``p`` unused: the model is bound)."""
        grid = Grid(float(t), float(h), float(rtol), float(atol), float(qr_dt), int(n_rows),
                    int(max_steps), bool(self.onset_rows))
        return self._run(x, Q, scale, grid)


def switch_lyapunov(model: Model, *, duration: float | None = None,
                    transient: float | None = None, dt: float | None = None, x0=None,
                    n_exponents: int | None = None, rtol: float = RTOL,
                    budget: float = WALL_BUDGET) -> LyapunovSpectrum:
    """Lyapunov spectrum (1/s, largest first) of a model with switch-law contacts.

    Parameters
    ----------
    model : Model
        At least one contact with a ``coulomb`` or ``stribeck`` law (smooth laws may
        sit beside them).
    duration : float, optional
        Measured time (s); default: until every standard error is <= 0.05
        max(|lambda_1|, 0.1 1/s) or ``budget`` s of compute.
    transient : float, optional
        Discarded time (s); default: settled (successive windows of rel_vel maxima agree).
    dt : float, optional
        QR interval (s); default :func:`groanlab.dynamics.model_lyapunov.qr_interval`
        (QR also after every mode change).
    x0 : array (2n,), optional
        Initial state (default at rest).
    n_exponents : int, optional
        Number of exponents (default 2n; 1 = the maximal exponent alone).
    rtol : float
        Relative tolerance of the state and the tangent vectors.
    budget : float
        Wall-time budget (s) of a run until converged.

    Returns
    -------
    LyapunovSpectrum
        Collapsed directions (stick onsets) have exponent ``-inf``; ``notes`` says how
        many, and how many stick onsets and mode changes were met.
    """
    if not any(LAWS[c.law].kind == "switch" for c in model.contacts):
        raise ParameterError(f"model {model.name!r}: every friction law is smooth; use "
                             "model_lyapunov")
    A = model_arrays(model)
    qr_dt = check_time("dt", dt) or qr_interval(model, A)
    start = spectrum_start(model, x0, n_exponents, duration, transient, rtol)
    kernel, scale = SwitchKernel(A), tangent_scale(A)
    z0, notes = start.state, start.notes
    if not start.settled and start.transient:
        z0 = kernel.advance(z0, start.transient, scale, rtol=rtol, spacing=qr_dt)
    probe = kernel.copy()
    probe.advance(z0, max(PROBE_SECONDS, PROBE_ROWS * qr_dt), scale, rtol=rtol,
                  spacing=qr_dt)
    kernel.onset_rows = bool(probe.stats[S_ONSETS] >= PROBE_ONSETS)
    if kernel.onset_rows:
        notes.append("QR rows at each stick onset of contact 0 (a periodic cycle's rows "
                     "at one phase)")
    result = run_spectrum(kernel, z0, A, k=start.k, qr_dt=qr_dt, duration=start.duration,
                          transient=0.0, rtol=rtol, atol=ATOL, budget=budget, scale=scale,
                          regular=start.regular)
    rates = result[0]
    collapsed = int(np.sum(np.isneginf(rates)))
    stats = kernel.stats
    notes = [*notes,
             f"engine switch model: adaptive Dormand-Prince 5(4) on state and tangent "
             f"vectors (rtol {rtol:g}), saltation matrices at {int(stats[S_EVENTS])} mode "
             f"changes, QR every {qr_dt:.4g} s and after each",
             f"{int(stats[S_ONSETS])} stick onsets; {collapsed} collapsed direction(s) "
             "(exponent -inf: the stuck system has one DOF fewer)"]
    return spectrum_from(result, transient=start.transient, qr_dt=qr_dt, backend="numba",
                         notes=notes)
