"""The engine's entry point: :func:`run` one integration of a model.

``run(arrays, y0, t_end=, fs=, method=, tolerances=, outputs=, section=)`` allocates the
outputs, calls the integration loop (:func:`groanlab.engine.loop.integrate`) and checks
its status; every caller (``simulate``, ``trajectory``, ensembles, section runs) goes
through it. The loop is one source compiled in two forms: with the model's sizes as
run-time integers, one kernel for every model shape (compiled once, cached on disk), and
with the sizes as tuples, one kernel per shape whose loops have constant trip counts
(:func:`sizes_of`), for ensembles and sweeps (``specialised=True``), where the speed
repays a compile per shape.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from groanlab.engine import precompile
from groanlab.engine.arrays import ModelArrays
from groanlab.engine.loop import Out, Plane, Settings, integrate
from groanlab.engine.stack import MAX_ELEMENTS
from groanlab.engine.work import (  # noqa: F401  (the kernel's codes, re-exported)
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
    METHOD_DOPRI,
    METHOD_RODAS,
    N_FEATURES,
    STATUS_MAX_STEPS,
    STATUS_OK,
    STATUS_STEP_UNDERFLOW,
)
from groanlab.errors import GroanlabError, ParameterError

#: Method names (``method=``) -> kernel codes.
METHOD_CODES = {"auto": METHOD_AUTO, "dopri5": METHOD_DOPRI, "rodas5p": METHOD_RODAS,
                "dop853": METHOD_DOP853}
#: Default tolerances (relative; absolute in SI state units) and step budget.
RTOL, ATOL = 1e-8, 1e-12
MAX_STEPS = 50_000_000
#: Runs of one ensemble or sweep from which they take the shape-specialised kernel.
SPECIALISE_FROM = 16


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



#: Outputs below this size (bytes) that fail to allocate mean the process is out of
#: memory (a MemoryError for the caller's handler to name the limit), not a run too long.
LARGE_OUTPUT_BYTES = 256 * 2**20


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
        Run the kernel compiled for this model shape (:func:`sizes_of`; compiled once per
        shape and cached): for ensembles and sweeps, where its speed repays the compile.
        Runs of a shape a sweep registered (:func:`for_sweep`) take it anyway.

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
    n2, nc = y0.size, arrays.W.shape[0]
    specialised = specialised or (n2, nc) in _SPECIALISED_SHAPES
    args = arguments(arrays, y0, t_end=t_end, fs=fs, method=method, tolerances=tolerances,
                     outputs=outputs, section=section, specialised=specialised)
    written = _call(args, (n2, nc) if specialised else None)
    out = args[3]
    feat = out.feat
    _check_status(feat, name, tolerances.max_steps)
    if written < out.y.shape[0]:  # cannot happen for a run that ended well; never hand out garbage
        raise GroanlabError(f"simulation of model {name!r} wrote {written} of "
                            f"{out.y.shape[0]} samples")
    n_ev = min(int(feat[F_TRANSITIONS]), out.ev.shape[0])
    n_sec = min(int(feat[F_SECTIONS]), out.sec.shape[0])
    return KernelResult(out.y, out.a, out.r, out.s, out.ev[:n_ev], out.sec[:n_sec], feat, method,
                        y0)


def arguments(arrays: ModelArrays, y0: np.ndarray, *, t_end: float, fs: float, method: str,
              tolerances: Tolerances, outputs: Outputs, section: Hyperplane | None = None,
              specialised: bool = False) -> tuple:
    """The arguments of :func:`~groanlab.engine.loop.integrate` for one run of :func:`run`
    (the same parameters): ``(arrays, y0, Settings, Out, Plane, sizes)``, the outputs
    allocated.

    Raises
    ------
    ParameterError
        If the outputs do not fit in memory, or the model is too large.
    """
    n2 = y0.size
    nc = arrays.W.shape[0]
    ns, rows = int(outputs.samples), int(outputs.samples) if outputs.full else 0
    try:
        out_y, out_s = np.empty((ns, n2)), np.empty((ns, nc), dtype=np.int8)
        out_a, out_r = np.empty((rows, n2 // 2)), np.empty((rows, nc))
    except (MemoryError, ValueError) as exc:  # ValueError: larger than numpy can address
        wanted = ns * (8 * n2 + nc) + rows * 8 * (n2 // 2 + nc)
        if isinstance(exc, MemoryError) and wanted < LARGE_OUTPUT_BYTES:
            raise  # a small run: the process itself is out of memory, not this run too big
        raise ParameterError(f"duration = {t_end:g} s at fs = {fs:g} Hz is {ns:,} samples: "
                             "too many to hold in memory (shorten the run or lower fs)") from None
    ev = np.empty((int(outputs.transitions), 3))
    sec = np.empty((int(outputs.section_points), n2 + 1))
    plane = section or Hyperplane(np.zeros(n2), 0.0, 0)
    tol = tolerances
    st = Settings(float(t_end), float(fs), float(tol.rtol), float(tol.atol), float(tol.h_max),
                  int(tol.max_steps), METHOD_CODES[method], float(outputs.t_record))
    return (arrays, np.ascontiguousarray(y0, dtype=np.float64), st,
            Out(out_y, out_a, out_r, out_s, ev, sec, np.empty(N_FEATURES)),
            Plane(np.ascontiguousarray(plane.normal, dtype=np.float64), float(plane.offset),
                  int(plane.direction)),
            sizes_of(n2, nc, specialised=specialised))


#: Model shapes (2n, nc) whose runs take the shape-specialised kernel, with the number of
#: sweeps (:class:`SweepJob` calls) running them in this process.
_SPECIALISED_SHAPES: dict[tuple[int, int], int] = {}
_SHAPES_LOCK = threading.Lock()


@dataclass(frozen=True)
class SweepJob:
    """``fn`` with every engine run of the model shape ``shape`` (2n, nc) on the kernel
    compiled for that shape: a sweep's per-value job (:func:`for_sweep`; picklable when
    ``fn`` is, so it serves worker processes too)."""

    fn: Callable[..., Any]
    shape: tuple[int, int]

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        with _SHAPES_LOCK:
            _SPECIALISED_SHAPES[self.shape] = _SPECIALISED_SHAPES.get(self.shape, 0) + 1
        try:
            return self.fn(*args, **kwargs)
        finally:
            with _SHAPES_LOCK:
                left = _SPECIALISED_SHAPES.pop(self.shape) - 1
                if left:
                    _SPECIALISED_SHAPES[self.shape] = left


def for_sweep(fn: Callable[..., Any], arrays: ModelArrays, runs: int) -> Callable[..., Any]:
    """``fn``, a sweep's job of ``runs`` runs of one model shape, on the kernel compiled
    for that shape when there are at least :data:`SPECIALISE_FROM` runs.

    The kernel is compiled (or loaded from the cache) here, when the sweep starts, so
    worker processes forked afterwards find it compiled. With fewer runs ``fn`` itself
    (the kernel for every shape: a compile would not repay).

    Parameters
    ----------
    fn : callable
        One run of the sweep (it calls the engine, e.g. ``trajectory`` or ``section_run``).
    arrays : ModelArrays
        The sweep's model (any of its values: they share the shape).
    runs : int
        Number of values.
    """
    if runs < SPECIALISE_FROM:
        return fn
    prepare_specialised(arrays)
    return SweepJob(fn, _shape(arrays))


def _shape(arrays: ModelArrays) -> tuple[int, int]:
    """(2n, nc) of a model."""
    return 2 * arrays.Mi.shape[0], arrays.W.shape[0]


def prepare_specialised(arrays: ModelArrays) -> None:
    """Compile (or load from the cache) the kernel of the shape of ``arrays``: a run of no
    time (methods and outputs are run-time switches of the one kernel)."""
    shape = _shape(arrays)
    if shape not in _ENTRY:
        run(arrays, np.zeros(shape[0]), t_end=1e-9, fs=1.0, method="dopri5",
            tolerances=Tolerances(), outputs=Outputs(), specialised=True)


#: Compiled entry points of the loop per sizes form (None: the one for every shape).
_ENTRY: dict[tuple[int, int] | None, Any] = {}


def _call(args: tuple, key: tuple[int, int] | None) -> int:
    """Call :func:`~groanlab.engine.loop.integrate` on ``args``, the compiled entry point
    directly once one is known for ``key``: the arguments' types are fixed by :func:`run`
    (bundles of C-contiguous arrays), and numba's dispatch would type every field of the
    bundles again on each call, which takes as long as a small model's run."""
    entry = _ENTRY.get(key)
    if entry is not None:
        return entry(*args)
    signature = tuple(integrate.typeof_pyval(a) for a in args)
    helper = precompile.start(signature)  # a second core compiles cold paths meanwhile
    try:
        written = integrate(*args)
    finally:
        precompile.stop(helper)
    compiled = integrate.overloads.get(signature)
    if compiled is not None:
        _ENTRY[key] = compiled.entry_point
    return written


