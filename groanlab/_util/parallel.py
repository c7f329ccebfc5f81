"""Run one function over many items: a local process pool, or a Dask distributed cluster.

:func:`parallel_map` is what sweeps, studies and batch validation use::

    results = parallel_map(simulate_one, values)                      # local processes
    results = parallel_map(simulate_one, values, scheduler="tcp://10.0.0.5:8786")

- ``scheduler=None`` (default): a local process pool with ``workers`` processes (the
  number of usable CPUs by default). With one worker or one item everything runs in this
  process, with no pool at all.
- ``scheduler="serial"``: in this process, one item after the other (debugging).
- ``scheduler="tcp://HOST:PORT"`` (any ``distributed`` address): a client is connected
  to that Dask scheduler for the call and closed afterwards.
- ``scheduler=<distributed.Client>``: that client is used and left open.

Each local worker process runs its BLAS (OpenBLAS, MKL ...) on one thread, as Dask's
workers do: ``workers`` processes on as many cores, each with a multi-threaded BLAS,
would oversubscribe the cores and spend CPU on spinning BLAS threads.

Results come back in input order. Items are sent in chunks (a few per worker) so that a
1000-value sweep costs a few dozen round trips, not a thousand. If ``fn`` raises for an
item, the exception is raised in the caller, naming the item's index and value (a
:class:`~groanlab.errors.GroanlabError` keeps its class with the item in front of its
one-line message; other exceptions keep their class and get the item as a note and as
the attributes ``item_index`` and ``item``).

``fn`` and the items must be picklable for the process pool (module-level functions,
``functools.partial`` of them); Dask uses cloudpickle, which also takes closures.

Layer 0: no groanlab imports besides :mod:`groanlab.errors`, :mod:`groanlab._util.progress`,
:mod:`groanlab._util.address_space` and :mod:`groanlab._util.dask_address`.
"""

from __future__ import annotations

import os
import pickle
import traceback
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from groanlab._util import address_space
from groanlab._util import progress as _progress
from groanlab._util.dask_address import check_address
from groanlab.errors import GroanlabError

#: How many chunks each worker gets: more balances uneven items, fewer saves round trips.
CHUNKS_PER_WORKER = 4
#: Seconds to wait for a Dask scheduler before giving up with a one-line error.
CONNECT_TIMEOUT_S = 10.0


