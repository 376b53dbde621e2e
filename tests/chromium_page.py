"""Open a page in headless Chromium and read what it did: its console errors and uncaught
exceptions, the result of a script, and a screenshot. Chromium is driven over the DevTools
protocol on a pipe (--remote-debugging-pipe: JSON messages ended by NUL on fds 3 and 4), so
no websocket client and no network port are needed.

CHROMIUM (the environment) names the binary; else the first of chromium, chromium-browser,
google-chrome on PATH. WebGL without a GPU runs on SwiftShader (the flags below).
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--mute-audio",
         "--hide-scrollbars")


def chromium_binary() -> str | None:
    named = os.environ.get("CHROMIUM")
    if named:
        return shutil.which(named) or (named if Path(named).exists() else None)
    return next((p for p in map(shutil.which, NAMES) if p), None)


@dataclass
class PageRun:
    """What a page did: console errors and exceptions, the screenshot (PNG), evaluations."""

    errors: list[str] = field(default_factory=list)
    messages: list[str] = field(default_factory=list)  # every console line, for a failure
    screenshot: bytes = b""  # as loaded
    values: dict[str, Any] = field(default_factory=dict)
    shots: dict[str, bytes] = field(default_factory=dict)  # after each action
    probed: dict[str, Any] = field(default_factory=dict)  # after each action


class _Pipe:
    def __init__(self, binary: str, profile: str, width: int, height: int) -> None:
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()
        chrome = [binary, *FLAGS, f"--user-data-dir={profile}",
                  f"--window-size={width},{height}", "--remote-debugging-pipe", "about:blank"]
        # the protocol is on fds 3 (to Chromium) and 4 (from it): a one-line trampoline puts
        # the pipe ends there (no preexec_fn in a threaded test process)
        trampoline = (f"import os, sys; os.dup2({to_chrome_r}, 3); os.dup2({from_chrome_w}, 4);"
                      " os.execv(sys.argv[1], sys.argv[1:])")
        self.process = subprocess.Popen(
            [sys.executable, "-c", trampoline, *chrome], pass_fds=(to_chrome_r, from_chrome_w),
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict[str, Any]] = []

    def call(self, method: str, params: dict[str, Any] | None = None,
             session: str | None = None) -> dict[str, Any]:
        self._next_id += 1
        msg: dict[str, Any] = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._to_chrome, json.dumps(msg).encode() + b"\0")
        while True:
            answer = self.read()
            if answer.get("id") == self._next_id:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer.get("result", {})
            self.events.append(answer)

    def read(self) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            chunk = os.read(self._from_chrome, 1 << 20)
            if not chunk:
                raise EOFError("chromium closed the DevTools pipe")
            self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except (OSError, EOFError, RuntimeError):
            pass
        for fd in (self._to_chrome, self._from_chrome):
            try:
                os.close(fd)
            except OSError:
                pass
        try:
            self.process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def _describe(event: dict[str, Any]) -> tuple[str, bool] | None:
    """A console event as text and whether it is an error."""
    method, p = event.get("method"), event.get("params", {})
    if method == "Runtime.consoleAPICalled":
        text = " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", []))
        return f"console.{p.get('type')}: {text}", p.get("type") in ("error", "assert")
    if method == "Runtime.exceptionThrown":
        d = p.get("exceptionDetails", {})
        desc = d.get("exception", {}).get("description") or d.get("text", "")
        return f"uncaught: {desc} ({d.get('url', '')}:{d.get('lineNumber')})", True
    if method == "Log.entryAdded":
        e = p.get("entry", {})
        return f"log.{e.get('level')} ({e.get('source')}): {e.get('text')}", e.get(
            "level") == "error"
    return None


def open_page(url: str, wait_for: str = "true", evaluate: dict[str, str] | None = None,
              actions: dict[str, Any] | None = None, probe: str = "null",
              width: int = 1000, height: int = 800,
              timeout_s: float = 60.0, binary: str | None = None) -> PageRun:
    """Load `url`, wait until the script `wait_for` is true (or the time is up), evaluate
    each of `evaluate` (name: expression, JSON-able results), take a screenshot; then run
    each of `actions` (name: a script, or a list of DevTools (method, params)) and take a
    screenshot after each (`shots[name]`) and evaluate `probe` (`probed[name]`)."""
    binary = binary or chromium_binary()
    if binary is None:
        raise FileNotFoundError("no chromium binary")
    profile = tempfile.mkdtemp(prefix="dasper-chromium-")
    pipe = _Pipe(binary, profile, width, height)
    run = PageRun()
    try:
        target = pipe.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = pipe.call("Target.attachToTarget",
                            {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Runtime.enable", "Log.enable", "Page.enable"):
            pipe.call(domain, session=session)
        pipe.call("Emulation.setDeviceMetricsOverride", {"width": width, "height": height,
                  "deviceScaleFactor": 1, "mobile": False}, session=session)
        pipe.call("Page.navigate", {"url": url}, session=session)
        deadline = time.monotonic() + timeout_s
        while not any(e.get("method") == "Page.loadEventFired" for e in pipe.events):
            if time.monotonic() > deadline:
                raise TimeoutError(f"{url} did not load in {timeout_s} s")
            pipe.events.append(pipe.read())

        def value(expression: str) -> Any:
            got = pipe.call("Runtime.evaluate", {"expression": expression,
                            "returnByValue": True, "awaitPromise": True}, session=session)
            if "exceptionDetails" in got:
                raise RuntimeError(f"{expression}: {got['exceptionDetails']}")
            return got.get("result", {}).get("value")

        while not value(f"Boolean({wait_for})"):
            if time.monotonic() > deadline:
                break
            time.sleep(0.1)
        def screenshot() -> bytes:
            # two animation frames first: what was drawn is on the screen
            value("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
            shot = pipe.call("Page.captureScreenshot", {"format": "png"}, session=session)
            return base64.b64decode(shot["data"])

        for name, expression in (evaluate or {}).items():
            run.values[name] = value(expression)
        run.screenshot = screenshot()
        for name, action in (actions or {}).items():
            if isinstance(action, str):
                value(action)
            else:  # DevTools commands, e.g. ("Input.dispatchMouseEvent", {...})
                for method, params in action:
                    pipe.call(method, params, session=session)
            run.shots[name] = screenshot()
            run.probed[name] = value(probe)
    finally:
        pipe.close()
        shutil.rmtree(profile, ignore_errors=True)
    for event in pipe.events:
        described = _describe(event)
        if described:
            text, is_error = described
            run.messages.append(text)
            if is_error:
                run.errors.append(text)
    return run
