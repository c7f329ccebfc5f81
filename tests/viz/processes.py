"""Child processes of the viz tests (browsers, viewers)."""

from __future__ import annotations

import subprocess


def end_process(proc: subprocess.Popen, *, timeout_s: float = 10.0) -> None:
    """Terminate ``proc`` and wait for it; kill it if it does not end within ``timeout_s``."""
    proc.terminate()
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=timeout_s)
