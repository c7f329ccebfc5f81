"""The kernel's codes and work arrays: feature and counter indices, methods, statuses.

The integration loop (:mod:`groanlab.engine.loop`) keeps its state in a :class:`Work`
bundle of stack arrays (:func:`work_arrays`), its counters and switches in one integer
array indexed by the ``C_*`` names, and writes its results to the feature vector indexed
by the ``F_*`` names.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from groanlab._util import kernel_cache
from groanlab.engine.dop853 import DENSE_TERMS, STAGES_DENSE
from groanlab.engine.rodas import STAGES as RODAS_STAGES
from groanlab.engine.stack import stack_array

kernel_cache.install()  # before the cache=True kernels below

#: Indices of the feature vector (features of contact 0, run statistics).
F_STICK_TIME, F_RECORDED, F_ONSETS, F_FIRST_ONSET, F_LAST_ONSET, F_VMIN, F_VMAX = range(7)
F_STEPS, F_REJECTED, F_RHS, F_STATUS, F_TRANSITIONS, F_SECTIONS, F_STIFF_STEPS = range(7, 14)
N_FEATURES = 14
STATUS_OK, STATUS_STEP_UNDERFLOW, STATUS_MAX_STEPS = 0, 1, 2
#: Integration methods (the kernel's ``method``).
METHOD_DOPRI, METHOD_RODAS, METHOD_AUTO, METHOD_DOP853 = 0, 1, 2, 3
#: Indices of the loop's counters: steps, rejected steps, right-hand-side evaluations,
#: Rodas5P steps, transitions, section crossings, output samples written.
C_STEPS, C_REJECTED, C_RHS, C_STIFF_STEPS, C_TRANSITIONS, C_SECTIONS, C_OUT = range(7)
#: ... and of its switches: Rodas5P takes the next step; ``S`` holds the slopes at ``y``;
#: the method switch's tallies (stiff checks, steady checks, calm Rodas5P steps, explicit
#: steps to the next check, the gap between checks).
C_RODAS, C_SLOPE_AT_Y, C_N_STIFF, C_N_STEADY, C_N_CALM, C_N_EXPLICIT, C_CHECK_GAP = range(7, 14)
N_COUNTERS = 14


class Work(NamedTuple):
    """The loop's work arrays (on the kernel's stack; 2n states, n DOF, nc contacts).

    States (2n): ``y`` the current state, ``ynew`` the step's end, ``err`` its error
    estimate, ``ytmp`` scratch, ``yend`` the state where the step ends (an event), ``f0``
    and ``f1`` the slopes at ``y`` and ``ynew``, ``p`` and ``Jp`` the power iteration of
    the stiffness test. Stages: ``K`` (16, 2n), ``F`` (8, 2n), ``Q`` (2n, 7) the dense
    output. DOF (n): ``G`` (n, n) Rodas5P's LU with pivots ``piv``, ``acc``
    accelerations, ``bv`` a solve's right-hand side. Contacts (nc): ``R`` forces (or
    coefficients on the smooth path), ``gain`` (nc, n) stick gains, ``S`` and ``S1`` the
    laws' slopes at ``y`` and ``ynew``, ``mode``, ``fresh`` (slip just began), ``flag``
    (stuck). ``cnt`` (``N_COUNTERS``, int64) the counters and switches (``C_*``).
    """

    y: np.ndarray
    ynew: np.ndarray
    err: np.ndarray
    ytmp: np.ndarray
    yend: np.ndarray
    f0: np.ndarray
    f1: np.ndarray
    p: np.ndarray
    Jp: np.ndarray
    K: np.ndarray
    F: np.ndarray
    Q: np.ndarray
    G: np.ndarray
    piv: np.ndarray
    acc: np.ndarray
    bv: np.ndarray
    R: np.ndarray
    gain: np.ndarray
    S: np.ndarray
    S1: np.ndarray
    mode: np.ndarray
    fresh: np.ndarray
    flag: np.ndarray
    cnt: np.ndarray


@numba.njit(cache=True, error_model="numpy", inline="always")
def _vector(size, dtype):
    return stack_array(1, size, dtype)[0]


@numba.njit(cache=True, error_model="numpy", inline="always")
def work_arrays(sizes):
    """The :class:`Work` arrays on the caller's stack (inlined: its frame), zero-filled.

    ``sizes = (s2, s1, c)``: 2n, n and nc, each a tuple of that length (a kernel
    specialised for the shape) or an integer (one kernel for every shape).
    """
    s2, s1, c = sizes
    f8 = np.float64
    return Work(_vector(s2, f8), _vector(s2, f8), _vector(s2, f8), _vector(s2, f8),
                _vector(s2, f8), _vector(s2, f8), _vector(s2, f8), _vector(s2, f8),
                _vector(s2, f8), stack_array(STAGES_DENSE, s2, f8),
                stack_array(RODAS_STAGES, s2, f8), stack_array(s2, DENSE_TERMS, f8),
                stack_array(s1, s1, f8), _vector(s1, np.int64), _vector(s1, f8),
                _vector(s1, f8), _vector(c, f8), stack_array(c, s1, f8), _vector(c, f8),
                _vector(c, f8), _vector(c, np.int64), _vector(c, np.bool_),
                _vector(c, np.bool_), stack_array(1, N_COUNTERS, np.int64)[0])


def work_type():
    """The numba type of :class:`Work` as :func:`work_arrays` makes it for run-time sizes
    (the type the loop passes to the functions it calls; typed, never run)."""

    @numba.njit
    def typed(n2, n, nc):
        return work_arrays((n2, n, nc))

    sig = (numba.types.int64,) * 3
    typed.compile(sig)
    return typed.overloads[sig].signature.return_type