def _check_status(feat: np.ndarray, name: str, max_steps: int) -> None:
    status = int(feat[F_STATUS])
    if status != STATUS_OK:
        why = "step size underflow" if status == STATUS_STEP_UNDERFLOW else \
            f"more than {max_steps} steps"
        raise GroanlabError(f"simulation of model {name!r} failed: {why} "
                            "(check the parameters, or loosen rtol/atol)")


def sizes_of(n2: int, nc: int, *, specialised: bool = False) -> tuple:
    """The ``sizes`` argument of :func:`~groanlab.engine.loop.integrate` for 2n states and
    nc contacts: ``(2n, n, nc)`` as integers, or (``specialised``) as tuples of those
    lengths, whose lengths are compile-time constants of a kernel compiled (and cached)
    per shape, so that every loop over states and contacts has a constant trip count.

    Raises
    ------
    ParameterError
        If the model is too large for the work arrays on the stack.
    """
    n2, nc = int(n2), int(nc)
    n = n2 // 2
    if max(n * n, nc * n) > MAX_ELEMENTS:
        raise ParameterError(f"a model with {n} degrees of freedom and {nc} contacts is too "
                             f"large for the engine (at most {math.isqrt(MAX_ELEMENTS)} "
                             "degrees of freedom: its work arrays are on the stack)")
    if specialised:
        return (0,) * n2, (0,) * n, (0,) * nc
    return n2, n, nc
