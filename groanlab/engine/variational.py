"""Tangent (variational) integration of switch-law models on the engine's steps (numba).

:func:`switch_tangent` advances a state ``y = [q, q']`` of the switch model (exact
Coulomb or Stribeck stick, :mod:`groanlab.engine.loop`) together with ``k`` tangent
vectors ``Q`` (d x k, d = 2n). It takes the loop's own parts: the Dormand-Prince 5(4)
step of the switch model (:func:`~groanlab.engine.dopri.switch_step`), the location of
mode changes on its dense output (``loop._switch_events``), the mode change itself
(``loop._apply_event``: the step redone up to the event, the state projected onto the
stick constraint, the modes settled) and the step-size update (``loop._accept``). What it
adds:

- the tangent equations ``Q' = J(y) Q`` integrated with the same stages (the stage
  states rebuilt from the step's slopes), ``J`` the Jacobian of the current modes
  (:func:`mode_jacobian`): sliding contacts add ``N_j mu_j'(v_rel) M^-1 B_j w_j^T``;
  a stuck set S projects the accelerations, ``J_qq'' = P J_free`` with ``P = I + M^-1 B_S
  gain_S`` (``gain_S = -(W_S M^-1 B_S)^-1 W_S``), so that ``w_j . dq''= 0`` and the
  tangent vectors keep ``w_j . dq' = 0`` exactly (an explicit Runge-Kutta method
  conserves linear invariants); the step is controlled on the state and the tangent
  vectors together;
- at each mode change the saltation matrix (Müller 1995; Leine & Nijmeijer 2004)

      S = I + (f+ - f-) n^T / (n^T f-),

  ``n`` the gradient of the event function (slip -> stick: ``s w_j`` on ``q'``;
  stick -> slip: ``-sign(lambda_j) grad lambda_j``), ``f-``/``f+`` the vector fields
  before and after. At a stick onset ``n^T f+ = 0``: ``n^T S = 0``, the direction across
  the constraint collapses (``det S = 0``) and the kernel marks it: the QR made right
  after the event finds its diagonal below ``COLLAPSE_RATIO`` of the largest and sets its
  accumulated stretch to ``-inf``;
- QR re-orthonormalisation on the grid ``qr_dt`` (a row ``(t, S_1..S_k, s)`` each), after
  every mode change, and wherever the volume has contracted by ``exp(-MAX_SHRINK)``.
  ``s`` integrates ``tr J`` plus ``log |det S|`` at each mode change (Liouville's identity
  across switches; ``-inf`` from a stick onset on).

The tangent vectors live in scaled coordinates ``diag(scale) dy`` (exponents do not depend
on the metric). The arguments and results mirror
:func:`groanlab.dynamics.tangent.tangent_kernel`, so that one measurement loop
(:func:`groanlab.dynamics.lyapunov.run_spectrum`) serves both; the modes travel between
calls in ``mode``/``fresh`` (``mode[0] = UNSET``: from the state, as a run starts).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from groanlab._util import kernel_cache
from groanlab.engine.contacts import (
    forces,
    initial_modes,
    rel_vel,
    stick_gain,
)
from groanlab.engine.dopri import _A as TABLEAU
from groanlab.engine.dopri import _E as ERRORS
from groanlab.engine.dopri import stage_input, switch_step
from groanlab.engine.loop import Plan, _accept, _apply_event, _slope, _switch_events
from groanlab.engine.work import F_ONSETS, work_arrays
from groanlab.models.friction import dmu_scalar, slip_magnitude_slope

kernel_cache.install()  # before the cache=True kernels below

#: ``mode[0]`` of a run that takes its modes from the state.
UNSET = -9
#: A QR diagonal below this fraction of the largest one after a mode change: collapsed.
COLLAPSE_RATIO = 1e-9
#: Largest volume contraction (log) between two QR decompositions.
MAX_SHRINK = 5.0
#: A step below this fraction of |t| fails the run (step size underflow).
STEP_UNDERFLOW = 1e-14
#: Indices of ``stats``: mode changes, stick onsets, collapses, accepted steps.
S_EVENTS, S_ONSETS, S_COLLAPSES, S_STEPS = range(4)
N_STATS = 4


@numba.njit(cache=True, error_model="numpy")
def free_jacobian(A, y, mode, Jl):
    """``Jl`` (n, 2n) = d a_free / d[q, q'] in ``mode`` (a_free: the accelerations without
    the stuck contacts' constraint forces)."""
    n = Jl.shape[0]
    for i in range(n):
        for c in range(n):
            Jl[i, c] = -A.MiK[i, c]
            Jl[i, n + c] = -A.MiC[i, c]
    coef = A.coef
    for j in range(mode.size):
        if mode[j] == 2:
            continue
        vr = rel_vel(A, y, j)
        if mode[j] == 0:
            slope = A.N[j] * dmu_scalar(A.law[j], coef[j, 0], coef[j, 1], coef[j, 2],
                                        coef[j, 3], vr)
        else:  # R = s N |mu|(s v): dR/dv = N |mu|'(s v)
            s = float(mode[j])
            slope = A.N[j] * slip_magnitude_slope(A.law[j], coef[j, 0], coef[j, 1],
                                                  coef[j, 2], coef[j, 3], s * vr)
        if slope != 0.0:
            for i in range(n):
                bs = A.MiB[i, j] * slope
                for c in range(n):
                    Jl[i, n + c] += bs * A.W[j, c]


@numba.njit(cache=True, error_model="numpy")
def mode_jacobian(A, y, mode, gain, Jl, J):
    """``J`` (2n, 2n): the Jacobian of the switch model's vector field in ``mode`` at ``y``
    (stuck contacts: the constrained dynamics, ``P J_free``); returns ``tr J``."""
    n = Jl.shape[0]
    free_jacobian(A, y, mode, Jl)
    for i in range(2 * n):
        for c in range(2 * n):
            J[i, c] = 0.0
    for i in range(n):
        J[i, n + i] = 1.0
        for c in range(2 * n):
            J[n + i, c] = Jl[i, c]
    for j in range(mode.size):
        if mode[j] != 2:
            continue
        for c in range(2 * n):  # (gain_j . Jl) added along M^-1 B_j
            g = 0.0
            for a in range(n):
                g += gain[j, a] * Jl[a, c]
            for i in range(n):
                J[n + i, c] += A.MiB[i, j] * g
    trace = 0.0
    for i in range(2 * n):
        trace += J[i, i]
    return trace


@numba.njit(cache=True, error_model="numpy")
def event_normal(A, y, j, mode, gain, Jl, normal):
    """``normal`` (2n) = gradient of contact ``j``'s event function in ``mode`` at ``y``.

    Sliding (``mode[j] = s``): ``g = s v_rel``, ``n = [0, s w_j]``. Stuck: ``g = mu_0 N -
    |lambda_j|``, ``lambda_j = gain_j . a_free``, ``n = -sign(lambda_j) gain_j . J_free``.
    """
    n = Jl.shape[0]
    for i in range(2 * n):
        normal[i] = 0.0
    if mode[j] != 2:
        s = float(mode[j])
        for c in range(n):
            normal[n + c] = s * A.W[j, c]
        return
    free_jacobian(A, y, mode, Jl)
    acc, R = np.empty(n), np.empty(mode.size)
    forces(A, y, mode, acc, R, gain)
    sign = -1.0 if R[j] > 0.0 else 1.0
    for c in range(2 * n):
        g = 0.0
        for a in range(n):
            g += gain[j, a] * Jl[a, c]
        normal[c] = sign * g


@numba.njit(cache=True, error_model="numpy")
def tangent_step(A, w, Q, G, h, scale, Jl, J, Ys, Qnew):
    """The tangent vectors over the step just taken by ``switch_step(A, w, h)``.

    Stage states are rebuilt from the step's slopes ``w.K`` (``Y_s = y + h sum_r a_sr
    K_r``); ``G[s] = D J(Y_s) D^-1 (Q + h sum_r a_sr G_r)``; ``Qnew = Q + h sum_r b_r G_r``.

    Returns
    -------
    err : float
        Sum of squared scaled errors of the tangent vectors (``rtol`` on both scales: the
        caller divides by it).
    trace : float
        ``int tr J dt`` over the step (the 5th-order weights).
    """
    d, k = Q.shape
    trace = 0.0
    for s in range(7):
        if s == 0:
            for i in range(d):
                Ys[i] = w.y[i]
        else:
            stage_input(w.y, w.K, TABLEAU, s, h, Ys)
        tr = mode_jacobian(A, Ys, w.mode, w.gain, Jl, J)
        if s < 6:
            trace += h * TABLEAU[6, s] * tr
        for i in range(d):  # the stage input of the tangent vectors, into Qnew
            for c in range(k):
                acc = Q[i, c]
                for r in range(s):
                    acc += h * TABLEAU[s, r] * G[r, i, c]
                Qnew[i, c] = acc
        for i in range(d):
            for c in range(k):
                G[s, i, c] = 0.0
            for m in range(d):
                a = J[i, m]
                if a != 0.0:
                    a *= scale[i] / scale[m]
                    for c in range(k):
                        G[s, i, c] += a * Qnew[m, c]
    err = 0.0
    for i in range(d):  # Qnew holds the 5th-order solution (stage 7's input)
        for c in range(k):
            e = 0.0
            for s in range(7):
                e += ERRORS[s] * G[s, i, c]
            sc = 1.0 + max(abs(Q[i, c]), abs(Qnew[i, c]))
            err += (h * e / sc) ** 2
    return err, trace


@numba.njit(cache=True, error_model="numpy")
def saltation(Q, f_minus, f_plus, normal, scale):
    """``Q = D S D^-1 Q`` with ``S = I + (f+ - f-) n^T / (n^T f-)``; returns ``log |det S|``
    (``-inf`` where ``n^T f+`` vanishes: a stick onset)."""
    d, k = Q.shape
    nf_minus = nf_plus = 0.0
    for i in range(d):
        nf_minus += normal[i] * f_minus[i]
        nf_plus += normal[i] * f_plus[i]
    if nf_minus == 0.0:  # a grazing event: the jump is undefined, the vectors left alone
        return 0.0
    for c in range(k):
        proj = 0.0
        for i in range(d):
            proj += normal[i] * Q[i, c] / scale[i]
        proj /= nf_minus
        for i in range(d):
            Q[i, c] += scale[i] * (f_plus[i] - f_minus[i]) * proj
    ratio = abs(nf_plus / nf_minus)
    return math.log(ratio) if ratio > 1e-12 else -np.inf


@numba.njit(cache=True, error_model="numpy")
def _orthonormalise(Q, S, stats, after_event):
    """``Q = Q R``; ``log |R_ii|`` added to ``S``. After a mode change a diagonal below
    ``COLLAPSE_RATIO`` of the largest marks a collapsed direction (``S_i = -inf``)."""
    Qr, R = np.linalg.qr(Q)
    k = Q.shape[1]
    top = 0.0
    for i in range(k):
        top = max(top, abs(R[i, i]))
    for i in range(k):
        r = abs(R[i, i])
        if after_event and r <= COLLAPSE_RATIO * top:
            if S[i] != -np.inf:
                stats[S_COLLAPSES] += 1
            S[i] = -np.inf
        elif r > 0.0:
            S[i] += math.log(r)
        else:
            S[i] = -np.inf
    Q[:, :] = Qr


@numba.njit(cache=True, error_model="numpy")
def _row(rows, row, t, S, trace_integral):
    """Write row ``(t, S, trace_integral)``; returns the next row's index."""
    k = S.size
    rows[row, 0] = t
    for i in range(k):
        rows[row, 1 + i] = S[i]
    rows[row, k + 1] = trace_integral
    return row + 1


@numba.njit(cache=True, error_model="numpy")
def switch_tangent(A, x, Q0, mode_io, fresh_io, stats, scale, t, h, rtol, atol, qr_dt,
                   n_rows, max_steps, onset_rows, out, plane, sizes):
    """Advance ``x`` and ``Q0`` over ``n_rows`` QR intervals of ``qr_dt`` (see module).

    Parameters
    ----------
    A : ModelArrays
    x, Q0 : arrays (d,), (d, k)
        State and tangent vectors (scaled coordinates ``diag(scale) dy``).
    mode_io, fresh_io : arrays (nc,) int64, bool
        Contact modes in and out (``mode_io[0] = UNSET``: from the state).
    stats : array (N_STATS,) int64
        Counts added to (``S_*``).
    scale : array (d,)
    t, h : float
        Start time and first step (s).
    rtol, atol : float
        Tolerances of the state (the tangent vectors are held to ``rtol``).
    qr_dt : float
        QR grid spacing (s).
    n_rows, max_steps : int
    onset_rows : bool
        Rows at contact 0's stick onsets instead of the grid (the grid's QR stays):
        on a periodic stick-slip orbit every row is then at the same phase, and the
        accumulated stretch of a row is on the growth line exactly.
    out, plane, sizes
        The loop's output bundle (empty arrays: transitions counted), a section plane
        (none) and sizes (:func:`groanlab.engine.kernel.arguments`).

    Returns
    -------
    x, Q : arrays
    t, h : float
    rows : array (n_rows, k + 2)
        ``(t, S_1..S_k, s)`` at each grid time (or stick onset), counted from the
        call's start.
    steps : int
        Accepted steps, ``-1`` on failure (non-finite state, step underflow, budget).
    """
    w = work_arrays(sizes)
    d, k = Q0.shape
    n = d // 2
    for i in range(d):
        w.y[i] = x[i]
    if mode_io.size > 0 and mode_io[0] == UNSET:
        initial_modes(A, w.y, w.mode, w.fresh, w.acc, w.R, w.gain)
    else:
        for j in range(mode_io.size):
            w.mode[j] = mode_io[j]
            w.fresh[j] = fresh_io[j]
        stick_gain(A, w.mode, w.gain)
    forces(A, w.y, w.mode, w.acc, w.R, w.gain)
    _slope(w.y, w.acc, w.f0)
    plan = Plan(False, False, False, 1.0, False)
    Q, Qnew = Q0.copy(), np.empty((d, k))
    G = np.zeros((7, d, k))
    Jl, J = np.empty((n, d)), np.empty((d, d))
    Ys, f_minus, normal = np.empty(d), np.empty(d), np.empty(d)
    rows = np.zeros((n_rows, k + 2))
    S = np.zeros(k)
    trace_integral = 0.0
    shrink = shrink_at_qr = 0.0  # int tr J dt alone (finite): when to orthonormalise
    row = steps = 0
    grid = t + qr_dt
    status = 0
    just_rejected = False
    onsets_before = onsets_seen = out.feat[F_ONSETS]
    while row < n_rows:
        if steps >= max_steps:
            status = -1
            break
        last = h >= grid - t
        hh = grid - t if last else h
        if not last and hh < STEP_UNDERFLOW * abs(t):
            status = -1
            break
        switch_step(A, w, hh)
        state_err = 0.0
        for i in range(d):
            sc = atol + rtol * max(abs(w.y[i]), abs(w.ynew[i]))
            state_err += (w.err[i] / sc) ** 2
        tangent_err, trace = tangent_step(A, w, Q, G, hh, scale, Jl, J, Ys, Qnew)
        e = math.sqrt((state_err + tangent_err / rtol**2) / (d + d * k))
        if not e <= 1.0:
            if hh < 1e-300 or not np.all(np.isfinite(w.y)):
                status = -1
                break
            h = hh * (0.2 if e != e else max(0.2, 0.9 * e**-0.2))
            just_rejected = True
            continue
        th_ev, j_ev, _ = _switch_events(A, w, plane, hh, False)
        if j_ev >= 0:  # up to the event in the old modes, then the mode change
            h_ev = th_ev * hh
            switch_step(A, w, h_ev)
            trace = tangent_step(A, w, Q, G, h_ev, scale, Jl, J, Ys, Qnew)[1]
            Q[:, :] = Qnew
            for i in range(d):
                f_minus[i] = w.f1[i]
            event_normal(A, w.ynew, j_ev, w.mode, w.gain, Jl, normal)
            _apply_event(A, w, out, h_ev, j_ev, t + h_ev, 0.0, np.nan)
            log_det = saltation(Q, f_minus, w.f0, normal, scale)
            t += h_ev
            trace_integral += trace + log_det
            shrink += trace
            stats[S_EVENTS] += 1
            _orthonormalise(Q, S, stats, True)
            shrink_at_qr = shrink
            steps += 1
            if onset_rows and out.feat[F_ONSETS] > onsets_seen:
                row = _row(rows, row, t, S, trace_integral)
            onsets_seen = out.feat[F_ONSETS]
            continue
        Q[:, :] = Qnew
        trace_integral += trace
        shrink += trace
        t = grid if last else t + hh
        h_next = _accept(A, w, plan, hh, e, -0.2, just_rejected)
        just_rejected = False
        h = max(h, h_next) if last else h_next
        steps += 1
        if not np.all(np.isfinite(w.y)):
            status = -1
            break
        if last or shrink - shrink_at_qr < -MAX_SHRINK:
            _orthonormalise(Q, S, stats, False)
            shrink_at_qr = shrink
        if last:
            if not onset_rows:
                row = _row(rows, row, t, S, trace_integral)
            grid = t + qr_dt
    for i in range(d):
        x[i] = w.y[i]
    for j in range(mode_io.size):
        mode_io[j] = w.mode[j]
        fresh_io[j] = w.fresh[j]
    stats[S_ONSETS] += int(out.feat[F_ONSETS] - onsets_before)
    stats[S_STEPS] += steps
    return x, Q, t, h, rows[:row], (steps if status == 0 else -1)
