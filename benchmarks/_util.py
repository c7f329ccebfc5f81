"""Tiny shared helpers for the benchmarks: wall time, peak memory, a side-by-side report.

Every benchmark runs groanlab and its baseline in one process, side by side, and prints
the ratio (docs/design.md, "Habits": speed is measured here, never asserted in a timed
test)::

    from _util import peak_memory, report, timed

    ours_s, rec = timed(lambda: groanlab.read(path), repeat=3)
    base_s, df = timed(lambda: pandas.read_csv(path), repeat=3)
    report("read 300 MB CSV", ours_s, base_s, ours_bytes=peak_memory(...), ...)
"""

from __future__ import annotations

import gc
import time
import tracemalloc
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


def timed(fn: Callable[[], T], *, repeat: int = 3, warmup: int = 0,
          clock: Callable[[], float] = time.perf_counter) -> tuple[float, T]:
    """Best wall time of ``repeat`` calls of ``fn`` (s) and the result of the last call.

    Parameters
    ----------
    fn : callable
        Called with no arguments.
    repeat : int
        Number of timed calls; the minimum is returned (least disturbed by other load).
    warmup : int
        Untimed calls first (numba compilation, file cache).
    clock : callable
        The clock (s): wall time by default; ``time.process_time`` for the CPU time of
        this process, less disturbed by other load on a shared machine.
    """
    if repeat < 1:
        raise ValueError("repeat must be >= 1")
    for _ in range(warmup):
        fn()
    best = float("inf")
    result: Any = None
    for _ in range(repeat):
        gc.collect()
        start = clock()
        result = fn()
        best = min(best, clock() - start)
    return best, result


def per_call(fn: Callable[[], T], *, repeat: int = 5, block_s: float = 0.02,
             clock: Callable[[], float] = time.perf_counter) -> tuple[float, T]:
    """Best time per call of ``fn`` (s) in blocks of consecutive calls, and a result.

    As :mod:`timeit`'s autorange: each block runs ``fn`` enough times in a row to last
    about ``block_s`` (at least once), after a ``gc.collect()``; the best of ``repeat``
    blocks, divided by the calls per block. For calls of a millisecond or less, which a
    ``gc.collect()`` before every call would time with caches it had just evicted (the
    state of a loop of runs -- a fit, a sweep -- is the steady one). Slow calls (one per
    block) are timed as :func:`timed` does.
    """
    first, result = timed(fn, repeat=1, clock=clock)
    calls = max(1, int(block_s / max(first, 1e-9)))
    best = first if calls == 1 else float("inf")
    for _ in range(repeat):
        gc.collect()
        start = clock()
        for _ in range(calls):
            result = fn()
        best = min(best, (clock() - start) / calls)
    return best, result


def side_by_side(ours: Callable[[], T], base: Callable[[], Any], *, repeat: int = 3
                 ) -> tuple[float, float, T]:
    """Best wall times (s) of ``ours`` and ``base``, run alternately, and ours' result.

    Alternating (ours, base, ours, base ...) exposes both to the same background load,
    which on a shared machine changes more between consecutive blocks of runs than
    between neighbouring runs.
    """
    if repeat < 1:
        raise ValueError("repeat must be >= 1")
    best_ours = best_base = float("inf")
    result: Any = None
    for _ in range(repeat):
        seconds, result = timed(ours, repeat=1)
        best_ours = min(best_ours, seconds)
        seconds, _ = timed(base, repeat=1)
        best_base = min(best_base, seconds)
    return best_ours, best_base, result


def peak_memory(fn: Callable[[], Any]) -> int:
    """Peak memory allocated through Python's allocators while ``fn()`` runs (bytes).

    Uses :mod:`tracemalloc`, which sees allocations made through Python's allocators
    and numpy's array buffers (numpy reports them to tracemalloc). It does **not** see
    pyarrow's memory pool (jemalloc/mimalloc): for code that uses pyarrow, measure with
    :func:`peak_rss` in a fresh process. The result is discarded before returning so it
    does not count against the next measurement.
    """
    gc.collect()
    already = tracemalloc.is_tracing()
    if not already:
        tracemalloc.start()
    tracemalloc.reset_peak()
    base, _ = tracemalloc.get_traced_memory()
    try:
        result = fn()
        _, peak = tracemalloc.get_traced_memory()
        del result
    finally:
        if not already:
            tracemalloc.stop()
    return max(0, peak - base)


def peak_rss(code: str, *, setup: str = "") -> tuple[int, int]:
    """Peak resident memory (bytes) of a fresh Python running ``setup`` then ``code``.

    Every allocator counts (numpy, pandas, pyarrow's pool, C libraries). Read from
    ``VmHWM`` in ``/proc/self/status`` on Linux (else ``ru_maxrss``).

    Returns
    -------
    after_setup, after_code : int
        ``ru_maxrss`` after ``setup`` (imports, the interpreter) and after ``code``; the
        difference is what ``code`` added at its peak.
    """
    import subprocess
    import sys
    import textwrap

    # VmHWM (Linux) belongs to the new address space; ru_maxrss would carry the parent's
    # peak over fork + exec, hiding what the child itself used.
    probe = ("import resource, re, pathlib; st = pathlib.Path('/proc/self/status'); "
             "m = re.search(r'VmHWM:\\s+(\\d+) kB', st.read_text()) if st.exists() else None; "
             "print(int(m.group(1)) * 1024 if m else "
             "resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)")
    script = "\n".join([textwrap.dedent(setup), probe, textwrap.dedent(code), probe])
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True).stdout.split()
    return int(out[-2]), int(out[-1])


def _mb(n: int | None) -> str:
    return "-" if n is None else f"{n / 2**20:.1f} MB"


def _duration(seconds: float) -> str:
    """``0.412 s``, or in ms below 0.1 s (sub-millisecond runs keep three digits)."""
    return f"{seconds:.3f} s" if seconds >= 0.1 else f"{seconds * 1e3:.3g} ms"


def report(name: str, ours_s: float, base_s: float, *, baseline: str = "baseline",
           ours_bytes: int | None = None, base_bytes: int | None = None,
           size_bytes: int | None = None) -> dict[str, Any]:
    """Print one side-by-side line and return it as a dict.

    Parameters
    ----------
    name : str
        What was measured.
    ours_s, base_s : float
        Wall times (s) of groanlab and of the baseline.
    baseline : str
        Name of the baseline (e.g. ``"pandas.read_csv (C engine)"``).
    ours_bytes, base_bytes : int, optional
        Peak memory of each (bytes), from :func:`peak_memory`.
    size_bytes : int, optional
        Input size, to print a throughput.

    Returns
    -------
    dict
        ``{"name", "ours_s", "baseline_s", "speedup", ...}`` where ``speedup`` is
        baseline time / our time (> 1: groanlab is faster).
    """
    speedup = base_s / ours_s if ours_s > 0 else float("inf")
    line = (f"{name}: groanlab {_duration(ours_s)}, {baseline} {_duration(base_s)}, "
            f"speedup x{speedup:.2f}")
    if size_bytes:
        line += f" ({size_bytes / 2**20 / ours_s:.0f} MB/s)"
    if ours_bytes is not None or base_bytes is not None:
        line += f"; peak memory groanlab {_mb(ours_bytes)}, {baseline} {_mb(base_bytes)}"
    print(line, flush=True)
    return {"name": name, "ours_s": ours_s, "baseline_s": base_s, "speedup": speedup,
            "ours_peak_bytes": ours_bytes, "baseline_peak_bytes": base_bytes,
            "size_bytes": size_bytes}
