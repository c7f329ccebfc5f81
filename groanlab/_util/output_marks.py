"""Recognising groanlab's own output files by the marks groanlab writes into them.

An existing file is replaced by a groanlab output only when it is groanlab output
itself (or empty, or ``force``): a typo in ``--rrd``, ``-o`` or a spec's ``[outputs]``
must not destroy a user's file. The marks, one per kind of file:

=========================  ===========================================================
``.rrd``                   the ``RRF2`` header and the application id ``groanlab``
``.json``                  a top-level object with ``software.groanlab`` (or a
                           batch result's ``spec_fingerprint``)
``.html``                  ``<meta name="generator" content="groanlab ...">``
``.xml``                   ``<testsuites name="groanlab validate"`` (JUnit)
``.csv``, ``.tsv``,        a first line starting with ``# groanlab``
``.txt``, ``.toml``
``.mcap``                  the MCAP header's library ``groanlab``
``.png``, ``.pdf``,        ``groanlab`` in the file's metadata (``Software`` /
``.svg``                   ``Creator``), near its start or end
=========================  ===========================================================
"""

from __future__ import annotations

import json
import os
from pathlib import Path

#: The first line of groanlab's text outputs (CSV, TOML).
TEXT_MARK = "# groanlab"
#: The application id of groanlab's Rerun recordings.
RRD_MARK = b"\n\x08groanlab"
HTML_MARK = b'<meta name="generator" content="groanlab'
JUNIT_MARK = b'<testsuites name="groanlab validate"'
#: Figures' metadata: matplotlib's ``Software`` (PNG) / ``Creator`` (PDF, SVG).
FIGURE_MARK = b"groanlab"
#: How much of a file is looked at (bytes, from its start and, for figures, its end).
HEAD_BYTES = 8192
#: JSON files larger than this are not parsed to look for the mark (bytes).
JSON_MAX_BYTES = 256 << 20


def _head(path: Path, n: int = HEAD_BYTES) -> bytes:
    with open(path, "rb") as fh:
        return fh.read(n)


def _tail(path: Path, n: int = HEAD_BYTES) -> bytes:
    with open(path, "rb") as fh:
        fh.seek(max(0, os.fstat(fh.fileno()).st_size - n))
        return fh.read(n)


def _json_marked(path: Path) -> bool:
    if path.stat().st_size > JSON_MAX_BYTES:
        return False
    try:
        data = json.loads(path.read_bytes())
    except ValueError:
        return False
    if not isinstance(data, dict):
        return False
    software = data.get("software")
    # a batch's stored result files carry the spec's fingerprint (older ones no software)
    return (isinstance(software, dict) and "groanlab" in software) or \
        "spec_fingerprint" in data


def _text_marked(path: Path) -> bool:
    return _head(path, len(TEXT_MARK) + 3).lstrip(b"\xef\xbb\xbf").startswith(
        TEXT_MARK.encode())


_BY_SUFFIX = {
    ".rrd": lambda p: _head(p).startswith(b"RRF2") and RRD_MARK in _head(p),
    ".json": _json_marked,
    ".html": lambda p: HTML_MARK in _head(p),
    ".xml": lambda p: JUNIT_MARK in _head(p),
    ".mcap": lambda p: b"groanlab" in _head(p, 256),
    ".png": lambda p: FIGURE_MARK in _head(p),
    ".svg": lambda p: FIGURE_MARK in _head(p),
    ".pdf": lambda p: FIGURE_MARK in _head(p) or FIGURE_MARK in _tail(p),
    **{s: _text_marked for s in (".csv", ".tsv", ".txt", ".toml")},
}


def is_groanlab_output(path: str | os.PathLike) -> bool:
    """Whether the file ``path`` carries groanlab's mark for its suffix (see above).

    A file that cannot be read, or of another suffix, is not groanlab output.
    """
    path = Path(path)
    check = _BY_SUFFIX.get(path.suffix.lower())
    if check is None:
        return False
    try:
        return bool(check(path))
    except OSError:
        return False


def replaceable(path: str | os.PathLike) -> bool:
    """Whether writing ``path`` destroys nothing of the user's: no such file, an empty
    file, a symbolic link (the link is replaced, not its target) or groanlab output."""
    path = Path(path)
    if path.is_symlink() or not path.exists():
        return True
    if not path.is_file():
        return False
    return path.stat().st_size == 0 or is_groanlab_output(path)
