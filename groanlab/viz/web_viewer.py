"""The Rerun web viewer and the gRPC server it reads from, bound to one address.

rerun-sdk 0.41 binds its in-process web viewer on every interface with no option to
narrow it, so the viewer is served by the ``rerun`` command-line program installed with
rerun-sdk (``rerun --serve-web --bind ADDR``), which binds both its HTTP and its gRPC
port to ``ADDR``: loopback (127.0.0.1) unless asked otherwise. groanlab's stream then
connects to that gRPC server as a client. The server is a child process: it ends with
:meth:`WebViewer.stop`, and with groanlab itself (``PR_SET_PDEATHSIG`` on Linux).
"""

from __future__ import annotations

import contextlib
import ipaddress
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import quote

from groanlab.errors import GroanlabError

LOOPBACK = "127.0.0.1"
DEFAULT_WEB_PORT = 9090
DEFAULT_GRPC_PORT = 9876
#: How long the server may take to listen on both ports (s), on a loaded machine.
START_TIMEOUT_S = 60.0

_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


def check_bind(address: str, option: str = "--bind") -> str:
    """The IP address ``address`` in its canonical form, or an error naming ``option``."""
    try:
        return str(ipaddress.ip_address(str(address).strip("[]")))
    except ValueError:
        raise GroanlabError(f"{option} {address!r}: expected an IP address such as "
                            f"{LOOPBACK} or ::1") from None


def is_loopback(address: str) -> bool:
    """Whether ``address`` (an IP address) is reachable from this machine only."""
    return ipaddress.ip_address(address).is_loopback


def check_port(port: Any, option: str) -> int:
    """A TCP port number 1..65535, or an error naming ``option``."""
    try:
        value = int(port)
    except (TypeError, ValueError):
        raise GroanlabError(f"{option} {port!r}: expected a port number 1..65535") from None
    if not 1 <= value <= 65535:
        raise GroanlabError(f"{option} {port}: expected a port number 1..65535")
    return value


def _host(address: str) -> str:
    """``address`` as the host part of a URL (IPv6 in brackets)."""
    return f"[{address}]" if ":" in address else address


def _reachable(address: str) -> str:
    """Where a local client reaches a server bound to ``address``."""
    ip = ipaddress.ip_address(address)
    if ip.is_unspecified:
        return "::1" if ip.version == 6 else LOOPBACK
    return address


def _ensure_free(address: str, port: int, option: str) -> None:
    """Refuse a port something else already listens on (``option`` named in the error)."""
    family = socket.AF_INET6 if ":" in address else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((address, port))
        except OSError as exc:
            raise GroanlabError(f"{option} {port}: cannot listen on {_host(address)}:{port} "
                                f"({exc.strerror or exc})") from None


def _listening(address: str, port: int) -> bool:
    try:
        with socket.create_connection((_reachable(address), port), timeout=0.5):
            return True
    except OSError:
        return False


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def rerun_program() -> Path:
    """The ``rerun`` executable installed with rerun-sdk (the ``rerun_cli`` package)."""
    try:
        import rerun_cli
    except ImportError:
        raise GroanlabError("the web viewer needs the rerun command-line program "
                            "(package rerun-sdk)") from None
    exe = Path(rerun_cli.__file__).with_name("rerun" + (".exe" if os.name == "nt" else ""))
    if not exe.is_file():
        raise GroanlabError(f"web viewer: the rerun program is missing ({exe})")
    return exe


@dataclass(frozen=True)
class WebViewer:
    """A running web viewer: its process, the bound address and ports."""

    process: subprocess.Popen
    bind: str
    web_port: int
    grpc_port: int

    @property
    def grpc_url(self) -> str:
        """Where log data is sent and the viewer reads it from."""
        return f"rerun+http://{_host(self.bind)}:{self.grpc_port}/proxy"

    @property
    def web_url(self) -> str:
        """The page of the web viewer, opening the gRPC server's data."""
        data = f"rerun+http://{_host(_reachable(self.bind))}:{self.grpc_port}/proxy"
        return (f"http://{_host(_reachable(self.bind))}:{self.web_port}/"
                f"?url={quote(data, safe='')}")

    def running(self) -> bool:
        """Whether the server process is still alive."""
        return self.process.poll() is None

    def stop(self, timeout_s: float = 10.0) -> None:
        """End the server (SIGTERM, then SIGKILL after ``timeout_s``)."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()

    def to_dict(self) -> dict[str, Any]:
        return {"bind": self.bind, "web_port": self.web_port, "grpc_port": self.grpc_port,
                "grpc_url": self.grpc_url, "web_url": self.web_url}


def start_web_viewer(*, bind: str = LOOPBACK, web_port: int | None = None,
                     grpc_port: int | None = None, memory_limit: str = "1GiB",
                     timeout_s: float = START_TIMEOUT_S) -> WebViewer:
    """Serve the web viewer on ``bind:web_port`` reading from a gRPC server on
    ``bind:grpc_port``; return once both listen.

    Parameters
    ----------
    bind : str
        IP address both ports bind to (default loopback, 127.0.0.1).
    web_port, grpc_port : int, optional
        HTTP and gRPC ports (default 9090 and 9876).
    memory_limit : str
        How much log data the gRPC server keeps for late viewers (rerun's syntax).
    timeout_s : float
        How long the server may take to start (s).

    Raises
    ------
    GroanlabError
        A bad address or port, a port already in use, or a server that did not start.
    """
    bind = check_bind(bind)
    web = check_port(DEFAULT_WEB_PORT if web_port is None else web_port, "--web-port")
    grpc = check_port(DEFAULT_GRPC_PORT if grpc_port is None else grpc_port, "--grpc-port")
    if web == grpc:
        raise GroanlabError(f"web_port and grpc_port are both {web}",
                            parameters=("web_port", "grpc_port"))
    _ensure_free(bind, grpc, "--grpc-port")
    _ensure_free(bind, web, "--web-port")
    log = tempfile.TemporaryFile()
    command = [str(rerun_program()), "--serve-web", "--bind", bind, "--port", str(grpc),
               "--web-viewer-port", str(web), "--server-memory-limit", memory_limit]
    process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                               preexec_fn=_die_with_parent if sys.platform == "linux"
                               else None)
    viewer = WebViewer(process, bind, web, grpc)
    deadline = time.monotonic() + timeout_s
    while not (_listening(bind, grpc) and _listening(bind, web)):
        if not viewer.running() or time.monotonic() > deadline:
            viewer.stop()
            raise GroanlabError(f"the web viewer did not start on "
                                f"{_host(bind)}:{web} / :{grpc} ({_last_line(log)})")
        time.sleep(0.2)
    return viewer


def _last_line(log) -> str:
    log.seek(0)
    lines = [_ANSI.sub("", line).strip()
             for line in log.read().decode(errors="replace").splitlines()]
    lines = [line for line in lines if line]
    return lines[-1][:200] if lines else "no message"
