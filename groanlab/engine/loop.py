"""The integration loop: adaptive steps, dense output, the switch model, events (numba).

State ``y = [q, q']``. Each contact has a mode: 0 smooth law; +1/-1 sliding in that
direction under a switch law (the friction force is ``s N |mu|(s v_rel)``, smooth within
the phase); 2 stuck (switch law; ``v_rel = 0`` exactly, the friction force is the
constraint force from ``W_S M^-1 (F + B_S lambda) = 0``). Mode changes (slip -> stick when
``v_rel`` reaches 0 and ``|lambda| <= mu_0 N``, else reversal; stick -> slip when
``|lambda|`` reaches ``mu_0 N``) are located by Illinois root finding on the dense output
and the step is then redone up to the event, so nothing is quantised to the output rate.
Smooth-law stick thresholds and the Poincaré section are located the same way and only
recorded.

For models whose contacts all use smooth laws the step can also be Rodas5P
(:mod:`groanlab.engine.rodas`), chosen per step by the stiffness switch of
``METHOD_AUTO``, or DOP853 (:mod:`groanlab.engine.dop853`, 8th order, for tight
tolerances); every method's dense output has the same form (``Q``, up to 7 terms), so
events and outputs are one code path.

:func:`integrate` is the loop; each part of a step is a helper: :func:`_step` (the
method's step and error norm), :func:`_switch_events`, :func:`_recorded_events`,
:func:`_outputs`, :func:`_apply_event` (mode change), :func:`_accept` with
:func:`_method_switch`. The parts every step of Dormand-Prince 5(4) runs are inlined; the
cold ones are called (:func:`_start`, :func:`_finish`, :func:`_apply_event`, the method
switch's stiffness test, the Rodas5P and DOP853 steps, DOP853's dense output, the
switch-law step): numba's inlining and LLVM's optimisation take longer than linearly in
the size of the function they work on, and the kernel compiles in a fraction of the time
it takes with everything inlined into one function (docs/engine.md, design decisions).
Its arguments are bundles (named tuples): the model
(:class:`~groanlab.engine.arrays.ModelArrays`), :class:`Settings`, :class:`Out`,
:class:`Plane` and the sizes of :func:`~groanlab.engine.work.work_arrays`. Call it
through :func:`groanlab.engine.kernel.run`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from groanlab._util import kernel_cache
from groanlab.engine import codegen
from groanlab.engine.contacts import (
    EV_SECTION,
    EV_SLIP,
    EV_SMOOTH,
    EV_STICK,
    contact_event,
    forces,
    initial_modes,
    light_event,
    project_stuck,
    rel_vel,
    sample_flags,
    settle_modes,
)
from groanlab.engine.dop853 import HIGH_ORDER_RTOL, dop853_error, dop853_interpolant, dop853_step
from groanlab.engine.dop853 import STABILITY_BOUNDARY as DOP853_BOUNDARY
from groanlab.engine.dop853 import STAGES as DOP853_STAGES
from groanlab.engine.dop853 import STAGES_DENSE as DOP853_STAGES_DENSE
from groanlab.engine.dopri import STABILITY_BOUNDARY as DOPRI5_BOUNDARY
from groanlab.engine.dopri import (
    dense,
    dopri_step,
    error_norm,
    interpolant,
    stiffness_ratio,
    switch_step,
)
from groanlab.engine.rodas import STAGES as RODAS_STAGES
from groanlab.engine.rodas import (
    contact_slopes,
    rodas_interpolant,
    rodas_step,
    spectral_radius_step,
)
from groanlab.engine.work import (
    C_CHECK_GAP,
    C_N_CALM,
    C_N_EXPLICIT,
    C_N_STEADY,
    C_N_STIFF,
    C_OUT,
    C_REJECTED,
    C_RHS,
    C_RODAS,
    C_SECTIONS,
    C_SLOPE_AT_Y,
    C_STEPS,
    C_STIFF_STEPS,
    C_TRANSITIONS,
    F_FIRST_ONSET,
    F_LAST_ONSET,
    F_ONSETS,
    F_RECORDED,
    F_REJECTED,
    F_RHS,
    F_SECTIONS,
    F_STATUS,
    F_STEPS,
    F_STICK_TIME,
    F_STIFF_STEPS,
    F_TRANSITIONS,
    F_VMAX,
    F_VMIN,
    METHOD_AUTO,
    METHOD_DOP853,
    METHOD_RODAS,
    STATUS_MAX_STEPS,
    STATUS_OK,
    STATUS_STEP_UNDERFLOW,
    work_arrays,
)

kernel_cache.install()  # before the cache=True kernels below
codegen.install()  # before any of the engine's kernels compiles

#: Method switch of METHOD_AUTO: every CHECK_EVERY-th accepted explicit step is tested
#: for stiffness, ``h rho > STIFF_HR`` (the step is stability-bound; ``rho`` from Hairer's
#: DOPRI5 test and from the Jacobian's spectral radius); after STIFF_CHECKS such tests
#: (the count reset by STEADY_CHECKS in a row below) the kernel goes to Rodas5P, and back
#: after CALM_STEPS Rodas5P steps in a row with ``h rho < CALM_HR``. While the checks find
#: ``h rho < STIFF_HR / 4`` the gap between them doubles, up to MAX_CHECK_GAP steps. The
#: thresholds are Dormand-Prince's; with DOP853 as the explicit method they scale by the
#: ratio of the two methods' stability boundaries (docs/engine.md, design decisions).
STIFF_HR, CHECK_EVERY, STIFF_CHECKS, STEADY_CHECKS = 2.0, 4, 2, 2
MAX_CHECK_GAP = 32
#: CALM_HR: back to the explicit method once its stable step (about 3.3 / rho for
#: Dormand-Prince) would be over four Rodas5P steps (an explicit step costs 1.5-2).
CALM_HR, CALM_STEPS = 0.75, 10
#: Largest factor of step growth, and the smallest after a rejection.
GROWTH_MAX, SHRINK_MIN = 10.0, 0.2


class Settings(NamedTuple):
    """Run settings of :func:`integrate`: end time (s), output rate (Hz), tolerances, the
    largest step (s), the step budget, the method code (``METHOD_*``) and the time (s)
    from which features and section points are recorded."""

    t_end: float
    fs: float
    rtol: float
    atol: float
    h_max: float
    max_steps: int
    method: int
    t_record: float


class Out(NamedTuple):
    """Output arrays of :func:`integrate`: states ``y`` (ns, 2n), accelerations ``a``
    (ns or 0, n), forces ``r`` (ns or 0, nc), stick flags ``s`` (ns, nc, int8),
    transitions ``ev`` (ne, 3), section points ``sec`` (nsec, 1 + 2n), features ``feat``."""

    y: np.ndarray
    a: np.ndarray
    r: np.ndarray
    s: np.ndarray
    ev: np.ndarray
    sec: np.ndarray
    feat: np.ndarray


class Plane(NamedTuple):
    """The section ``normal . y = offset`` crossed in ``direction`` (+1, -1, 0 both);
    ``normal`` all zero: none."""

    normal: np.ndarray
    offset: float
    direction: int


class Plan(NamedTuple):
    """What a run does, fixed at its start: every contact smooth; ``auto`` switching;
    ``high`` DOP853 as the explicit method; ``reach`` its stability boundary relative to
    Dormand-Prince's; ``use_sec`` a section to locate."""

    smooth: bool
    auto: bool
    high: bool
    reach: float
    use_sec: bool


@numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
def integrate(A, y0, st, out, plane, sizes):
    """Integrate from t = 0 to ``st.t_end``; outputs at ``k / st.fs`` while ``out.y`` has room.

    Parameters
    ----------
    A : ModelArrays
        The model (:func:`groanlab.engine.arrays.model_arrays`).
    y0 : ndarray (2n,)
        Initial state ``[q, q']``.
    st : Settings
    out : Out
        ``out.a`` with no rows: states and stick flags only (a trajectory; cheaper per
        sample).
    plane : Plane
    sizes : tuple
        ``(2n, n, nc)`` as integers (one compiled kernel for every shape) or as tuples of
        those lengths (a kernel compiled per shape; its loops have constant trip counts).

    Returns
    -------
    int
        Number of output samples written. ``out.feat`` holds the features and statistics
        (``F_*``).

    Compiled without numba's reference counting (``_nrt=False``: every helper would
    otherwise count references of each array it is passed), as are the helpers it calls,
    so nothing here allocates: the work arrays are on the stack.
    """
    w = work_arrays(sizes)
    plan = _start(A, y0, st, out, plane, w)
    cnt = w.cnt
    t = 0.0
    stuck_since = 0.0 if w.flag[0] else np.nan
    h = _initial_step(w.y, w.f0, st)
    just_rejected = False
    # int64, not the literal 0: a call typed first with a literal compiles twice
    status = np.int64(STATUS_OK)
    while t < st.t_end:
        if cnt[C_STEPS] >= st.max_steps:
            status = STATUS_MAX_STEPS
            break
        h = min(h, st.h_max, st.t_end - t)
        if h <= 1e-14 * max(1.0, t):
            status = STATUS_STEP_UNDERFLOW
            break
        regular, e, eighth = _step(A, w, plan, h, st.rtol, st.atol)
        if not regular:  # singular stage matrix: a smaller step
            cnt[C_REJECTED] += 1
            h *= 0.25
            continue
        expo = -0.125 if eighth else -0.2  # DOP853's error exponent 1/8, else 1/5
        if not e <= 1.0:  # a NaN norm (overflowing trial stages) is rejected too
            cnt[C_REJECTED] += 1
            h *= SHRINK_MIN if e != e else max(SHRINK_MIN, 0.9 * math.exp(expo * math.log(e)))
            just_rejected = True
            continue
        th_ev, j_ev, have_q = _switch_events(A, w, plane, h, eighth)
        th_end = th_ev if j_ev >= 0 else 1.0
        t_hi = t + th_end * h
        have_q, stuck_since = _recorded_events(A, w, plan, plane, out, st.t_record, t, h,
                                               th_end, have_q, eighth, stuck_since)
        _outputs(A, w, out, st.fs, t, h, t_hi, have_q, eighth)
        t = t_hi
        if j_ev >= 0:
            stuck_since = _apply_event(A, w, out, th_ev * h, j_ev, t, st.t_record,
                                       stuck_since)
        else:
            h = _accept(A, w, plan, h, e, expo, just_rejected)
            just_rejected = False
        if t >= st.t_record and w.R.size > 0:
            vr = rel_vel(A, w.y, 0)
            out.feat[F_VMIN] = min(out.feat[F_VMIN], vr)
            out.feat[F_VMAX] = max(out.feat[F_VMAX], vr)
    return _finish(A, w, out, t, st.t_record, stuck_since, status)


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _start(A, y0, st, out, plane, w):
    """Initial state, modes, slope, first output sample and features; returns the Plan."""
    y, feat, cnt = w.y, out.feat, w.cnt
    n2, nc = y.size, w.R.size
    for i in range(n2):
        y[i] = y0[i]
    feat[:] = 0.0
    feat[F_VMIN], feat[F_VMAX] = np.inf, -np.inf
    feat[F_FIRST_ONSET] = feat[F_LAST_ONSET] = np.nan
    use_sec = False
    for i in range(n2):
        use_sec = use_sec or plane.normal[i] != 0.0
    smooth = True
    for j in range(nc):
        smooth = smooth and A.switch[j] == 0
    auto = smooth and st.method == METHOD_AUTO
    # the explicit method: DOP853 (smooth laws: asked for, or auto at tight tolerances)
    high = smooth and (st.method == METHOD_DOP853 or (auto and st.rtol <= HIGH_ORDER_RTOL))
    # the switch's thresholds are written for Dormand-Prince; DOP853 reaches further
    reach = DOP853_BOUNDARY / DOPRI5_BOUNDARY if high else 1.0
    cnt[C_RODAS] = smooth and st.method == METHOD_RODAS  # the method of the next step
    cnt[C_N_EXPLICIT] = cnt[C_CHECK_GAP] = CHECK_EVERY
    for i in range(n2):
        w.p[i] = (1.0 + 0.1 * i) / math.sqrt(n2 * (1.0 + 0.1 * n2) ** 2)
    initial_modes(A, y, w.mode, w.fresh, w.acc, w.R, w.gain)
    sample_flags(A, y, w.mode, w.flag)
    forces(A, y, w.mode, w.acc, w.R, w.gain)
    _slope(y, w.acc, w.f0)
    cnt[C_RHS] = 1
    if out.y.shape[0] > 0:
        if out.a.shape[0] > 0:
            forces(A, y, w.mode, w.acc, w.R, w.gain)
        _record(A, w, out, y)
    return Plan(smooth, auto, high, reach, use_sec)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _initial_step(y, f0, st):
    """Hairer's initial step (s): from the norms of y and y' scaled by the tolerances."""
    n2 = y.size
    d0 = d1 = 0.0
    for i in range(n2):
        sc = abs(y[i]) * st.rtol + st.atol
        d0 += (y[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0, d1 = math.sqrt(d0 / n2), math.sqrt(d1 / n2)
    h = 0.01 * d0 / d1 if d0 > 1e-5 and d1 > 1e-5 else 1e-6
    return min(h, st.h_max, st.t_end)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _step(A, w, plan, h, rtol, atol):
    """One step of the current method from ``w.y``: ``(regular, error norm, eighth)``.

    ``regular`` False: Rodas5P's stage matrix was singular. ``eighth``: the step was
    DOP853's (error exponent 1/8).
    """
    cnt = w.cnt
    cnt[C_STEPS] += 1
    if cnt[C_RODAS]:
        regular, e = _rodas_attempt(A, w, h, rtol, atol)
        return regular, e, False
    if plan.high:
        return True, _dop853_attempt(A, w, h, rtol, atol), True
    if plan.smooth:
        dopri_step(A, w, h, True)
    else:
        switch_step(A, w, h)
    cnt[C_RHS] += 6
    return True, error_norm(w.err, w.y, w.ynew, rtol, atol), False


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _rodas_attempt(A, w, h, rtol, atol):
    """A Rodas5P step and its error norm: ``(regular, error norm)`` (``regular`` False:
    a singular stage matrix). Called, not inlined (a cold path)."""
    cnt = w.cnt
    if not cnt[C_SLOPE_AT_Y]:
        contact_slopes(A, w.y, w.S)
        cnt[C_SLOPE_AT_Y] = True
    cnt[C_RHS] += RODAS_STAGES
    if not rodas_step(A, w, h):
        return False, 0.0
    return True, error_norm(w.err, w.y, w.ynew, rtol, atol)


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _dop853_attempt(A, w, h, rtol, atol):
    """A DOP853 step; returns its error norm (called, not inlined)."""
    dop853_step(A, w, h)
    w.cnt[C_RHS] += DOP853_STAGES
    return dop853_error(w.K, h, w.y, w.ynew, rtol, atol)


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _dop853_dense(A, w, h):
    """DOP853's dense output of the last step, its three extra stages counted (called,
    not inlined)."""
    dop853_interpolant(A, w, h)
    w.cnt[C_RHS] += DOP853_STAGES_DENSE - DOP853_STAGES - 1


@numba.njit(cache=True, error_model="numpy", inline="always")
def _dense_coefficients(A, w, h, eighth):
    """``w.Q`` of the last step of whichever method took it (DOP853's three extra stages
    counted as evaluations)."""
    if w.cnt[C_RODAS]:  # inlined: a call per Rodas5P step costs more than it
        rodas_interpolant(w.K, w.y, w.ynew, h, w.Q)
    elif eighth:
        _dop853_dense(A, w, h)
    else:
        interpolant(w.K, w.Q)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _switch_events(A, w, plane, h, eighth):
    """The first mode change of a switch-law contact within the step: ``(theta, contact,
    have_q)`` (contact -1: none; ``have_q``: ``w.Q`` holds the step's dense output)."""
    y, ynew, mode, fresh = w.y, w.ynew, w.mode, w.fresh
    have_q = False
    th_ev, j_ev = 2.0, np.int64(-1)  # int64, not the literal -1 (see integrate's status)
    for j in range(mode.size):
        if mode[j] == 0:
            continue
        kind = EV_STICK if mode[j] == 2 else EV_SLIP
        if kind == EV_SLIP:
            ga = light_event(A, j, kind, y, mode, plane)
            gb = light_event(A, j, kind, ynew, mode, plane)
        else:
            ga = contact_event(A, j, kind, y, mode, plane, w.acc, w.R, w.gain)
            gb = contact_event(A, j, kind, ynew, mode, plane, w.acc, w.R, w.gain)
        if kind == EV_SLIP and fresh[j]:
            if gb > 0.0:
                fresh[j] = False
            continue
        hit = (ga > 0.0 and gb <= 0.0) if kind == EV_SLIP else (ga >= 0.0 and gb < 0.0)
        if hit:
            if not have_q:
                _dense_coefficients(A, w, h, eighth)
                have_q = True
            th = _root(A, w, plane, j, kind, h, 0.0, ga, 1.0, gb)
            if th < th_ev:
                th_ev, j_ev = th, j
    return th_ev, j_ev, have_q


@numba.njit(cache=True, error_model="numpy", inline="always")
def _recorded_events(A, w, plan, plane, out, t_record, t, h, th_end, have_q, eighth,
                     stuck_since):
    """Smooth-law stick thresholds (flags, transitions, contact 0's stick time) and section
    crossings up to ``theta = th_end``; returns ``(have_q, stuck_since)``."""
    y, yend, mode, cnt = w.y, w.yend, w.mode, w.cnt
    nc = mode.size
    if th_end < 1.0:
        dense(y, w.Q, h, th_end, yend)
    else:
        for i in range(y.size):
            yend[i] = w.ynew[i]
    for j in range(nc + 1):
        is_sec = j == nc
        if is_sec and not plan.use_sec:
            continue
        if not is_sec and mode[j] != 0:
            continue
        kind = EV_SECTION if is_sec else EV_SMOOTH
        ga = light_event(A, j, kind, y, mode, plane)
        gb = light_event(A, j, kind, yend, mode, plane)
        if (ga > 0.0) == (gb > 0.0) or ga == 0.0:
            continue
        up = gb > 0.0
        if is_sec and plane.direction != 0 and up != (plane.direction > 0):
            continue
        if not have_q:
            _dense_coefficients(A, w, h, eighth)
            have_q = True
        th = _root(A, w, plane, j, kind, h, 0.0, ga, th_end, gb)
        t_x = t + th * h
        if is_sec:
            if t_x >= t_record:
                k = cnt[C_SECTIONS]
                if k < out.sec.shape[0]:
                    out.sec[k, 0] = t_x
                    dense(y, w.Q, h, th, out.sec[k, 1:])
                cnt[C_SECTIONS] = k + 1
        else:
            onset = not up
            w.flag[j] = onset
            cnt[C_TRANSITIONS] = _transition(out, cnt[C_TRANSITIONS], t_x, j, onset, t_record)
            if j == 0:
                stuck_since = _stick_time(out.feat, stuck_since, t_x, onset, t_record)
    return have_q, stuck_since


@numba.njit(cache=True, error_model="numpy", inline="always")
def _outputs(A, w, out, fs, t, h, t_hi, have_q, eighth):
    """Output samples at ``k / fs`` up to ``t_hi`` on the dense output of this step."""
    cnt = w.cnt
    dt_out = 1.0 / fs
    ns = out.y.shape[0]
    t_out = cnt[C_OUT] * dt_out  # the next output time (k / fs to within one rounding)
    if cnt[C_OUT] < ns and t_out <= t_hi + 1e-12 * t_hi:
        if not have_q:
            _dense_coefficients(A, w, h, eighth)
        inv_h = 1.0 / h
        full = out.a.shape[0] > 0
        while cnt[C_OUT] < ns and t_out <= t_hi + 1e-12 * t_hi:
            dense(w.y, w.Q, h, (t_out - t) * inv_h, w.ytmp)
            if full:  # called: a sample's forces cost more than the call
                forces(A, w.ytmp, w.mode, w.acc, w.R, w.gain)
            _record(A, w, out, w.ytmp)
            t_out = cnt[C_OUT] * dt_out


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _apply_event(A, w, out, h_event, j, t, t_record, stuck_since):
    """Redo the step exactly up to the event (size ``h_event``, ending at ``t``), then
    switch contact ``j``'s mode and settle the others; returns ``stuck_since``."""
    y, mode, cnt = w.y, w.mode, w.cnt
    cnt[C_SLOPE_AT_Y] = False
    switch_step(A, w, h_event)
    cnt[C_RHS] += 6
    for i in range(y.size):
        y[i] = w.ynew[i]
    was_stuck = mode[j] == 2
    if was_stuck:
        forces(A, y, mode, w.acc, w.R, w.gain)
        mode[j] = 1 if w.R[j] > 0.0 else -1
        w.fresh[j] = True
    else:
        project_stuck(A, y, j)
        mode[j] = 2
    settle_modes(A, y, mode, w.fresh, w.acc, w.R, w.gain)
    onset = mode[j] == 2
    if onset != was_stuck:
        cnt[C_TRANSITIONS] = _transition(out, cnt[C_TRANSITIONS], t, j, onset, t_record)
        if j == 0:
            stuck_since = _stick_time(out.feat, stuck_since, t, onset, t_record)
    forces(A, y, mode, w.acc, w.R, w.gain)
    _slope(y, w.acc, w.f0)
    cnt[C_RHS] += 1
    return stuck_since


@numba.njit(cache=True, error_model="numpy", inline="always")
def _accept(A, w, plan, h, e, expo, just_rejected):
    """Take the step's end as the state, run the method switch; returns the next step."""
    y, cnt = w.y, w.cnt
    for i in range(y.size):
        y[i] = w.ynew[i]
        w.f0[i] = w.f1[i]
    rodas = cnt[C_RODAS]
    cnt[C_SLOPE_AT_Y] = rodas  # a Rodas5P step evaluated the slopes at its end
    if rodas:
        cnt[C_STIFF_STEPS] += 1
        for j in range(w.S.size):
            w.S[j] = w.S1[j]
    if plan.auto:
        _method_switch(A, w, plan, h)
    # no growth right after a rejection (Hairer & Wanner's DOPRI5)
    fac = min(GROWTH_MAX, 0.9 * math.exp(expo * math.log(e))) if e > 0.0 else GROWTH_MAX
    return h * (min(fac, 1.0) if just_rejected else fac)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _method_switch(A, w, plan, h):
    """METHOD_AUTO after an accepted step of size ``h``: to Rodas5P where the explicit
    steps are stability-bound (:func:`_stiffness_check`, every few explicit steps), back
    where they are not (``CALM_*``: after every Rodas5P step; inlined, as a call per
    Rodas5P step would cost more than the test)."""
    cnt = w.cnt
    if cnt[C_RODAS]:
        rho = spectral_radius_step(A, w.S, w.p, w.Jp)
        cnt[C_N_CALM] = cnt[C_N_CALM] + 1 if h * rho < CALM_HR * plan.reach else 0
        if cnt[C_N_CALM] >= CALM_STEPS:
            cnt[C_RODAS], cnt[C_N_CALM], cnt[C_N_STIFF] = False, 0, 0
    elif cnt[C_N_EXPLICIT] > 1:
        cnt[C_N_EXPLICIT] -= 1
    else:
        _stiffness_check(A, w, plan, h)


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _stiffness_check(A, w, plan, h):
    """The stiffness test of :func:`_method_switch` (``STIFF_*``; called, not inlined)."""
    cnt = w.cnt
    reach = plan.reach
    cnt[C_N_EXPLICIT] -= 1
    # Hairer's test, and the Jacobian's radius: Hairer's test misses stiffness at
    # round-off level (tight atol)
    contact_slopes(A, w.y, w.S)
    cnt[C_SLOPE_AT_Y] = True
    hr = h * spectral_radius_step(A, w.S, w.p, w.Jp)
    if not plan.high:  # Hairer's test is written for DOPRI5's stages
        hr = max(hr, stiffness_ratio(w.K))
    calm = hr < 0.25 * STIFF_HR * reach
    cnt[C_CHECK_GAP] = min(2 * cnt[C_CHECK_GAP], MAX_CHECK_GAP) if calm else CHECK_EVERY
    cnt[C_N_EXPLICIT] = cnt[C_CHECK_GAP]
    if hr > STIFF_HR * reach:
        cnt[C_N_STIFF], cnt[C_N_STEADY] = cnt[C_N_STIFF] + 1, 0
    else:
        cnt[C_N_STEADY] += 1
        if cnt[C_N_STEADY] >= STEADY_CHECKS:
            cnt[C_N_STIFF] = 0
    if cnt[C_N_STIFF] >= STIFF_CHECKS:
        cnt[C_RODAS], cnt[C_N_CALM], cnt[C_N_STIFF] = True, 0, 0


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _finish(A, w, out, t, t_record, stuck_since, status):
    """Samples left by rounding at the very end, the last stick time, the statistics;
    returns the number of samples written."""
    cnt, feat = w.cnt, out.feat
    full = out.a.shape[0] > 0
    while cnt[C_OUT] < out.y.shape[0] and status == STATUS_OK:
        if full:
            forces(A, w.y, w.mode, w.acc, w.R, w.gain)
        _record(A, w, out, w.y)
    if w.R.size > 0 and not math.isnan(stuck_since):
        feat[F_STICK_TIME] += t - max(stuck_since, t_record)
    feat[F_RECORDED] = max(t - t_record, 0.0)
    feat[F_STEPS], feat[F_REJECTED], feat[F_RHS] = cnt[C_STEPS], cnt[C_REJECTED], cnt[C_RHS]
    feat[F_STATUS], feat[F_TRANSITIONS] = status, cnt[C_TRANSITIONS]
    feat[F_SECTIONS], feat[F_STIFF_STEPS] = cnt[C_SECTIONS], cnt[C_STIFF_STEPS]
    return cnt[C_OUT]


@numba.njit(cache=True, error_model="numpy")
def _root(A, w, plane, j, kind, h, lo, glo, hi, ghi):
    """Illinois root of event ``(j, kind)`` on the dense output between theta lo and hi."""
    side = 0
    for _ in range(80):
        th = hi - ghi * (hi - lo) / (ghi - glo) if ghi != glo else 0.5 * (lo + hi)
        if not (lo < th < hi):
            th = 0.5 * (lo + hi)
        dense(w.y, w.Q, h, th, w.ytmp)
        g = contact_event(A, j, kind, w.ytmp, w.mode, plane, w.acc, w.R, w.gain)
        if (g > 0.0) == (glo > 0.0):
            lo, glo = th, g
            if side == -1:
                ghi *= 0.5
            side = -1
        else:
            hi, ghi = th, g
            if side == 1:
                glo *= 0.5
            side = 1
        if (hi - lo) * h <= 1e-15 * (1.0 + abs(h)) or g == 0.0:
            break
    return hi


@numba.njit(cache=True, error_model="numpy", inline="always")
def _slope(y, acc, f):
    """``f = [q', q'']`` from the state and the accelerations (a loop: a slice assignment
    checks for overlap and may allocate a copy)."""
    n = acc.size
    for i in range(n):
        f[i] = y[n + i]
        f[n + i] = acc[i]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _record(A, w, out, y):
    """Store output sample ``w.cnt[C_OUT]`` (state ``y``, and the accelerations and forces
    in ``w.acc``, ``w.R`` when ``out.a`` has rows), and count it. Row copies are loops (a
    slice assignment costs more than the forces themselves)."""
    k = w.cnt[C_OUT]
    mode = w.mode
    full = out.a.shape[0] > 0
    if full:
        for i in range(w.acc.size):
            out.a[k, i] = w.acc[i]
    for i in range(y.size):
        out.y[k, i] = y[i]
    for j in range(mode.size):
        if full:
            out.r[k, j] = w.R[j]
        if mode[j] == 2:
            out.s[k, j] = 1
        elif mode[j] == 0:
            out.s[k, j] = 1 if abs(rel_vel(A, y, j)) < A.thr[j] else 0
        else:
            out.s[k, j] = 0
    w.cnt[C_OUT] = k + 1


@numba.njit(cache=True, error_model="numpy")
def _transition(out, n_ev, t, j, onset, t_record):
    """Record a stick transition (and contact 0's onset features); returns the count."""
    ev, feat = out.ev, out.feat
    if n_ev < ev.shape[0]:
        ev[n_ev, 0], ev[n_ev, 1], ev[n_ev, 2] = t, j, 1.0 if onset else -1.0
    if j == 0 and onset and t >= t_record:
        feat[F_ONSETS] += 1
        if math.isnan(feat[F_FIRST_ONSET]):
            feat[F_FIRST_ONSET] = t
        feat[F_LAST_ONSET] = t
    return n_ev + 1


@numba.njit(cache=True, error_model="numpy")
def _stick_time(feat, stuck_since, t, onset, t_record):
    """Contact 0's stick time: start a phase at an onset, add it up at a slip onset."""
    if onset:
        return t
    if not math.isnan(stuck_since) and t > t_record:
        feat[F_STICK_TIME] += t - max(stuck_since, t_record)
    return np.nan
