"""The real Rerun viewer, headless, driven over its gRPC viewer-control API.

``rerun --headless`` draws with the Vulkan software renderer (``mesa-vulkan-drivers``).
Unlike ``rerun --screenshot-to`` (which takes its picture after a fixed number of frames,
sometimes before the .rrd has loaded), the viewer is asked when it has finished loading,
its time cursor is set, and each view can be photographed on its own.
"""

from __future__ import annotations

import contextlib
import shutil
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

from .processes import end_process
from .rrd_reading import rerun_env


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on (now)."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@contextlib.contextmanager
def headless_viewer(home: Path, *, window_size: str = "1280x800",
                    timeout_s: float = 90.0) -> Iterator:
    """A headless viewer on a free loopback port, as a ``rerun.experimental.ViewerClient``;
    ended when the block exits."""
    from rerun.experimental import ViewerClient

    exe = shutil.which("rerun")
    assert exe, "the rerun CLI (from rerun-sdk) is not on PATH"
    env = rerun_env(home)
    subprocess.run([exe, "analytics", "disable"], env=env, capture_output=True, timeout=60,
                   check=False)
    port = free_port()
    log = (home / "viewer.log").open("w")
    proc = subprocess.Popen([exe, "--headless", "--bind", "127.0.0.1", "--port", str(port),
                             "--hide-welcome-screen", "--window-size", window_size],
                            env=env, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)  # ended with its launcher's child
    try:
        deadline = time.monotonic() + timeout_s
        while True:
            assert proc.poll() is None, (home / "viewer.log").read_text()[-2000:]
            try:
                client = ViewerClient(f"rerun+http://127.0.0.1:{port}/proxy")
                client.get_state()
                break
            except ConnectionError:  # not listening yet
                assert time.monotonic() < deadline, "the headless viewer did not start"
                time.sleep(0.3)
        yield client
    finally:
        end_process(proc, timeout_s=20)
        log.close()


def open_and_wait(client, rrd: Path, *, timeout_s: float = 90.0):
    """Open ``rrd`` and wait until the viewer has loaded it; its state."""
    client.open(str(rrd))
    deadline = time.monotonic() + timeout_s
    while True:
        state = client.get_state()
        if not state.loading and state.recordings and state.recordings[0].timelines:
            return state
        assert time.monotonic() < deadline, f"still loading: {state.loading}"
        time.sleep(0.3)
