"""Progress bars on stderr for long sweeps and batches.

:func:`bar` returns a tqdm bar that writes to stderr and is silent when stderr is not a
terminal (CI logs, pipes, ``--json`` consumers) or when progress is disabled (the
environment variable ``GROANLAB_PROGRESS=0``, or ``label=None``/``False``). Forcing a bar
on (``GROANLAB_PROGRESS=1``) is useful when stderr is captured but a human watches it.

Layer 0: no groanlab imports besides :mod:`groanlab.errors`.
"""

from __future__ import annotations

import os
import sys
from typing import Any


def enabled(label: str | bool | None = "progress", *, stream: Any = None) -> bool:
    """Whether a progress bar with ``label`` would be shown on ``stream`` (stderr).

    Parameters
    ----------
    label : str, bool or None
        ``None`` or ``False`` disable the bar; any other value enables it when the stream
        is a terminal.
    stream : file-like, optional
        Where the bar is written; stderr by default.

    Returns
    -------
    bool
        ``GROANLAB_PROGRESS=0``/``1`` overrides the terminal test.
    """
    if label is None or label is False:
        return False
    forced = os.environ.get("GROANLAB_PROGRESS", "").strip().lower()
    if forced in {"0", "false", "no", "off"}:
        return False
    if forced in {"1", "true", "yes", "on"}:
        return True
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except (ValueError, OSError):  # closed stream
        return False


def bar(total: int, label: str | bool | None = "progress", *, stream: Any = None):
    """A tqdm progress bar for ``total`` steps on stderr, disabled when not wanted.

    Parameters
    ----------
    total : int
        Number of steps (items of a batch, values of a sweep).
    label : str, bool or None
        Text in front of the bar; ``None``/``False`` silence it (see :func:`enabled`).
    stream : file-like, optional
        Output stream, stderr by default.

    Returns
    -------
    tqdm.tqdm
        Use as a context manager and call ``update(1)`` per finished step. A disabled
        bar accepts the same calls and prints nothing.
    """
    from tqdm import tqdm  # lazy: keeps ``groanlab --help`` fast

    stream = sys.stderr if stream is None else stream
    show = enabled(label, stream=stream)
    desc = label if isinstance(label, str) else None
    return tqdm(total=int(total), desc=desc, file=stream, disable=not show,
                leave=False, dynamic_ncols=True, mininterval=0.2)
