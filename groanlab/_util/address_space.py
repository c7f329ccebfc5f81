"""Running under an address-space limit (``ulimit -v``, ``RLIMIT_AS``): answers, not aborts.

``RLIMIT_AS`` bounds the address space a process maps, reserved or used. Two things go
wrong under it, and :func:`adapt` (called by the command line and its worker processes)
sets both right when a limit is set; without one it does nothing and imports nothing:

- pyarrow's default allocator, mimalloc, reserves more than 1 GiB of address space at its
  first allocation (measured: ``VmSize`` 0.31 GB -> 1.43 GB for a 1,000-value array), half
  of a 2 GB limit before anything is read. :func:`adapt` makes the system allocator
  pyarrow's default (``ARROW_DEFAULT_MEMORY_POOL=system``, unless set otherwise), before
  pyarrow allocates.
- When an allocation of LLVM fails while numba loads a cached kernel or compiles one,
  LLVM prints ``LLVM ERROR: out of memory`` (or ``std::bad_alloc`` escapes) and the
  process dies of SIGABRT (exit 134), which no Python handler can catch. :func:`adapt`
  hooks numba's events: before the first load or compile of a function
  (``numba:compiler_lock``), the address space left under the limit must hold
  :data:`LOAD_BYTES`; before a compile (``numba:compile``, a cache miss),
  :data:`COMPILE_BYTES`. Short of that, :class:`CompileLimitError` (exit code 2) says so.
"""

from __future__ import annotations

import functools
import importlib
import os
import resource
from pathlib import Path

from groanlab.errors import ResourceLimitError

#: Environment variable choosing pyarrow's default allocator.
ARROW_POOL_ENV = "ARROW_DEFAULT_MEMORY_POOL"
#: Address space the load of a cached kernel adds (bytes): its peak ``VmSize`` above the
#: ``VmSize`` before it, with room to spare (measured: 22 MB for ``loop.integrate``).
LOAD_BYTES = 100_000_000
#: Address space a cold compile of the engine's kernel adds (bytes), likewise (measured:
#: 0.25 GB for ``loop.integrate`` and its cold paths in one process).
COMPILE_BYTES = 400_000_000


class CompileLimitError(ResourceLimitError):
    """numba must load or compile a kernel and the address-space limit leaves too little
    for it."""


def address_space_limit() -> int | None:
    """The soft ``RLIMIT_AS`` of this process (bytes), or ``None`` when unlimited."""
    soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    return None if soft == resource.RLIM_INFINITY else int(soft)


def address_space_in_use(status: Path = Path("/proc/self/status")) -> int:
    """This process's address space (``VmSize``, bytes), what ``RLIMIT_AS`` bounds; 0
    where ``/proc`` does not tell."""
    try:
        for line in status.read_text(encoding="ascii").splitlines():
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 0


def _gb(n: float) -> str:
    return f"{n / 1e9:.3g} GB"


def check_headroom(what: str, needed: int, *, limit: int | None = None,
                   in_use: int | None = None) -> None:
    """Refuse ``what`` when the address-space limit leaves less than ``needed`` bytes.

    Parameters
    ----------
    what : str
        What is about to run (``"compile groanlab.engine.loop.integrate"``), named in
        the error.
    needed : int
        Address space it may take (bytes).
    limit, in_use : int, optional
        Address-space limit and use (bytes); default: this process's.

    Raises
    ------
    CompileLimitError
        ``limit - in_use < needed``; names ``ulimit -v``, the limit and the remedies.
    """
    limit = address_space_limit() if limit is None else limit
    if limit is None:
        return
    in_use = address_space_in_use() if in_use is None else in_use
    if limit - in_use >= needed:
        return
    raise CompileLimitError(
        f"numba must {what}, which takes up to {_gb(needed)} of address space, and "
        f"{_gb(max(0, limit - in_use))} of the address-space limit of {_gb(limit)} "
        "(ulimit -v) is left; refused before LLVM runs out of it (raise the limit; once "
        "compiled, a kernel is in the kernel cache and loads in far less)")


def _outermost(event: object, on_start) -> object:
    """A ``numba.core.event.Listener`` calling ``on_start(ev)`` at the outermost start of
    nested events (a compile starts others inside it)."""

    class Outermost(event.Listener):  # type: ignore[attr-defined, name-defined, misc]
        def __init__(self) -> None:
            self.depth = 0

        def on_start(self, ev: object) -> None:
            self.depth += 1
            if self.depth == 1:
                try:
                    on_start(ev)
                except CompileLimitError:
                    self.depth -= 1  # numba sends no end event for a refused start
                    raise

        def on_end(self, ev: object) -> None:
            self.depth = max(0, self.depth - 1)

    return Outermost()


def _function_name(ev: object) -> str:
    try:
        func = ev.data["dispatcher"].py_func  # type: ignore[attr-defined]
        return f"{func.__module__}.{func.__qualname__}"
    except (AttributeError, KeyError, TypeError):
        return "a kernel"


@functools.cache
def adapt() -> bool:
    """Under a finite ``RLIMIT_AS``: pyarrow on the system allocator, numba's loads and
    compiles checked against the address space left (module docstring); once.

    Returns
    -------
    bool
        True when a limit is set (and the process adapted), False otherwise.
    """
    if address_space_limit() is None:
        return False
    os.environ.setdefault(ARROW_POOL_ENV, "system")  # read at pyarrow's first allocation
    # numba imported by name: this module holds no kernel, and the kernel cache's digest
    # of the kernel sources (groanlab._util.kernel_cache) leaves it out
    event = importlib.import_module("numba.core.event")
    event.register("numba:compiler_lock", _outermost(
        event, lambda ev: check_headroom("load or compile a kernel", LOAD_BYTES)))
    event.register("numba:compile", _outermost(
        event, lambda ev: check_headroom(f"compile {_function_name(ev)}", COMPILE_BYTES)))
    return True
