"""Headless Chromium for the tests, driven through the DevTools protocol over a pipe
(``--remote-debugging-pipe``: JSON messages ended by a NUL byte on file descriptors 3 and
4), with no package beyond the standard library.

One browser serves a test: ``page.goto(url)``, ``page.screenshot(path)`` (PNG pixels as
an (H, W, 3) uint8 array), ``page.evaluate(js)``, and ``page.wait_for(predicate)``, which
polls screenshots until the predicate holds. WebGL runs on SwiftShader. The network is
off: every host but 127.0.0.1 goes through a proxy that does not exist, and names resolve
to nothing; ``file://`` pages load.
"""

from __future__ import annotations

import base64
import fcntl
import io
import json
import os
import select
import shutil
import subprocess
import tempfile
import time

import numpy as np


def find() -> str | None:
    """The Chromium binary itself (Debian's /usr/bin/chromium wrapper adds flags of its
    own), or None."""
    for c in ("/usr/lib/chromium/chromium", "chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = c if os.path.isabs(c) else shutil.which(c)
        if path and os.access(path, os.X_OK):
            return path
    return None


class Browser:
    """A headless Chromium with one page of ``size`` (width, height) pixels."""

    def __init__(self, size=(960, 640), timeout: float = 60.0):
        binary = find()
        if binary is None:
            raise RuntimeError("Chromium not found")
        self.size = size
        self.timeout = timeout
        self._profile = tempfile.TemporaryDirectory(prefix="robodyn-chromium-")
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()
        # Out of the way of 3 and 4, which the child's copies take.
        high_r = fcntl.fcntl(to_child_r, fcntl.F_DUPFD, 10)
        high_w = fcntl.fcntl(from_child_w, fcntl.F_DUPFD, 10)
        os.close(to_child_r)
        os.close(from_child_w)

        cmd = [
            binary,
            "--headless",
            "--remote-debugging-pipe",
            "--no-sandbox",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--hide-scrollbars",
            "--mute-audio",
            "--no-first-run",
            "--no-default-browser-check",
            "--disable-extensions",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--proxy-server=127.0.0.1:9",
            "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
            "--allow-file-access-from-files",
            f"--user-data-dir={self._profile.name}",
            f"--window-size={size[0]},{size[1]}",
            "about:blank",
        ]
        self._log = open(os.path.join(self._profile.name, "stderr.log"), "wb")
        # bash moves the pipe's ends to 3 and 4 and starts Chromium: no preexec_fn, so
        # that the child is spawned without a fork of this (perhaps multithreaded) process.
        remap = f'exec "$0" "$@" 3<&{high_r} 4>&{high_w} {high_r}<&- {high_w}>&-'
        self._proc = subprocess.Popen(
            [shutil.which("bash") or "/bin/bash", "-c", remap, *cmd],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=self._log,
            pass_fds=(high_r, high_w),
        )
        os.close(high_r)
        os.close(high_w)
        self._buffer = b""
        self._next_id = 0
        self._events: list[dict] = []
        try:
            targets = self.call("Target.getTargets")["targetInfos"]
            page = next(t for t in targets if t["type"] == "page")
            self._session = self.call("Target.attachToTarget", targetId=page["targetId"], flatten=True)["sessionId"]
            self.call("Page.enable", session=True)
            self.call("Runtime.enable", session=True)
            self.call(
                "Emulation.setDeviceMetricsOverride", session=True, width=size[0], height=size[1], deviceScaleFactor=1, mobile=False
            )
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ the protocol

    def _send(self, message: dict) -> None:
        data = json.dumps(message).encode() + b"\0"
        while data:
            n = os.write(self._to_child, data)
            data = data[n:]

    def _receive(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("Chromium did not answer in time")
            ready, _, _ = select.select([self._from_child], [], [], left)
            if ready:
                chunk = os.read(self._from_child, 1 << 20)
                if not chunk:
                    raise RuntimeError(f"Chromium exited: {self._stderr()}")
                self._buffer += chunk
        message, _, self._buffer = self._buffer.partition(b"\0")
        return json.loads(message)

    def call(self, method: str, session: bool = False, timeout: float | None = None, **params):
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = self._session
        self._send(message)
        deadline = time.monotonic() + (timeout or self.timeout)
        while True:
            reply = self._receive(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self._events.append(reply)

    def _stderr(self) -> str:
        try:
            with open(self._log.name, "rb") as f:
                return f.read().decode(errors="replace")[-3000:]
        except OSError:
            return ""

    # ------------------------------------------------------------------ the page

    def goto(self, url: str, timeout: float | None = None) -> None:
        """Opens ``url`` and waits for its load event."""
        self._events = [e for e in self._events if e.get("method") != "Page.loadEventFired"]
        self.call("Page.navigate", session=True, url=url)
        deadline = time.monotonic() + (timeout or self.timeout)
        while not any(e.get("method") == "Page.loadEventFired" for e in self._events):
            self._events.append(self._receive(deadline))

    def evaluate(self, expression: str, timeout: float | None = None):
        """The value of a JavaScript expression in the page (awaited if a promise)."""
        result = self.call(
            "Runtime.evaluate", session=True, timeout=timeout, expression=expression, returnByValue=True, awaitPromise=True
        )
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self, path=None) -> np.ndarray:
        """The page's pixels, (H, W, 3) uint8; also written to ``path`` as PNG."""
        from PIL import Image

        data = base64.b64decode(self.call("Page.captureScreenshot", session=True, format="png")["data"])
        if path is not None:
            os.makedirs(os.path.dirname(os.fspath(path)) or ".", exist_ok=True)
            with open(path, "wb") as f:
                f.write(data)
        return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))

    def wait_for(self, ready, timeout: float | None = None, every: float = 0.5, path=None, stable: bool = True) -> np.ndarray:
        """Screenshots every ``every`` seconds until ``ready(image)`` holds (and, with
        ``stable``, the page looks the same as on the screenshot before: a scene that is
        still arriving is not taken for the final one); returns that image (the last one,
        after ``timeout`` seconds, if it never does)."""
        deadline = time.monotonic() + (timeout or self.timeout)
        previous = None
        while True:
            image = self.screenshot(path)
            if ready(image):
                same = previous is not None and (np.abs(image.astype(int) - previous.astype(int)) > 8).mean() < 1e-4
                if not stable or same:
                    return image
            if time.monotonic() > deadline:
                return image
            previous = image
            time.sleep(every)

    def close(self) -> None:
        proc = getattr(self, "_proc", None)
        if proc is not None and proc.poll() is None:
            try:
                self._send({"id": 0, "method": "Browser.close", "params": {}})
                proc.wait(timeout=10)
            except Exception:
                proc.kill()
                proc.wait(timeout=10)
        for fd in (getattr(self, "_to_child", None), getattr(self, "_from_child", None)):
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
        if getattr(self, "_log", None) is not None:
            self._log.close()
        self._profile.cleanup()

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
