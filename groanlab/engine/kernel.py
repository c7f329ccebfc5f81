"""The one numba kernel: adaptive Dormand–Prince 5(4), dense output, switch model, events.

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
events and outputs are one code path. One source, compiled per model shape
(:func:`shape_of`), without numba's reference counting and with its work arrays on the
stack (:func:`integrate_shaped`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numba
import numpy as np

from groanlab.engine.arrays import ModelArrays
from groanlab.engine.contacts import (
    EV_SECTION,
    EV_SLIP,
    EV_SMOOTH,
    EV_STICK,
    accel_on,
    contact_event,
    forces,
    light_event,
    project_stuck,
    rel_vel_on,
    sample_flags,
    settle_modes,
)
from groanlab.engine.dop853 import (
    DENSE_TERMS,
    HIGH_ORDER_RTOL,
    STAGES_DENSE,
    dop853_error,
    dop853_interpolant,
    dop853_step,
)
from groanlab.engine.dop853 import STABILITY_BOUNDARY as DOP853_BOUNDARY
from groanlab.engine.dop853 import STAGES as DOP853_STAGES
from groanlab.engine.dopri import STABILITY_BOUNDARY as DOPRI5_BOUNDARY
from groanlab.engine.dopri import (
    dense,
    dopri_step,
    error_norm,
    interpolant,
    smooth_step,
    stiffness_ratio,
)
from groanlab.engine.rodas import (
    STAGES,
    contact_slopes,
    rodas_interpolant,
    rodas_step,
    spectral_radius_step,
)
from groanlab.engine.stack import MAX_ELEMENTS, stack_array
from groanlab.errors import GroanlabError, ParameterError

#: Indices of the feature vector written by :func:`integrate_shaped`.
F_STICK_TIME, F_RECORDED, F_ONSETS, F_FIRST_ONSET, F_LAST_ONSET, F_VMIN, F_VMAX = range(7)
F_STEPS, F_REJECTED, F_RHS, F_STATUS, F_TRANSITIONS, F_SECTIONS, F_STIFF_STEPS = range(7, 14)
N_FEATURES = 14
STATUS_OK, STATUS_STEP_UNDERFLOW, STATUS_MAX_STEPS = 0, 1, 2
#: Integration methods of :func:`integrate_shaped` (``method``).
METHOD_DOPRI, METHOD_RODAS, METHOD_AUTO, METHOD_DOP853 = 0, 1, 2, 3
#: Method switch of METHOD_AUTO: every CHECK_EVERY-th accepted Dormand-Prince step is
#: tested for stiffness, ``h rho > STIFF_HR`` (the step is stability-bound; ``rho`` from
#: Hairer's DOPRI5 test and from the Jacobian's spectral radius); after STIFF_CHECKS such
#: tests (the count reset by STEADY_CHECKS in a row below) the kernel goes to Rodas5P, and
#: back after CALM_STEPS Rodas5P steps in a row with ``h rho < CALM_HR``.
#: CALM_HR = 0.75: the explicit method's stable step (about 3.3 / rho for Dormand-Prince)
#: must be over four Rodas5P steps -- an explicit step costs 1.5-2 Rodas5P steps on small
#: models, and its accuracy limit is often below its stability limit (with 1.5, the stiff
#: 1-DOF belt at rtol 1e-9 left Rodas5P in the slip take-off, where DOP853 then stepped no
#: longer: 283 -> 267 us in the kernel; wei-4dof unchanged).
#: The thresholds are Dormand-Prince's; with DOP853 as the explicit method they scale by
#: the ratio of the two methods' stability boundaries on the negative real axis.
#: STIFF_HR = 2 (below Dormand-Prince's boundary of about 3.3): steps that hover near the
#: boundary in stick phases switch too (3 missed many at tight tolerances: 1 s of the
#: stiff 1-DOF belt at rtol 1e-9 took 1,738 steps, 939 with 2). STIFF_CHECKS = 2 (was 4):
#: the switch comes a few steps sooner at each stick onset (the same run 0.32 -> 0.31 ms,
#: 1e-6 of the range 0.13 -> 0.11 ms).
#: While the checks find ``h rho < STIFF_HR / 4`` the gap between them doubles, up to
#: MAX_CHECK_GAP steps (a check costs about a fifth of a step), and returns to CHECK_EVERY
#: as soon as one finds more.
STIFF_HR, CHECK_EVERY, STIFF_CHECKS, STEADY_CHECKS = 2.0, 4, 2, 2
MAX_CHECK_GAP = 32
CALM_HR, CALM_STEPS = 0.75, 10
#: Method names (``method=``) -> kernel codes.
METHOD_CODES = {"auto": METHOD_AUTO, "dopri5": METHOD_DOPRI, "rodas5p": METHOD_RODAS,
                "dop853": METHOD_DOP853}
#: Default tolerances (relative; absolute in SI state units) and step budget.
RTOL, ATOL = 1e-8, 1e-12
MAX_STEPS = 50_000_000
#: Runs of one ensemble or sweep from which they take the shape-specialised kernel.
SPECIALISE_FROM = 16


@numba.njit(cache=True, error_model="numpy")
def _root(A, j, kind, y0, Q, h, mode, secn, secc, lo, glo, hi, ghi, ytmp, acc, R, gain):
    """Illinois root of event ``(j, kind)`` on the dense output between theta lo and hi."""
    side = 0
    for _ in range(80):
        th = hi - ghi * (hi - lo) / (ghi - glo) if ghi != glo else 0.5 * (lo + hi)
        if not (lo < th < hi):
            th = 0.5 * (lo + hi)
        dense(y0, Q, h, th, ytmp)
        g = contact_event(A, j, kind, ytmp, mode, secn, secc, acc, R, gain)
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


class Tolerances(NamedTuple):
    """Step control of a run: error tolerances, largest step, step budget.

    ``rtol`` relative; ``atol`` absolute, in the state's SI units; ``h_max`` (s); after
    ``max_steps`` steps the run gives up (:data:`STATUS_MAX_STEPS`).
    """

    rtol: float = RTOL
    atol: float = ATOL
    h_max: float = math.inf
    max_steps: int = MAX_STEPS


class Outputs(NamedTuple):
    """What a run records besides its features.

    ``samples``: states (and stick flags) at ``k / fs``, ``k = 0 .. samples - 1`` (0:
    none); ``full``: accelerations and contact forces at those times too;
    ``transitions``: stick/slip transitions kept at most; ``section_points``: section
    crossings kept at most (all are counted); ``t_record`` (s): features and section
    points from this time on.
    """

    samples: int = 0
    full: bool = False
    transitions: int = 0
    section_points: int = 0
    t_record: float = 0.0


@dataclass(frozen=True)
class Hyperplane:
    """Section ``normal . y = offset`` in the state ``y = [q, q']``, crossed in ``direction``.

    ``direction``: +1 upward (``normal . y`` increasing), -1 downward, 0 both.
    """

    normal: np.ndarray
    offset: float = 0.0
    direction: int = 1

    def to_dict(self) -> dict[str, Any]:
        """``normal`` (list), ``offset``, ``direction``."""
        return {"normal": np.asarray(self.normal, dtype=float).tolist(),
                "offset": float(self.offset), "direction": int(self.direction)}


class KernelResult(NamedTuple):  # a named tuple: built in a tenth of a dataclass's time
    """What :func:`run` returns (arrays trimmed to what the run wrote).

    ``out_y`` (samples, 2n) states, ``out_a`` (samples or 0, n) accelerations, ``out_r``
    (samples or 0, nc) contact forces, ``out_s`` (samples, nc) int8 stick flags, ``ev``
    (k, 3) transitions (time s, contact, +1 stick onset / -1 slip onset), ``sec`` (k, 1 +
    2n) section points (time s, state), ``feat`` the feature vector (``F_*``), ``method``
    the method's name, ``y0`` the initial state.
    """

    out_y: np.ndarray
    out_a: np.ndarray
    out_r: np.ndarray
    out_s: np.ndarray
    ev: np.ndarray
    sec: np.ndarray
    feat: np.ndarray
    method: str
    y0: np.ndarray


def run(arrays: ModelArrays, y0: np.ndarray, *, t_end: float, fs: float, method: str,
        tolerances: Tolerances, outputs: Outputs, section: Hyperplane | None = None,
        name: str = "", specialised: bool = False) -> KernelResult:
    """Integrate one run from ``y0`` at t = 0 to ``t_end``: the engine's one entry point.

    Allocates the outputs, calls the kernel and checks its status.

    Parameters
    ----------
    arrays : ModelArrays
        The model (:func:`groanlab.engine.arrays.model_arrays`).
    y0 : ndarray (2n,)
        Initial state ``[q, q']`` (SI).
    t_end, fs : float
        End time (s) and output rate (Hz; outputs at ``k / fs``).
    method : str
        A key of :data:`METHOD_CODES` (``"auto"``, ``"dopri5"``, ``"rodas5p"``,
        ``"dop853"``), as :func:`groanlab.engine.simulate.resolve_method` resolves it.
    tolerances : Tolerances
    outputs : Outputs
    section : Hyperplane, optional
        Poincare section to locate (none by default).
    name : str
        The model's name, for error messages.
    specialised : bool
        Run the kernel compiled for this model shape (:func:`shape_of`; compiled once per
        shape and cached): for ensembles and sweeps, where its speed repays the compile.

    Returns
    -------
    KernelResult

    Raises
    ------
    ParameterError
        If the outputs do not fit in memory, or the model is too large.
    GroanlabError
        If the integration failed (step size underflow, too many steps).
    """
    n2 = y0.size
    nc = arrays.W.shape[0]
    ns, rows = int(outputs.samples), int(outputs.samples) if outputs.full else 0
    try:
        out_y, out_s = np.empty((ns, n2)), np.empty((ns, nc), dtype=np.int8)
        out_a, out_r = np.empty((rows, n2 // 2)), np.empty((rows, nc))
    except MemoryError:
        raise ParameterError(f"{ns:,} samples at fs = {fs:g} Hz are too many to hold in "
                             "memory (shorten the run or lower fs)") from None
    ev = np.empty((int(outputs.transitions), 3))
    sec = np.empty((int(outputs.section_points), n2 + 1))
    feat = np.empty(N_FEATURES)
    plane = section or Hyperplane(np.zeros(n2), 0.0, 0)
    tol = tolerances
    written = integrate_shaped(
        arrays, y0, float(t_end), float(fs), float(tol.rtol), float(tol.atol),
        float(tol.h_max), int(tol.max_steps), METHOD_CODES[method], float(outputs.t_record),
        out_y, out_a, out_r, out_s, ev, np.ascontiguousarray(plane.normal, dtype=np.float64),
        float(plane.offset), int(plane.direction), sec, feat, *shape_of(n2, nc))
    _check_status(feat, name, tol.max_steps)
    if written < ns:  # cannot happen for a run that ended well; never hand out garbage
        raise GroanlabError(f"simulation of model {name!r} wrote {written} of {ns} samples")
    n_ev = min(int(feat[F_TRANSITIONS]), ev.shape[0])
    n_sec = min(int(feat[F_SECTIONS]), sec.shape[0])
    return KernelResult(out_y, out_a, out_r, out_s, ev[:n_ev], sec[:n_sec], feat, method, y0)


def _check_status(feat: np.ndarray, name: str, max_steps: int) -> None:
    status = int(feat[F_STATUS])
    if status != STATUS_OK:
        why = "step size underflow" if status == STATUS_STEP_UNDERFLOW else \
            f"more than {max_steps} steps"
        raise GroanlabError(f"simulation of model {name!r} failed: {why} "
                            "(check the parameters, or loosen rtol/atol)")


def shape_of(n2: int, nc: int) -> tuple[tuple, tuple]:
    """The shape arguments of :func:`integrate_shaped` for 2n states and nc contacts.

    Tuples of that length: their lengths are compile-time constants of the compiled
    kernel (numba specialises on tuple types and caches each specialisation), so every
    loop over states and contacts has a constant trip count, which LLVM unrolls and keeps
    in registers (about 20 % less time per step than one kernel for every size, measured
    on ``wei-4dof``).
    """
    n = int(n2) // 2
    if n * n > MAX_ELEMENTS:
        raise ParameterError(f"a model with {n} degrees of freedom is too large for the "
                             f"engine (at most {math.isqrt(MAX_ELEMENTS)}: its work arrays "
                             "are on the stack)")
    return (0,) * int(n2), (0,) * int(nc)


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"}, _nrt=False)
def integrate_shaped(A, y0, t_end, fs, rtol, atol, h_max, max_steps, method, t_record,
                     out_y, out_a, out_r, out_s, ev, secn, secc, secdir, sec, feat,
                     state_shape, contact_shape):
    """The integration loop, with the shape arguments of :func:`shape_of` (releases the GIL).

    Compiled without numba's reference counting (``_nrt=False``): every helper inlined
    into the loop would otherwise increment and decrement the reference count of each
    array it is passed, two atomic operations per array and call that numba's pruning
    pass does not remove from a function this size (measured: 62 -> 14 ns per
    acceleration evaluation of ``minimal-1dof``). So nothing here allocates: the work
    arrays are on the stack (:func:`~groanlab.engine.stack.stack_array`), and the
    cold-path helpers it calls inherit the setting, except the stick gain's inverse,
    which sets ``_nrt=True`` itself.
    """
    n2, nc = len(state_shape), len(contact_shape)  # constants of this specialisation
    n = n2 // 2
    # work arrays sized by tuples (compile-time lengths): 2n states, n DOF, nc contacts
    s2, s1, c = state_shape, state_shape[::2], contact_shape
    y, ynew, err = (stack_array(1, s2, np.float64)[0], stack_array(1, s2, np.float64)[0],
                    stack_array(1, s2, np.float64)[0])
    ytmp, yend = stack_array(1, s2, np.float64)[0], stack_array(1, s2, np.float64)[0]
    f0, f1 = stack_array(1, s2, np.float64)[0], stack_array(1, s2, np.float64)[0]
    p_iter, Jp = stack_array(1, s2, np.float64)[0], stack_array(1, s2, np.float64)[0]
    K, F, Q = (stack_array(STAGES_DENSE, s2, np.float64), stack_array(STAGES, s2, np.float64),
               stack_array(s2, DENSE_TERMS, np.float64))
    G, piv = stack_array(s1, s1, np.float64), stack_array(1, s1, np.int64)[0]
    acc, bv = stack_array(1, s1, np.float64)[0], stack_array(1, s1, np.float64)[0]
    R, gain = stack_array(1, c, np.float64)[0], stack_array(c, s1, np.float64)
    # contacts' slopes mu'(v_rel) at y (valid while slope_at_y) and at ynew
    S, S1 = stack_array(1, c, np.float64)[0], stack_array(1, c, np.float64)[0]
    mode = stack_array(1, c, np.int64)[0]
    fresh, flag = stack_array(1, c, np.bool_)[0], stack_array(1, c, np.bool_)[0]
    for i in range(n2):
        y[i] = y0[i]
    feat[:] = 0.0
    feat[F_VMIN], feat[F_VMAX] = np.inf, -np.inf
    feat[F_FIRST_ONSET] = feat[F_LAST_ONSET] = np.nan
    use_sec = False
    for i in range(n2):
        use_sec = use_sec or secn[i] != 0.0
    all_smooth = True
    for j in range(nc):
        all_smooth = all_smooth and A.switch[j] == 0
    rodas = all_smooth and method == METHOD_RODAS  # the method of the next step
    auto = all_smooth and method == METHOD_AUTO
    # the explicit method: DOP853 (smooth laws: asked for, or auto at tight tolerances)
    high = all_smooth and (method == METHOD_DOP853 or (auto and rtol <= HIGH_ORDER_RTOL))
    # the switch's thresholds are written for Dormand-Prince; DOP853 reaches further
    reach = DOP853_BOUNDARY / DOPRI5_BOUNDARY if high else 1.0
    n_stiff = n_steady = n_calm = stiff_steps = 0
    n_explicit = check_gap = CHECK_EVERY  # steps to the next stiffness check; their gap
    for i in range(n2):
        p_iter[i] = (1.0 + 0.1 * i) / math.sqrt(n2 * (1.0 + 0.1 * n2) ** 2)
    # the model's arrays bound once, for the inlined helpers that take them one by one
    MiK, MiC, a0, MiB, W, vd, N, law, coef, thr = (A.MiK, A.MiC, A.a0, A.MiB, A.W, A.vd, A.N,
                                                   A.law, A.coef, A.thr)
    ns_out, ne_cap, nsec_cap = out_y.shape[0], ev.shape[0], sec.shape[0]
    # the smooth path's input matrix: M^-1 B diag(N), accelerations per unit coefficient
    MiBN = stack_array(s1, c, np.float64)
    for i in range(n):
        for j in range(nc):
            MiBN[i, j] = MiB[i, j] * N[j]
    dt_out = 1.0 / fs
    n_ev = n_sec = 0

    settle_modes(A, y, mode, fresh, acc, R, gain, True)
    sample_flags(A, y, mode, flag)
    forces(A, y, mode, acc, R, gain)
    _slope(y, acc, f0)
    n_rhs = 1
    k_out = 0
    t = 0.0
    if ns_out > 0:
        k_out = _emit(A, y, mode, 0, out_y, out_a, out_r, out_s, acc, R, gain)
    stuck_since = 0.0 if flag[0] else np.nan

    d0 = d1 = 0.0  # Hairer's initial step: norms of y and y' scaled by the tolerances
    for i in range(n2):
        sc = abs(y[i]) * rtol + atol
        d0 += (y[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0, d1 = math.sqrt(d0 / n2), math.sqrt(d1 / n2)
    h = 0.01 * d0 / d1 if d0 > 1e-5 and d1 > 1e-5 else 1e-6
    h = min(h, h_max, t_end)
    steps = rejected = 0
    just_rejected = False
    slope_at_y = False  # S holds the slopes at y (Rodas5P's Jacobian, the stiffness test)
    status = STATUS_OK
    while t < t_end:
        if steps >= max_steps:
            status = STATUS_MAX_STEPS
            break
        h = min(h, h_max, t_end - t)
        if h <= 1e-14 * max(1.0, t):
            status = STATUS_STEP_UNDERFLOW
            break
        if rodas:
            if not slope_at_y:
                contact_slopes(W, vd, law, coef, y, S)
                slope_at_y = True
            regular = rodas_step(MiK, MiC, a0, MiBN, W, vd, law, coef, y, f0, S, h, K, F,
                                 G, piv, ytmp, bv, ynew, err, f1, S1, R)
            n_rhs += STAGES
            steps += 1
            if not regular:  # singular stage matrix: a smaller step
                rejected += 1
                h *= 0.25
                continue
        elif high:
            dop853_step(MiK, MiC, a0, MiBN, W, vd, law, coef, y, f0, h, K, ynew, f1, R)
            n_rhs += DOP853_STAGES
            steps += 1
        else:
            if all_smooth:
                smooth_step(MiK, MiC, a0, MiBN, W, vd, law, coef, y, f0, h, K, ynew, err,
                            f1, R)
            else:
                dopri_step(A, y, f0, h, mode, K, ynew, err, f1, acc, R, gain)
            n_rhs += 6
            steps += 1
        eighth = high and not rodas  # the step was DOP853's (error exponent 1/8, not 1/5)
        if eighth:
            e = dop853_error(K, h, y, ynew, rtol, atol)
        else:
            e = error_norm(err, y, ynew, rtol, atol)
        expo = -0.125 if eighth else -0.2
        if e > 1.0:
            rejected += 1
            h *= max(0.2, 0.9 * math.exp(expo * math.log(e)))
            just_rejected = True
            continue
        have_q = False
        # --- switching events of the switch-law contacts
        th_ev, j_ev = 2.0, -1
        for j in range(nc):
            if mode[j] == 0:
                continue
            kind = EV_STICK if mode[j] == 2 else EV_SLIP
            if kind == EV_SLIP:
                ga = light_event(A, j, kind, y, mode, secn, secc)
                gb = light_event(A, j, kind, ynew, mode, secn, secc)
            else:
                ga = contact_event(A, j, kind, y, mode, secn, secc, acc, R, gain)
                gb = contact_event(A, j, kind, ynew, mode, secn, secc, acc, R, gain)
            if kind == EV_SLIP and fresh[j]:
                if gb > 0.0:
                    fresh[j] = False
                continue
            hit = (ga > 0.0 and gb <= 0.0) if kind == EV_SLIP else (ga >= 0.0 and gb < 0.0)
            if hit:
                if not have_q:
                    n_rhs += _interpolant(rodas, eighth, MiK, MiC, a0, MiBN, W, vd, law,
                                          coef, K, y, ynew, h, Q, ytmp, F, R)
                    have_q = True
                th = _root(A, j, kind, y, Q, h, mode, secn, secc, 0.0, ga, 1.0, gb,
                           ytmp, acc, R, gain)
                if th < th_ev:
                    th_ev, j_ev = th, j
        th_end = th_ev if j_ev >= 0 else 1.0
        t_hi = t + th_end * h
        # --- recorded events: smooth-law stick thresholds (+ contact 0 bookkeeping), section
        if th_end < 1.0:
            dense(y, Q, h, th_end, yend)
        else:
            for i in range(n2):
                yend[i] = ynew[i]
        for j in range(nc + 1):
            is_sec = j == nc
            if is_sec and not use_sec:
                continue
            if not is_sec and mode[j] != 0:
                continue
            kind = EV_SECTION if is_sec else EV_SMOOTH
            ga = light_event(A, j, kind, y, mode, secn, secc)
            gb = light_event(A, j, kind, yend, mode, secn, secc)
            if (ga > 0.0) == (gb > 0.0) or ga == 0.0:
                continue
            up = gb > 0.0
            if is_sec and secdir != 0 and up != (secdir > 0):
                continue
            if not have_q:
                n_rhs += _interpolant(rodas, eighth, MiK, MiC, a0, MiBN, W, vd, law, coef, K, y,
                                        ynew, h, Q, ytmp, F, R)
                have_q = True
            th = _root(A, j, kind, y, Q, h, mode, secn, secc, 0.0, ga, th_end, gb,
                       ytmp, acc, R, gain)
            t_x = t + th * h
            if is_sec:
                if t_x >= t_record:
                    if n_sec < nsec_cap:
                        sec[n_sec, 0] = t_x
                        dense(y, Q, h, th, sec[n_sec, 1:])
                    n_sec += 1
            else:
                onset = not up
                flag[j] = onset
                n_ev = _transition(ev, n_ev, ne_cap, feat, t_x, j, onset, t_record)
                if j == 0:
                    stuck_since = _stick_time(feat, stuck_since, t_x, onset, t_record)
        # --- outputs on the dense output of this step
        t_out = k_out * dt_out  # the next output time (k / fs to within one rounding)
        if k_out < ns_out and t_out <= t_hi + 1e-12 * t_hi:
            if not have_q:
                n_rhs += _interpolant(rodas, eighth, MiK, MiC, a0, MiBN, W, vd, law, coef, K,
                                      y, ynew, h, Q, ytmp, F, R)
                have_q = True
            inv_h = 1.0 / h
            while k_out < ns_out and t_out <= t_hi + 1e-12 * t_hi:
                dense(y, Q, h, (t_out - t) * inv_h, ytmp)
                k_out = _emit_on(MiK, MiC, a0, MiB, W, vd, N, law, coef, thr, ytmp, mode,
                                 k_out, out_y, out_a, out_r, out_s, acc, R, gain)
                t_out = k_out * dt_out
        if j_ev >= 0:
            slope_at_y = False
            # redo the step exactly up to the event, then switch the contact's mode
            dopri_step(A, y, f0, th_ev * h, mode, K, ynew, err, f1, acc, R, gain)
            n_rhs += 6
            t = t_hi
            for i in range(n2):
                y[i] = ynew[i]
            was_stuck = mode[j_ev] == 2
            if was_stuck:
                forces(A, y, mode, acc, R, gain)
                mode[j_ev] = 1 if R[j_ev] > 0.0 else -1
                fresh[j_ev] = True
            else:
                project_stuck(A, y, j_ev)
                mode[j_ev] = 2
            settle_modes(A, y, mode, fresh, acc, R, gain, False)
            onset = mode[j_ev] == 2
            if onset != was_stuck:
                n_ev = _transition(ev, n_ev, ne_cap, feat, t, j_ev, onset, t_record)
                if j_ev == 0:
                    stuck_since = _stick_time(feat, stuck_since, t, onset, t_record)
            forces(A, y, mode, acc, R, gain)
            _slope(y, acc, f0)
            n_rhs += 1
        else:
            t = t_hi
            for i in range(n2):
                y[i] = ynew[i]
                f0[i] = f1[i]
            slope_at_y = rodas  # a Rodas5P step evaluated the slopes at its end
            if rodas:
                stiff_steps += 1
                for j in range(nc):
                    S[j] = S1[j]
            if auto:  # method switch on the accepted step of size h
                if rodas:
                    rho = spectral_radius_step(MiK, MiC, MiBN, W, S, p_iter, Jp)
                    n_calm = n_calm + 1 if h * rho < CALM_HR * reach else 0
                    if n_calm >= CALM_STEPS:
                        rodas, n_calm, n_stiff = False, 0, 0
                else:
                    n_explicit -= 1
                    if n_explicit <= 0:
                        # Hairer's test, and the Jacobian's radius: Hairer's test misses
                        # stiffness at round-off level (tight atol)
                        contact_slopes(W, vd, law, coef, y, S)
                        slope_at_y = True
                        hr = h * spectral_radius_step(MiK, MiC, MiBN, W, S, p_iter, Jp)
                        if not eighth:  # Hairer's test is written for DOPRI5's stages
                            hr = max(hr, stiffness_ratio(K))
                        calm = hr < 0.25 * STIFF_HR * reach
                        check_gap = min(2 * check_gap, MAX_CHECK_GAP) if calm else CHECK_EVERY
                        n_explicit = check_gap
                        if hr > STIFF_HR * reach:
                            n_stiff, n_steady = n_stiff + 1, 0
                        else:
                            n_steady += 1
                            if n_steady >= STEADY_CHECKS:
                                n_stiff = 0
                        if n_stiff >= STIFF_CHECKS:
                            rodas, n_calm, n_stiff = True, 0, 0
            # no growth right after a rejection (Hairer & Wanner's DOPRI5)
            fac = min(10.0, 0.9 * math.exp(expo * math.log(e))) if e > 0.0 else 10.0
            h *= min(fac, 1.0) if just_rejected else fac
            just_rejected = False
        if t >= t_record and nc > 0:
            vr = rel_vel_on(W, vd, y, 0)
            feat[F_VMIN] = min(feat[F_VMIN], vr)
            feat[F_VMAX] = max(feat[F_VMAX], vr)
    while k_out < ns_out and status == STATUS_OK:  # rounding at the very end
        k_out = _emit(A, y, mode, k_out, out_y, out_a, out_r, out_s, acc, R, gain)
    if nc > 0 and not math.isnan(stuck_since):
        feat[F_STICK_TIME] += t - max(stuck_since, t_record)
    feat[F_RECORDED] = max(t - t_record, 0.0)
    feat[F_STEPS], feat[F_REJECTED], feat[F_RHS] = steps, rejected, n_rhs
    feat[F_STATUS], feat[F_TRANSITIONS], feat[F_SECTIONS] = status, n_ev, n_sec
    feat[F_STIFF_STEPS] = stiff_steps
    return k_out


@numba.njit(cache=True, error_model="numpy", inline="always")
def _slope(y, acc, f):
    """``f = [q', q'']`` from the state and the accelerations (a loop: a slice assignment
    checks for overlap and may allocate a copy)."""
    n = acc.size
    for i in range(n):
        f[i] = y[n + i]
        f[n + i] = acc[i]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _interpolant(rodas, eighth, MiK, MiC, a0, MiBN, W, vd, law, coef, K, y, ynew, h, Q, ytmp,
                 F, R):
    """Dense-output coefficients ``Q`` of the last step of whichever method took it.

    Returns the number of right-hand-side evaluations this took (DOP853's three extra
    stages; none for the others).
    """
    if rodas:
        rodas_interpolant(K, y, ynew, h, Q)
        return 0
    if eighth:
        dop853_interpolant(MiK, MiC, a0, MiBN, W, vd, law, coef, K, y, ynew, h, Q, ytmp, F, R)
        return STAGES_DENSE - DOP853_STAGES - 1
    interpolant(K, Q)
    return 0


@numba.njit(cache=True, error_model="numpy")
def _emit(A, y, mode, k, out_y, out_a, out_r, out_s, acc, R, gain):
    """Store state, accelerations, forces and stick flags at output ``k``; return ``k + 1``."""
    return _emit_on(A.MiK, A.MiC, A.a0, A.MiB, A.W, A.vd, A.N, A.law, A.coef, A.thr, y, mode,
                    k, out_y, out_a, out_r, out_s, acc, R, gain)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _emit_on(MiK, MiC, a0, MiB, W, vd, N, law, coef, thr, y, mode, k, out_y, out_a, out_r,
             out_s, acc, R, gain):
    """:func:`_emit` on the model's arrays bound once by the caller (inlined in the loop).

    With ``out_a`` of no rows (a trajectory: states and stick flags only) the
    accelerations and forces are not evaluated. Row copies are loops (a slice assignment
    costs more than the forces themselves).
    """
    n = acc.size
    full = out_a.shape[0] > 0
    if full:
        accel_on(MiK, MiC, a0, MiB, W, vd, N, law, coef, y, mode, acc, R, gain)
        for i in range(n):
            out_a[k, i] = acc[i]
    for i in range(y.size):
        out_y[k, i] = y[i]
    for j in range(R.size):
        if full:
            out_r[k, j] = R[j]
        if mode[j] == 2:
            out_s[k, j] = 1
        elif mode[j] == 0:
            out_s[k, j] = 1 if abs(rel_vel_on(W, vd, y, j)) < thr[j] else 0
        else:
            out_s[k, j] = 0
    return k + 1


@numba.njit(cache=True, error_model="numpy")
def _transition(ev, n_ev, cap, feat, t, j, onset, t_record):
    if n_ev < cap:
        ev[n_ev, 0], ev[n_ev, 1], ev[n_ev, 2] = t, j, 1.0 if onset else -1.0
    if j == 0 and onset and t >= t_record:
        feat[F_ONSETS] += 1
        if math.isnan(feat[F_FIRST_ONSET]):
            feat[F_FIRST_ONSET] = t
        feat[F_LAST_ONSET] = t
    return n_ev + 1


@numba.njit(cache=True, error_model="numpy")
def _stick_time(feat, stuck_since, t, onset, t_record):
    if onset:
        return t
    if not math.isnan(stuck_since) and t > t_record:
        feat[F_STICK_TIME] += t - max(stuck_since, t_record)
    return np.nan
