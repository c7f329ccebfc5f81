"""Atomic output: write to a temporary file beside the target, then rename over it.

A crash, a full disk or Ctrl-C while writing never leaves a half-written report, .rrd
or recording under the final name. A temporary file is named ``.NAME.PID.XXXXXXXX.tmp``
after the process writing it: removed when the write fails, on Ctrl-C and, within
:func:`sigterm_unwinds` (as the command line runs), on SIGTERM; one left by a killed
process (SIGKILL, power loss) is removed by the next write to the same folder once that
process is gone, while a concurrent writer's survives. An existing file that is not
groanlab output (:mod:`groanlab._util.output_marks`) is not replaced unless ``force=True`` or
the environment variable ``GROANLAB_FORCE=1`` (set by the command line's ``--force``,
and inherited by worker processes).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import tempfile
from collections.abc import Iterator
from pathlib import Path

from groanlab._util.output_marks import replaceable
from groanlab.errors import ForeignFileError, GroanlabError, Terminated

#: Environment variable that lets every write replace files that are not groanlab output.
FORCE_ENV = "GROANLAB_FORCE"


def make_folder(path: str | os.PathLike, *, output: str | os.PathLike | None = None,
                parameter: str | None = None) -> Path:
    """Create the folder ``path`` and its parents (if missing) and return it.

    Parameters
    ----------
    path : path-like
        The folder.
    output : path-like, optional
        The output file the folder is for, named in the error.
    parameter : str, optional
        The caller's argument that named the folder (``"out_dir"``), named in the error
        instead of ``output`` (the command line shows its flag there).

    Raises
    ------
    GroanlabError
        The folder cannot be made: a file is in the way, no permission, ...
    """
    folder = Path(path)
    label = parameter or output or folder
    named = (parameter,) if parameter else ()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise GroanlabError(f"{label}: cannot create the folder {folder} "
                            "(a file is in the way)", parameters=named) from None
    except OSError as exc:
        raise GroanlabError(f"{label}: cannot create the folder {folder} "
                            f"({exc.strerror or exc})", parameters=named) from None
    return folder


def forced() -> bool:
    """Whether foreign files may be replaced (``GROANLAB_FORCE=1``)."""
    return os.environ.get(FORCE_ENV, "") == "1"


def check_replaceable(path: str | os.PathLike, *, force: bool | None = None) -> Path:
    """Refuse to write over ``path`` when that would destroy a user's file.

    Raises
    ------
    GroanlabError
        ``path`` is a folder, or a non-empty file that is not groanlab output and
        neither ``force`` nor ``GROANLAB_FORCE=1`` is set.
    """
    final = Path(path)
    if final.is_dir() and not final.is_symlink():
        raise GroanlabError(f"{final}: is a folder, give a file name")
    if not (forced() if force is None else force) and not replaceable(final):
        raise ForeignFileError(f"{final}: exists and is not groanlab output; not replaced "
                               "(set force, or GROANLAB_FORCE=1, to replace it)",
                               parameters=("force",))
    return final


#: A temporary file of :func:`atomic_path`: ``.NAME.PID.RANDOM.tmp``.
_TEMPORARY = re.compile(r"^\..*\.(\d+)\.[A-Za-z0-9_]{8}\.tmp$")
#: Longest file name most file systems take (bytes).
NAME_MAX = 255


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # it exists, owned by someone else
        return True
    return True


def remove_stale_temporaries(folder: str | os.PathLike, *, prefix: str = ".") -> list[Path]:
    """Remove the temporary files (and scratch folders) in ``folder`` whose process is gone.

    Parameters
    ----------
    folder : path-like
        The folder to clean.
    prefix : str
        Only names starting with it (``".groanlab-"`` in the system's temporary folder,
        which other programs share).

    Returns
    -------
    list of Path
        The entries removed (those of live processes are kept).
    """
    removed: list[Path] = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        m = _TEMPORARY.match(name)
        if m and name.startswith(prefix) and not _alive(int(m.group(1))):
            path = Path(folder) / name
            with contextlib.suppress(OSError):
                if path.is_dir() and not path.is_symlink():
                    shutil.rmtree(path)
                else:
                    path.unlink()
                removed.append(path)
    return removed


@contextlib.contextmanager
def scratch_folder(purpose: str) -> Iterator[Path]:
    """A private folder ``.groanlab-PURPOSE.PID.XXXXXXXX.tmp`` in the system's temporary
    folder, removed after the block (also on Ctrl-C and SIGTERM); those of killed
    processes are removed when the next one is made.

    Parameters
    ----------
    purpose : str
        A word naming what it is for (``"print"``, ``"mdf"``).
    """
    base = tempfile.gettempdir()
    remove_stale_temporaries(base, prefix=".groanlab-")
    with tempfile.TemporaryDirectory(prefix=f".groanlab-{purpose}.{os.getpid()}.",
                                     suffix=".tmp", dir=base) as work:
        yield Path(work)


def _temporary_prefix(final: Path) -> str:
    """``.NAME.PID.``, ``NAME`` shortened so that the whole name fits in NAME_MAX."""
    tail = f".{os.getpid()}."
    room = NAME_MAX - len(tail) - len(".XXXXXXXX.tmp") - 1
    name = final.name
    while len(name.encode()) > room:
        name = name[:-1]
    return f".{name}{tail}"


def _raise_terminated(signum, frame) -> None:
    raise Terminated(f"terminated by signal {signum}")


@contextlib.contextmanager
def sigterm_unwinds() -> Iterator[None]:
    """Within the block, SIGTERM unwinds the main thread like Ctrl-C (raising
    :class:`Terminated`), so that the temporary files of writes in progress are removed.
    The previous handler is restored after; off the main thread it does nothing."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, force: bool | None = None) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; on success rename it to ``path``.

    Parameters
    ----------
    path : path-like
        Final output path. Its folder is created if needed.
    force : bool, optional
        Replace ``path`` even if it is not groanlab output (default: ``GROANLAB_FORCE``).

    Examples
    --------
    >>> with atomic_path("out.csv") as tmp:  # doctest: +SKIP
    ...     df.to_csv(tmp)
    """
    final = check_replaceable(path, force=force)
    make_folder(final.parent, output=final)
    remove_stale_temporaries(final.parent)
    try:
        fd, tmp = tempfile.mkstemp(prefix=_temporary_prefix(final), suffix=".tmp",
                                   dir=final.parent)
    except OSError as exc:
        raise GroanlabError(f"{final}: cannot write in {final.parent} "
                            f"({exc.strerror or exc})") from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o644)
        os.replace(tmp_path, final)
    except OSError as exc:  # full disk, file too large, no permission, name too long ...
        tmp_path.unlink(missing_ok=True)
        raise GroanlabError(f"{final}: cannot be written ({exc.strerror or exc})") from None
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "wb", *, force: bool | None = None,
                **kwargs) -> Iterator:
    """Open a temporary file for writing; on success rename it to ``path``.

    Parameters
    ----------
    path : path-like
        Final output path.
    mode : str
        ``"wb"`` or ``"w"`` (text; ``kwargs`` such as ``encoding`` are passed to ``open``).
    force : bool, optional
        As for :func:`atomic_path`.
    """
    with atomic_path(path, force=force) as tmp, open(tmp, mode, **kwargs) as fh:
        yield fh
