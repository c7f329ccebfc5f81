"""Drive headless Chromium over the Chrome DevTools Protocol, with the network blocked.

Every request the page makes is paused (``Fetch`` domain) and logged; only the page's own
file and ``data:`` URLs are allowed, everything else fails with ``BlockedByClient``. The
browser is also started with a dead proxy and a host resolver that resolves nothing, so a
request that slipped past the interception could not reach a network either.
"""

from __future__ import annotations

import base64
import contextlib
import itertools
import json
import shutil
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import websocket

from .processes import end_process

CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
    "--disable-default-apps", "--disable-extensions", "--mute-audio",
    "--proxy-server=http://127.0.0.1:9", "--proxy-bypass-list=<-loopback>",
    "--host-resolver-rules=MAP * ~NOTFOUND",
)


def chromium_executable() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser") or "/usr/bin/chromium"
    assert Path(exe).exists(), "Debian chromium is not installed (.ci/run installs it)"
    return exe


class Page:
    """One page target of a headless Chromium, with a request log."""

    def __init__(self, ws: websocket.WebSocket, session: str) -> None:
        self.ws, self.session = ws, session
        self.ids = itertools.count(1)
        self.events: list[dict[str, Any]] = []
        self.requests: list[str] = []
        self.blocked: list[str] = []
        self.allowed_prefix = ""

    def call(self, method: str, timeout: float = 60.0, **params: Any) -> dict[str, Any]:
        """Send one command and wait for its reply, handling events meanwhile."""
        msg_id = next(self.ids)
        self.ws.send(json.dumps({"id": msg_id, "method": method, "params": params,
                                 "sessionId": self.session}))
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == msg_id:
                assert "error" not in msg, f"{method}: {msg['error']}"
                return msg.get("result", {})
            self._event(msg)
        raise TimeoutError(f"{method}: no reply in {timeout} s")

    def _event(self, msg: dict[str, Any]) -> None:
        if "method" not in msg:
            return
        self.events.append(msg)
        params = msg.get("params", {})
        if msg["method"] == "Network.requestWillBeSent":
            self.requests.append(params["request"]["url"])
        elif msg["method"] == "Fetch.requestPaused":
            url = params["request"]["url"]
            self.requests.append(url)
            self._answer_paused(params["requestId"], url)

    def _answer_paused(self, request_id: str, url: str) -> None:
        msg_id = next(self.ids)
        if self.allowed_prefix and url.startswith(self.allowed_prefix):
            method, params = "Fetch.continueRequest", {"requestId": request_id}
        else:
            self.blocked.append(url)
            method, params = "Fetch.failRequest", {"requestId": request_id,
                                                   "errorReason": "BlockedByClient"}
        self.ws.send(json.dumps({"id": msg_id, "method": method, "params": params,
                                 "sessionId": self.session}))

    def wait_event(self, method: str, timeout: float = 60.0) -> dict[str, Any]:
        """Wait until the event ``method`` arrives (or has arrived) and return it."""
        for msg in self.events:
            if msg["method"] == method:
                return msg
        deadline = time.monotonic() + timeout
        self.ws.settimeout(timeout)
        while time.monotonic() < deadline:
            msg = json.loads(self.ws.recv())
            self._event(msg)
            if msg.get("method") == method:
                return msg
        raise TimeoutError(f"no {method} in {timeout} s")

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        assert "exceptionDetails" not in result, result["exceptionDetails"]
        return result["result"].get("value")

    def open(self, url: str, *, allowed_prefix: str, width: int = 1280,
             height: int = 900) -> None:
        """Navigate to ``url`` with only ``allowed_prefix`` reachable; wait for load."""
        self.allowed_prefix = allowed_prefix
        self.call("Page.enable")
        self.call("Network.enable")
        self.call("Fetch.enable", patterns=[{"urlPattern": "*"}])
        self.call("Page.addScriptToEvaluateOnNewDocument", source=(
            "window.__dialogs = []; window.alert = m => window.__dialogs.push(String(m));"))
        self.call("Emulation.setDeviceMetricsOverride", width=width, height=height,
                  deviceScaleFactor=1, mobile=False)
        self.call("Page.navigate", url=url)
        self.wait_event("Page.loadEventFired")

    def screenshot(self, path: Path) -> Path:
        """A PNG of the whole page (beyond the viewport)."""
        size = self.call("Page.getLayoutMetrics")["cssContentSize"]
        shot = self.call("Page.captureScreenshot", format="png", captureBeyondViewport=True,
                         clip={"x": 0, "y": 0, "width": size["width"],
                               "height": min(size["height"], 16000), "scale": 1})
        path.write_bytes(base64.b64decode(shot["data"]))
        return path


@contextlib.contextmanager
def headless_page(profile: Path, *, timeout: float = 60.0) -> Iterator[Page]:
    """Start headless Chromium with a fresh profile and yield one attached page."""
    profile.mkdir(parents=True, exist_ok=True)
    proc = subprocess.Popen([chromium_executable(), *CHROMIUM_FLAGS,
                             f"--user-data-dir={profile}", "--remote-debugging-port=0",
                             "about:blank"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        port_file = profile / "DevToolsActivePort"
        deadline = time.monotonic() + timeout
        while not (port_file.exists() and len(port_file.read_text().splitlines()) >= 2):
            assert proc.poll() is None, f"chromium exited with {proc.returncode}"
            assert time.monotonic() < deadline, "chromium did not open its DevTools port"
            time.sleep(0.1)
        port, path = port_file.read_text().splitlines()[:2]
        ws = websocket.create_connection(f"ws://127.0.0.1:{port}{path}", timeout=timeout,
                                         suppress_origin=True)
        try:
            browser = Page(ws, session="")
            target = _browser_call(ws, browser, "Target.createTarget", url="about:blank")
            attached = _browser_call(ws, browser, "Target.attachToTarget",
                                     targetId=target["targetId"], flatten=True)
            yield Page(ws, attached["sessionId"])
        finally:
            ws.close()
    finally:
        end_process(proc)


def _browser_call(ws, page: Page, method: str, **params: Any) -> dict[str, Any]:
    msg_id = next(page.ids)
    ws.send(json.dumps({"id": msg_id, "method": method, "params": params}))
    while True:
        msg = json.loads(ws.recv())
        if msg.get("id") == msg_id:
            assert "error" not in msg, f"{method}: {msg['error']}"
            return msg["result"]
