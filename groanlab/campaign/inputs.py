"""Which recordings a campaign holds: a folder, a glob, one file or a list file.

:func:`find_recordings` expands the command line's ``FOLDER|GLOB`` and ``--list FILE``
into one sorted list of files, each with the name it is known by in the store (its path
relative to the campaign's root folder, ``/``-separated).
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass
from pathlib import Path

from groanlab.errors import GroanlabError

#: Files a campaign folder holds that are never recordings (the store, reports, truths).
NOT_RECORDINGS = (".parquet", ".json", ".html", ".rrd", ".png", ".svg", ".toml", ".md")


@dataclass(frozen=True)
class Found:
    """The recordings of a campaign.

    Attributes
    ----------
    root : Path
        Folder the store's ``path`` column is relative to.
    paths : tuple of Path
        The recordings (absolute), sorted by their relative name.
    """

    root: Path
    paths: tuple[Path, ...]

    def name_of(self, path: Path) -> str:
        """The store name of ``path``: relative to :attr:`root`, ``/``-separated."""
        try:
            return Path(path).resolve().relative_to(self.root).as_posix()
        except ValueError:
            return Path(path).resolve().as_posix()


def _suffixes() -> tuple[str, ...]:
    from groanlab.io import READERS

    return tuple(READERS)


def _in_folder(folder: Path, exclude: Path | None) -> list[Path]:
    wanted = _suffixes()
    found = []
    for dirpath, dirnames, filenames in os.walk(folder):
        here = Path(dirpath)
        dirnames[:] = sorted(d for d in dirnames if not d.startswith(".")
                             and (exclude is None or (here / d).resolve() != exclude))
        found += [here / f for f in filenames
                  if not f.startswith(".") and f.lower().endswith(wanted)]
    return found


def _from_list(list_file: str) -> list[Path]:
    path = Path(list_file)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise GroanlabError(f"--list {list_file}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise GroanlabError(f"--list {list_file}: cannot be read ({exc})") from None
    out = []
    for line in lines:
        text = line.strip()
        if text and not text.startswith("#"):
            item = Path(text)
            out.append(item if item.is_absolute() else path.parent / item)
    return out


def find_recordings(target: str | None, *, list_file: str | None = None,
                    exclude: str | os.PathLike | None = None) -> Found:
    """Expand a folder, glob or file (and a list file) into the campaign's recordings.

    Parameters
    ----------
    target : str or None
        A folder (searched recursively for files groanlab reads, hidden ones and the
        ``exclude`` folder left out), a glob (``**`` recursive) or one recording.
    list_file : str, optional
        A text file of recordings, one per line (relative to the file's folder; ``#``
        comments).
    exclude : path-like, optional
        A folder never searched (the campaign's output folder).

    Returns
    -------
    Found
        Root (the folder, the glob's fixed part, or the common parent) and the files.

    Raises
    ------
    GroanlabError
        Nothing found, or a named file that does not exist.
    """
    skip = Path(exclude).resolve() if exclude is not None else None
    paths: list[Path] = []
    root: Path | None = None
    if target:
        where = Path(target)
        if where.is_dir():
            root = where.resolve()
            paths += _in_folder(where, skip)
        elif glob.has_magic(target):
            fixed = Path(target.split("*")[0].split("?")[0].split("[")[0])
            root = (fixed if str(target).endswith(os.sep) or fixed.is_dir()
                    else fixed.parent).resolve()
            paths += [Path(p) for p in glob.glob(target, recursive=True) if Path(p).is_file()
                      and not p.lower().endswith(NOT_RECORDINGS)]
        elif where.is_file():
            paths.append(where)
        else:
            raise GroanlabError(f"{target}: no such file or folder")
    if list_file:
        listed = _from_list(list_file)
        missing = [p for p in listed if not p.is_file()]
        if missing:
            raise GroanlabError(f"--list {list_file}: no such file {missing[0]}"
                                + (f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""))
        paths += listed
    resolved = sorted({p.resolve() for p in paths})
    if not resolved:
        what = target or list_file
        raise GroanlabError(f"{what}: no recordings found (suffixes {', '.join(_suffixes())})")
    if root is None:
        root = Path(os.path.commonpath([str(p.parent) for p in resolved]))
    found = Found(root, ())
    return Found(root, tuple(sorted(resolved, key=found.name_of)))
