"""Check a Dask scheduler address before connecting: one clear error instead of a
library ``ValueError`` or a 10 s connection timeout.

An address is ``SCHEME://HOST[:PORT]`` with a scheme a remote scheduler listens on
(``tcp``, ``tls``, ``ws``, ``wss``, ``ucx``; ``inproc`` only for a cluster of this
process), a host that resolves (an IPv6 address in
brackets: ``tcp://[::1]:8786``) and a port in 1-65535 (Dask's default, 8786, when none
is given).

Layer 0: no groanlab imports besides :mod:`groanlab.errors`.
"""

from __future__ import annotations

import socket
import sys

from groanlab.errors import GroanlabError

#: Schemes of a scheduler in another process (``inproc://`` only names one in this process).
REMOTE_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
#: Port a Dask scheduler listens on unless told otherwise.
DEFAULT_PORT = 8786

_WRONG_SCHEME = {
    "http": "http:// is the dashboard's scheme; clients connect with tcp://",
    "https": "https:// is the dashboard's scheme; clients connect with tcp:// or tls://",
}


def _fail(address: str, why: str) -> GroanlabError:
    return GroanlabError(f"scheduler {address!r}: {why} (expected e.g. tcp://HOST:8786)",
                         parameters=("scheduler",))


def _in_this_process(address: str) -> bool:
    """Whether a cluster of this process (``LocalCluster(processes=False)``) listens at
    the ``inproc://`` address (distributed is not imported to find out)."""
    inproc = sys.modules.get("distributed.comm.inproc")
    if inproc is None:
        return False
    try:
        return inproc.global_manager.get_listener_for(address[len("inproc://"):]) is not None
    except (ValueError, TypeError):
        return False


def split_address(address: str) -> tuple[str, str, int]:
    """``(scheme, host, port)`` of a Dask scheduler address, without name resolution.

    Raises
    ------
    GroanlabError
        An unknown scheme, an ``inproc://`` address no cluster of this process has, no
        host, unbalanced IPv6 brackets, a path, or a port that is not in 1-65535.
    """
    scheme, _, rest = address.partition("://")
    scheme = scheme.lower()
    if scheme == "inproc":
        if not _in_this_process(address):
            raise _fail(address, "no cluster of this process listens there (inproc:// "
                        "is in-process only)")
        return scheme, rest, 0
    if scheme in _WRONG_SCHEME:
        raise _fail(address, _WRONG_SCHEME[scheme])
    if scheme not in REMOTE_SCHEMES:
        raise _fail(address, f"unknown scheme {scheme!r} (known: {', '.join(REMOTE_SCHEMES)})")
    if "/" in rest.rstrip("/"):
        raise _fail(address, "an address with a path")
    rest = rest.rstrip("/")
    if rest.startswith("["):
        host, bracket, tail = rest[1:].partition("]")
        if not bracket:
            raise _fail(address, "an IPv6 address without its closing ']'")
        if tail and not tail.startswith(":"):
            raise _fail(address, f"{tail!r} after the IPv6 address")
        port_text = tail[1:] if tail else ""
    else:
        if rest.count(":") > 1:
            raise _fail(address, "an IPv6 address needs brackets, e.g. tcp://[::1]:8786")
        host, _, port_text = rest.partition(":")
    if not host:
        raise _fail(address, "no host")
    if not rest.endswith(":") and port_text == "":
        return scheme, host, DEFAULT_PORT
    if port_text.isdigit() and int(port_text) == 0:
        raise _fail(address, "port 0 means 'any free port' to a server; give the port the "
                    "cluster listens on")
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise _fail(address, f"port {port_text!r} is not in 1-65535")
    return scheme, host, int(port_text)


def check_address(address: str) -> str:
    """Return ``address`` once it is a well-formed scheduler address whose host resolves.

    Raises
    ------
    GroanlabError
        See :func:`split_address`; or the host does not resolve.
    """
    scheme, host, port = split_address(address)
    if scheme == "inproc":
        return address
    try:
        socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as exc:
        reason = exc.strerror if isinstance(exc, socket.gaierror) else str(exc)
        raise _fail(address, f"the host {host!r} does not resolve ({reason})") from None
    return address
