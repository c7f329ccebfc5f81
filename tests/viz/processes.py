"""Child processes of the viz tests (browsers, viewers)."""

from __future__ import annotations

import os
import signal
import subprocess


def _signal_all(proc: subprocess.Popen, sig: signal.Signals, *, group: bool) -> None:
    """Send ``sig`` to ``proc``, or to every process of its group with ``group``."""
    try:
        if group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
    except ProcessLookupError:  # already gone
        pass


def end_process(proc: subprocess.Popen, *, timeout_s: float = 10.0) -> None:
    """Terminate ``proc`` and wait for it; kill it if it does not end within ``timeout_s``.

    A process started with ``start_new_session=True`` is ended with its whole group: a
    launcher (the ``rerun`` console script behind a pyenv shim) that runs the real
    program as its own child would otherwise leave that child running.
    """
    group = os.getpgid(proc.pid) == proc.pid if proc.poll() is None else False
    _signal_all(proc, signal.SIGTERM, group=group)
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        _signal_all(proc, signal.SIGKILL, group=group)
        proc.wait(timeout=timeout_s)
    if group:  # what of the group outlived its leader
        _signal_all(proc, signal.SIGKILL, group=True)
