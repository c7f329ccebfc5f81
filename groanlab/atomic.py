"""Atomic output: write to a temporary file beside the target, then rename over it.

A crash, a full disk or Ctrl-C while writing never leaves a half-written report, .rrd
or recording under the final name. An existing file that is not groanlab output
(:mod:`groanlab.output_marks`) is not replaced unless ``force=True`` or the environment
variable ``GROANLAB_FORCE=1`` (set by the command line's ``--force``, and inherited by
worker processes).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from groanlab.errors import GroanlabError
from groanlab.output_marks import replaceable

#: Environment variable that lets every write replace files that are not groanlab output.
FORCE_ENV = "GROANLAB_FORCE"


def make_folder(path: str | os.PathLike, *, output: str | os.PathLike | None = None) -> Path:
    """Create the folder ``path`` and its parents (if missing) and return it.

    Parameters
    ----------
    path : path-like
        The folder.
    output : path-like, optional
        What the folder is for (an output file or option), named in the error.

    Raises
    ------
    GroanlabError
        The folder cannot be made: a file is in the way, no permission, ...
    """
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise GroanlabError(f"{output or folder}: cannot create the folder {folder} "
                            "(a file is in the way)") from None
    except OSError as exc:
        raise GroanlabError(f"{output or folder}: cannot create the folder {folder} "
                            f"({exc.strerror or exc})") from None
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
        raise GroanlabError(f"{final}: exists and is not groanlab output; not replaced "
                            "(give --force to replace it)")
    return final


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
    fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o644)
        os.replace(tmp_path, final)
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
