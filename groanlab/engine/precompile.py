"""Compile the loop's cold paths in a second process while this one compiles the loop.

The shape-generic kernel (:func:`groanlab.engine.loop.integrate`) compiles on its first
use and is loaded from numba's on-disk cache afterwards. Its cold paths (the Rodas5P and
DOP853 steps, the switch-law step, events, start and finish) are functions of their own,
compiled and cached one by one, with the same argument types for every model shape. So
while this process compiles the loop, a second one can compile them: when the loop's
compile reaches one that the other has finished, numba loads it from the cache.
:func:`start` launches that process (:data:`COMMAND`, which runs :func:`main`) when the
loop is not in the cache and the machine has a second core; it compiles one share of the
cold paths (:data:`SECOND`) while this process's compile of the loop compiles the others,
then finds that share in the cache; :func:`stop` ends it (after the function it is
compiling) once the loop is compiled. Nothing depends on it:
if it fails or is slow, the loop's compile compiles what is missing itself.
``GROANLAB_PRECOMPILE=0`` turns it off.

A command that knows it will run the kernel after some other work (``groanlab demo``
reads and analyses recordings first) calls :func:`warm_up` at its start: a process
(:data:`WARM_COMMAND`, :func:`warm`) then compiles the whole loop into the cache, with
its own second process for the cold paths, and the first :func:`start` of this process
waits for it instead of compiling the loop itself. (This module imports no numba itself,
so it is no kernel source: editing it leaves the kernel cache valid.)
"""

from __future__ import annotations

import atexit
import contextlib
import multiprocessing
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

#: Environment variable: "0" starts no second process.
SWITCH = "GROANLAB_PRECOMPILE"
#: What the second process runs (``python -c``; not ``-m``, which would import this
#: module twice: the engine's package imports it).
COMMAND = "from groanlab.engine.precompile import main; raise SystemExit(main())"
#: What the warm-up process runs (:func:`warm`).
WARM_COMMAND = "from groanlab.engine.precompile import warm; raise SystemExit(warm())"
#: The warm-up process of :func:`warm_up`, while it may still be compiling.
_WARMING: list[subprocess.Popen] = []


#: The cold paths the second process compiles, in this order: the order in which the
#: loop's compile meets them after ``_start`` (the longest, with the stick gains and the
#: settling of modes), which it compiles itself meanwhile, as it does ``_dop853_attempt``
#: and ``switch_step`` (the shares' CPU times are about equal).
SECOND = ("_rodas_attempt", "_dop853_dense", "_root", "_apply_event", "_stiffness_check",
          "_finish")


def _tiny_run_arguments() -> tuple:
    """:func:`groanlab.engine.kernel.arguments` of a run of no time of ``minimal-1dof``:
    its loop signature is the shape-generic kernel's, that of every model."""
    from groanlab.engine import kernel
    from groanlab.engine.arrays import model_arrays
    from groanlab.models.presets import preset

    return kernel.arguments(model_arrays(preset("minimal-1dof")), np.zeros(2), t_end=1.0,
                            fs=1.0, method="auto", tolerances=kernel.Tolerances(),
                            outputs=kernel.Outputs())


def cold_paths() -> dict[str, tuple[Any, tuple]]:
    """Each cold path of the shape-generic loop: name -> ``(function, argument types)``,
    the types those the loop calls it with."""
    from groanlab.engine import dopri, loop
    from groanlab.engine.work import work_type

    typeof = loop.integrate.typeof_pyval
    A, y0, st, out, plane = (typeof(a) for a in _tiny_run_arguments()[:5])
    w = work_type()
    plan = typeof(loop.Plan(True, True, True, 1.0, True))
    f8, i8 = typeof(0.0), typeof(np.int64(0))
    signatures = {
        "_start": (loop._start, (A, y0, st, out, plane, w)),
        "_dop853_attempt": (loop._dop853_attempt, (A, w, f8, f8, f8)),
        "switch_step": (dopri.switch_step, (A, w, f8)),
        "_rodas_attempt": (loop._rodas_attempt, (A, w, f8, f8, f8)),
        "_dop853_dense": (loop._dop853_dense, (A, w, f8)),
        "_root": (loop._root, (A, w, plane, i8, i8, f8, f8, f8, f8, f8)),
        "_apply_event": (loop._apply_event, (A, w, out, f8, i8, f8, f8, f8)),
        "_stiffness_check": (loop._stiffness_check, (A, w, plan, f8)),
        "_finish": (loop._finish, (A, w, out, f8, f8, f8, i8)),
    }
    return signatures