def usable_cpus() -> int:
    """Number of CPUs this process may run on (affinity-aware)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def parallel_map(fn: Callable[[Any], Any], items: Iterable[Any], *,
                 scheduler: Any = None, workers: int | None = None,
                 progress: str | bool | None = "progress",
                 chunksize: int | None = None) -> list:
    """``[fn(item) for item in items]``, computed in parallel, in input order.

    Parameters
    ----------
    fn : callable
        Function of one item. Picklable for the process pool.
    items : iterable
        The inputs; materialised into a list first.
    scheduler : None, "serial", str or distributed.Client, optional
        Where to run (see the module docstring). A string with ``://`` is a Dask
        scheduler address such as ``"tcp://127.0.0.1:8786"``.
    workers : int, optional
        Local processes (default: the usable CPUs). Ignored for Dask.
    progress : str, bool or None
        Label of the progress bar on stderr; ``None``/``False`` for none (the bar is
        silent anyway when stderr is not a terminal).
    chunksize : int, optional
        Items per task; default ``ceil(n / (CHUNKS_PER_WORKER * workers))``.

    Returns
    -------
    list
        ``fn(item)`` for each item, in the order of ``items``.

    Raises
    ------
    GroanlabError
        Bad ``workers``/``chunksize``/``scheduler``, an unreachable Dask scheduler, or
        ``fn`` raised a GroanlabError for an item (message prefixed with the item).
    Exception
        Whatever ``fn`` raised for the first failing item, with the item attached.
    """
    items = list(items)
    if workers is not None and int(workers) < 1:
        raise GroanlabError(f"parallel_map: workers must be >= 1, got {workers}")
    if chunksize is not None and int(chunksize) < 1:
        raise GroanlabError(f"parallel_map: chunksize must be >= 1, got {chunksize}")
    if not items:
        return []
    if scheduler is None or scheduler == "processes":
        n_workers = min(int(workers) if workers else usable_cpus(), len(items))
        if n_workers <= 1:
            return _serial(fn, items, progress)
        chunks = _chunks(len(items), chunksize, n_workers)
        return _run_pool(fn, items, chunks, n_workers, progress)
    if scheduler == "serial":
        return _serial(fn, items, progress)
    if isinstance(scheduler, str):
        if "://" not in scheduler:
            raise GroanlabError(
                f"scheduler {scheduler!r}: expected None, 'serial', 'processes' or a Dask "
                "address such as tcp://HOST:PORT", parameters=("scheduler",))
        client = _connect(check_address(scheduler))
        try:
            return _run_dask(fn, items, client, chunksize, progress)
        finally:
            client.close()
    if hasattr(scheduler, "submit") and hasattr(scheduler, "gather"):
        return _run_dask(fn, items, scheduler, chunksize, progress)
    raise GroanlabError(f"scheduler: expected an address or a distributed.Client, "
                        f"got {type(scheduler).__name__}")


def _chunks(n: int, chunksize: int | None, n_workers: int) -> list[range]:
    size = int(chunksize) if chunksize else max(1, -(-n // (CHUNKS_PER_WORKER * n_workers)))
    return [range(i, min(i + size, n)) for i in range(0, n, size)]


def _single_threaded_blas() -> None:
    """Pool-worker initializer: BLAS and OpenMP pools of this process on one thread."""
    global _BLAS_LIMITS
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        return
    _BLAS_LIMITS = threadpool_limits(limits=1)


def _init_worker() -> None:
    """Pool-worker initializer: one BLAS thread; under ``ulimit -v`` adapted as the
    parent is (:func:`groanlab._util.address_space.adapt`)."""
    _single_threaded_blas()
    address_space.adapt()


#: The limits set in this worker process (kept so that they stay in force).
_BLAS_LIMITS: Any = None


def _run_chunk(fn: Callable, start: int, chunk: Sequence) -> tuple:
    """Worker side: ``("ok", results)`` or ``("error", index, exception, traceback)``."""
    out = []
    for offset, item in enumerate(chunk):
        try:
            out.append(fn(item))
        except Exception as exc:
            text = traceback.format_exc()
            try:
                pickle.dumps(exc)
            except Exception:
                exc = RuntimeError(f"{type(exc).__name__}: {exc}")
            return ("error", start + offset, exc, text)
    return ("ok", out)


def _raise_for_item(index: int, item: Any, exc: BaseException, text: str) -> None:
    where = f"item {index} ({_short_repr(item)})"
    if isinstance(exc, GroanlabError):
        try:
            new = type(exc)(f"{where}: {exc}", parameters=exc.parameters)
        except Exception:
            new = GroanlabError(f"{where}: {exc}", parameters=exc.parameters)
        new.item_index, new.item = index, item  # type: ignore[attr-defined]
        raise new from exc
    exc.item_index, exc.item = index, item  # type: ignore[attr-defined]
    exc.add_note(f"raised by parallel_map for {where}; worker traceback:\n{text}")
    raise exc


def _short_repr(item: Any, limit: int = 80) -> str:
    text = os.fspath(item) if isinstance(item, os.PathLike) else repr(item)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _collect(results: list, items: list, start: int, outcome: tuple) -> int:
    if outcome[0] == "error":
        _, index, exc, text = outcome
        _raise_for_item(index, items[index], exc, text)
    results[start:start + len(outcome[1])] = outcome[1]
    return len(outcome[1])


def _serial(fn: Callable, items: list, progress: Any) -> list:
    results: list = [None] * len(items)
    with _progress.bar(len(items), progress) as bar:
        for i, item in enumerate(items):
            bar.update(_collect(results, items, i, _run_chunk(fn, i, [item])))
    return results


def _run_pool(fn: Callable, items: list, chunks: list[range], n_workers: int,
              progress: Any) -> list:
    results: list = [None] * len(items)
    with _progress.bar(len(items), progress) as bar, \
            ProcessPoolExecutor(max_workers=n_workers,
                                initializer=_init_worker) as pool:
        pending = {pool.submit(_run_chunk, fn, c.start, items[c.start:c.stop]): c.start
                   for c in chunks}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    start = pending.pop(future)
                    bar.update(_collect(results, items, start, future.result()))
        except BaseException:
            for future in pending:
                future.cancel()
            raise
    return results


def _connect(address: str):
    try:
        from distributed import Client  # lazy: dask is heavy
    except ImportError as exc:  # pragma: no cover - dask is a dependency
        raise GroanlabError(f"scheduler {address}: dask.distributed is not installed "
                            f"({exc})") from None
    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise GroanlabError(f"cannot connect to the Dask scheduler {address}: {exc}") from None


def _run_dask(fn: Callable, items: list, client: Any, chunksize: int | None,
              progress: Any) -> list:
    from distributed import as_completed

    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    except Exception:
        n_workers = 1
    chunks = _chunks(len(items), chunksize, n_workers)
    results: list = [None] * len(items)
    futures = {client.submit(_run_chunk, fn, c.start, items[c.start:c.stop], pure=False):
               c.start for c in chunks}
    with _progress.bar(len(items), progress) as bar:
        try:
            for future in as_completed(list(futures)):
                bar.update(_collect(results, items, futures[future], future.result()))
        except BaseException:
            client.cancel(list(futures))
            raise
    return results
