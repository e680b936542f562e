"""Headless Chromium driven over the DevTools protocol (websockets), for page tests.

`Browser.load(url)` opens the page in a fresh tab, waits for its load event, and returns
what a reader needs: console errors and uncaught exceptions, a full-page PNG screenshot,
and the page-space boxes of chosen elements. Chromium comes from Debian's package
(`make test` installs it); without it the test fails with that instruction.
"""

from __future__ import annotations

import base64
import itertools
import json
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from websockets.sync.client import connect

STARTUP_S = 60.0
STEP_S = 60.0


def chromium() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        raise AssertionError(
            "chromium not found: `make test` installs it (apt-get install chromium, as root)"
        )
    return path


@dataclass
class Page:
    errors: list[str] = field(default_factory=list)  # console errors, exceptions, log errors
    screenshot: bytes = b""
    boxes: dict[str, list[dict[str, float]]] = field(default_factory=dict)  # selector -> rects
    facts: Any = None  # the value of the `probe` expression


class Browser:
    def __init__(self) -> None:
        self._profile = tempfile.TemporaryDirectory(prefix="swerve-chromium-")
        command = [
            chromium(), "--headless=new", "--no-sandbox", "--disable-gpu",
            "--no-first-run", "--no-default-browser-check", "--disable-extensions",
            "--remote-debugging-port=0", f"--user-data-dir={self._profile.name}",
            "about:blank",
        ]  # fmt: skip
        self._process = subprocess.Popen(
            command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        port_file = Path(self._profile.name) / "DevToolsActivePort"
        deadline = time.monotonic() + STARTUP_S
        while not (port_file.exists() and len(port_file.read_text().split()) >= 2):
            if self._process.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise AssertionError("chromium did not start its DevTools endpoint")
            time.sleep(0.05)
        port, path = port_file.read_text().split()[:2]
        self._ws = connect(f"ws://127.0.0.1:{port}{path}", max_size=None, open_timeout=STEP_S)
        self._ids = itertools.count(1)

    def _call(self, method: str, params: dict | None = None, session: str | None = None,
              events: list | None = None) -> dict:  # fmt: skip
        """Send one command and wait for its answer; events seen meanwhile go to `events`."""
        ident = next(self._ids)
        message: dict[str, Any] = {"id": ident, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        self._ws.send(json.dumps(message))
        deadline = time.monotonic() + STEP_S
        while time.monotonic() < deadline:
            reply = json.loads(self._ws.recv(timeout=max(deadline - time.monotonic(), 0.01)))
            if reply.get("id") == ident:
                if "error" in reply:
                    raise AssertionError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            if events is not None and "method" in reply:
                events.append(reply)
        raise AssertionError(f"{method}: no answer within {STEP_S} s")

    def load(self, url: str, selectors: tuple[str, ...] = (), probe: str = "null") -> Page:
        events: list[dict] = []
        target = self._call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self._call("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"
        ]
        for domain in ("Page", "Runtime", "Log"):
            self._call(f"{domain}.enable", session=session, events=events)
        self._call(
            "Emulation.setDeviceMetricsOverride",
            {"width": 1280, "height": 900, "deviceScaleFactor": 1, "mobile": False},
            session=session,
        )
        self._call("Page.navigate", {"url": url}, session=session, events=events)
        deadline = time.monotonic() + STEP_S
        while not any(e["method"] == "Page.loadEventFired" for e in events):
            if time.monotonic() > deadline:
                raise AssertionError(f"{url}: no load event within {STEP_S} s")
            events.append(json.loads(self._ws.recv(timeout=STEP_S)))
        page = Page()
        page.facts = self._evaluate(probe, session, events)
        height = self._evaluate("document.documentElement.scrollHeight", session, events)
        self._call(
            "Emulation.setDeviceMetricsOverride",
            {"width": 1280, "height": int(height), "deviceScaleFactor": 1, "mobile": False},
            session=session,
            events=events,
        )
        for selector in selectors:
            page.boxes[selector] = self._evaluate(
                f"Array.from(document.querySelectorAll({json.dumps(selector)})).map(e => {{"
                "const r = e.getBoundingClientRect();"
                "return {x: r.x + scrollX, y: r.y + scrollY, width: r.width, height: r.height};})",
                session,
                events,
            )
        shot = self._call(
            "Page.captureScreenshot", {"format": "png"}, session=session, events=events
        )
        page.screenshot = base64.b64decode(shot["data"])
        self._call("Target.closeTarget", {"targetId": target}, events=events)
        page.errors = _errors(events)
        return page

    def _evaluate(self, expression: str, session: str, events: list) -> Any:
        result = self._call(
            "Runtime.evaluate",
            {"expression": expression, "returnByValue": True},
            session=session,
            events=events,
        )
        return result["result"].get("value")

    def close(self) -> None:
        if hasattr(self, "_ws"):
            self._ws.close()
        if self._process.poll() is None:
            self._process.terminate()
            try:
                self._process.wait(10)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait(10)
        self._profile.cleanup()

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _errors(events: list[dict]) -> list[str]:
    out = []
    for event in events:
        method, params = event["method"], event.get("params", {})
        if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            out.append(" ".join(str(a.get("value", a.get("description"))) for a in params["args"]))
        elif method == "Runtime.exceptionThrown":
            out.append(params["exceptionDetails"].get("text", "exception"))
        elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
            entry = params["entry"]
            out.append(f"{entry.get('source')}: {entry.get('text')} {entry.get('url', '')}")
    return out
