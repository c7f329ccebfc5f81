"""Atomic output: write to a temporary file beside the target, then rename over it.

A crash, a full disk or Ctrl-C while writing never leaves a half-written report, .rrd
or recording under the final name.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from groanlab.errors import GroanlabError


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


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; on success rename it to ``path``.

    Parameters
    ----------
    path : path-like
        Final output path. Its folder is created if needed.

    Examples
    --------
    >>> with atomic_path("out.csv") as tmp:  # doctest: +SKIP
    ...     df.to_csv(tmp)
    """
    final = Path(path)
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
def atomic_open(path: str | os.PathLike, mode: str = "wb", **kwargs) -> Iterator:
    """Open a temporary file for writing; on success rename it to ``path``.

    Parameters
    ----------
    path : path-like
        Final output path.
    mode : str
        ``"wb"`` or ``"w"`` (text; ``kwargs`` such as ``encoding`` are passed to ``open``).
    """
    with atomic_path(path) as tmp, open(tmp, mode, **kwargs) as fh:
        yield fh