def compile_share(names: tuple[str, ...], asked_to_stop: list | None = None) -> None:
    """Compile (or load from the cache) the cold paths ``names``, in that order; stop
    before the next one once ``asked_to_stop`` is not empty."""
    paths = cold_paths()
    for name in names:
        if asked_to_stop:
            return
        fn, sig = paths[name]
        fn.compile(sig)


def loop_is_cached(signature: tuple) -> bool:
    """Whether numba's on-disk cache holds the loop compiled for ``signature`` (argument
    types); True where that cannot be told (then nothing is started)."""
    from groanlab.engine.loop import integrate

    try:
        cache = integrate._cache
        key = cache._index_key(signature, integrate.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # numba's cache internals: any change, and nothing is started
        return True


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _worth_starting(signature: tuple) -> bool:
    """The loop not yet compiled for ``signature`` in this process nor in the cache, a
    second core, not turned off, and this process not itself a worker of a pool (whose
    workers would each start one and compile the same share side by side)."""
    from groanlab.engine.loop import integrate

    return not (os.environ.get(SWITCH) == "0" or _cores() < 2
                or multiprocessing.parent_process() is not None
                or signature in integrate.overloads or loop_is_cached(signature))


def _launch(command: str) -> subprocess.Popen | None:
    """``python -c command`` on this groanlab, silent; stopped at exit (:func:`stop`)."""
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])  # this groanlab, not another
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    try:
        process = subprocess.Popen([sys.executable, "-c", command], env=env,
                                   stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL)
    except OSError:
        return None
    atexit.register(stop, process)
    return process


def start(signature: tuple) -> subprocess.Popen | None:
    """The second process, if it is worth starting for the loop's ``signature``
    (:func:`_worth_starting`), after waiting for a warm-up (:func:`warm_up`) under way."""
    while _WARMING:
        _WARMING.pop().wait()
    return _launch(COMMAND) if _worth_starting(signature) else None


def warm_up() -> subprocess.Popen | None:
    """Start compiling the shape-generic loop into the cache in another process now, if it
    is worth it (as for :func:`start`), so that this process's first run finds it there
    (:func:`start` waits for it). Returns the process, or ``None``."""
    from groanlab.engine.loop import integrate

    signature = tuple(integrate.typeof_pyval(a) for a in _tiny_run_arguments())
    if _WARMING or not _worth_starting(signature):
        return None
    process = _launch(WARM_COMMAND)
    if process is not None:
        _WARMING.append(process)
    return process


def stop(helper: subprocess.Popen | None) -> None:
    """Ask the second process to end after the function it is compiling (its cache files
    are written whole); does not wait for it."""
    if helper is not None and helper.poll() is None:
        with contextlib.suppress(OSError):
            helper.send_signal(signal.SIGTERM)


def warm() -> int:
    """The warm-up process: one run of no time on the shape-generic kernel (compiled into
    the cache, with a second process for the cold paths as any first run)."""
    from groanlab.engine import kernel
    from groanlab.engine.arrays import model_arrays
    from groanlab.models.presets import preset

    kernel.run(model_arrays(preset("minimal-1dof")), np.zeros(2), t_end=1e-9, fs=1.0,
               method="auto", tolerances=kernel.Tolerances(), outputs=kernel.Outputs())
    return 0


def main() -> int:
    """Compile the :data:`SECOND` share into the cache, until asked to stop (SIGTERM)."""
    asked: list[bool] = []
    signal.signal(signal.SIGTERM, lambda *_: asked.append(True))
    compile_share(SECOND, asked)
    return 0

