"""Headless Chromium (the system package) driven over the DevTools protocol, to check the book.

    python -m study.report.browser screenshot PAGE.html OUT.png [--width 1280 --height 900]

No browser is downloaded: `chromium` must be on PATH (Debian: `apt-get install -y chromium`).
The protocol runs over a pipe (`--remote-debugging-pipe`: JSON messages ended by NUL on
file descriptors 3 and 4), so no port is opened and no extra client library is needed.
A page check loads a page, waits for its load event, and reports console errors and
uncaught exceptions, images that failed to load, and any request that left the machine.
"""

from __future__ import annotations

import argparse
import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

INSTALL_HINT = "apt-get install -y chromium"
CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
LOCAL_SCHEMES = ("file:", "data:", "blob:", "about:", "chrome", "devtools:")


class BrowserMissing(RuntimeError):
    """No Chromium on PATH; the message says how to install it."""


def find_chromium() -> str:
    for name in CANDIDATES:
        if path := shutil.which(name):
            return path
    raise BrowserMissing(f"headless Chromium is needed to test the book and none is on PATH: {INSTALL_HINT}")


@dataclass
class PageReport:
    """What a page did while it loaded: errors, images, and requests to anywhere but this machine."""

    url: str
    errors: list[str] = field(default_factory=list)
    images: list[dict] = field(default_factory=list)
    remote: list[str] = field(default_factory=list)

    @property
    def broken_images(self) -> list[str]:
        return [i["src"] for i in self.images if not i["ok"]]


class Chromium:
    """One headless browser process and a flat DevTools session on one tab."""

    def __init__(self, binary: str, width: int = 1280, height: int = 900, timeout: float = 30.0) -> None:
        self.timeout, self._next, self._buffer, self.events = timeout, 0, b"", []
        self._profile = tempfile.TemporaryDirectory(prefix="demo-audit-chromium-")
        self._log = Path(self._profile.name) / "chromium.log"
        to_browser, self._out = os.pipe()
        self._in, from_browser = os.pipe()
        # the browser's ends, moved above 3 and 4 so that mapping them onto 3 and 4 cannot clobber them
        to_browser, from_browser = (_above(fd, 10) for fd in (to_browser, from_browser))
        flags = [
            "--headless",
            "--remote-debugging-pipe",
            "--no-sandbox",  # CI runs as root, where Chromium's sandbox refuses to start
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--no-first-run",
            "--no-default-browser-check",
            "--disable-background-networking",
            "--disable-component-update",
            "--hide-scrollbars",
            f"--user-data-dir={self._profile.name}",
            f"--window-size={width},{height}",
            "about:blank",
        ]
        # bash (dash takes single-digit descriptors only) maps our ends onto the 3 and 4 the protocol uses
        script = f'exec "$0" "$@" 3<&{to_browser} 4>&{from_browser}'
        with open(self._log, "wb") as log:  # the child keeps its own copy; read back on a crash
            self.proc = subprocess.Popen(
                ["/bin/bash", "-c", script, binary, *flags],
                pass_fds=(to_browser, from_browser),
                stdout=subprocess.DEVNULL,
                stderr=log,
            )
        os.close(to_browser)
        os.close(from_browser)
        try:
            target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
            reply = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})
            self.session = reply["sessionId"]
            for domain in ("Page", "Runtime", "Log", "Network"):
                self.call(f"{domain}.enable", session=True)
            self.call("Emulation.setDeviceMetricsOverride", self._metrics(width, height), session=True)
        except BaseException:
            self.close()  # never leave a browser behind
            raise

    @staticmethod
    def _metrics(width: int, height: int) -> dict:
        return {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}

    def _send(self, message: dict) -> None:
        os.write(self._out, json.dumps(message).encode() + b"\0")

    def _receive(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._in], [], [], left)[0]:
                raise TimeoutError(f"Chromium did not answer within {self.timeout:.0f} s")
            chunk = os.read(self._in, 1 << 20)
            if not chunk:
                log = self._log.read_text(errors="replace")[-2000:] if self._log.exists() else ""
                raise RuntimeError(f"Chromium closed the DevTools pipe (crashed or could not start):\n{log}")
            self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)

    def call(self, method: str, params: dict | None = None, session: bool = False) -> dict:
        """Send one command and return its result; events that arrive meanwhile are kept."""
        self._next += 1
        message = {"id": self._next, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = self.session
        self._send(message)
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._receive(deadline)
            if reply.get("id") == self._next:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error'].get('message')}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_for(self, event: str) -> dict:
        deadline = time.monotonic() + self.timeout
        seen = len(self.events)
        while True:
            for message in self.events[seen:]:
                if message.get("method") == event:
                    return message
            seen = len(self.events)
            self.events.append(self._receive(deadline))

    def evaluate(self, expression: str) -> object:
        """The JSON value of a JavaScript expression in the page (awaiting a promise)."""
        params = {"expression": expression, "returnByValue": True, "awaitPromise": True}
        result = self.call("Runtime.evaluate", params, session=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"page script failed: {result['exceptionDetails'].get('text')}")
        return result["result"].get("value")

    def open(self, url: str) -> PageReport:
        """Navigate, wait for the load event and for images to settle; report what went wrong."""
        self.events.clear()
        self.call("Page.navigate", {"url": url}, session=True)
        self.wait_for("Page.loadEventFired")
        images = self.evaluate(IMAGES_JS)
        return PageReport(url, _errors(self.events), images, _remote_requests(self.events))

    def click(self, x: float, y: float) -> None:
        """A real left click (press and release) at page coordinates of the viewport."""
        for kind in ("mousePressed", "mouseReleased"):
            params = {"type": kind, "x": x, "y": y, "button": "left", "clickCount": 1}
            self.call("Input.dispatchMouseEvent", params, session=True)

    def screenshot(self, path: Path) -> Path:
        data = self.call("Page.captureScreenshot", {"format": "png"}, session=True)["data"]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(base64.b64decode(data))
        return path

    def close(self) -> None:
        try:
            self._send({"id": self._next + 1, "method": "Browser.close", "params": {}})
            self.proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait()
        finally:
            for fd in (self._in, self._out):
                try:
                    os.close(fd)
                except OSError:
                    pass
            self._profile.cleanup()


def _above(fd: int, low: int) -> int:
    """`fd` duplicated to the lowest free descriptor >= `low` (inheritable), the original closed."""
    moved = fcntl.fcntl(fd, fcntl.F_DUPFD, low)
    os.close(fd)
    return moved


IMAGES_JS = """(async () => {
  const imgs = Array.from(document.images);
  await Promise.all(imgs.map(i => i.decode().catch(() => null)));
  return imgs.map(i => ({src: i.currentSrc || i.src, ok: i.complete && i.naturalWidth > 0,
                         inFigure: !!i.closest('figure')}));
})()"""


def _errors(events: list[dict]) -> list[str]:
    """Console errors, uncaught exceptions and failed resource loads, as one-line messages."""
    out = []
    for e in events:
        method, p = e.get("method"), e.get("params", {})
        if method == "Runtime.exceptionThrown":
            details = p.get("exceptionDetails", {})
            out.append(f"exception: {details.get('exception', {}).get('description') or details.get('text')}")
        elif method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            out.append("console: " + " ".join(str(a.get("value", a.get("description"))) for a in p["args"]))
        elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            out.append(f"log: {p['entry'].get('text')} {p['entry'].get('url', '')}".strip())
    return out


def _remote_requests(events: list[dict]) -> list[str]:
    urls = (e["params"]["request"]["url"] for e in events if e.get("method") == "Network.requestWillBeSent")
    return [u for u in urls if not u.startswith(LOCAL_SCHEMES)]


@contextmanager
def chromium(width: int = 1280, height: int = 900) -> Iterator[Chromium]:
    browser = Chromium(find_chromium(), width, height)
    try:
        yield browser
    finally:
        browser.close()


def main(argv: list[str] | None = None) -> int:
    fmt = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=fmt)
    sub = parser.add_subparsers(dest="command", required=True)
    shot = sub.add_parser("screenshot", help="a PNG of one page")
    shot.add_argument("page", type=Path)
    shot.add_argument("png", type=Path)
    shot.add_argument("--width", type=int, default=1280)
    shot.add_argument("--height", type=int, default=900)
    args = parser.parse_args(argv)
    if not args.page.exists():
        print(f"error: {args.page} does not exist; build the book first (make notebooks)", file=sys.stderr)
        return 2
    try:
        with chromium(args.width, args.height) as browser:
            report = browser.open(args.page.resolve().as_uri())
            browser.screenshot(args.png)
    except BrowserMissing as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for error in report.errors:
        print(f"page error: {error}", file=sys.stderr)
    print(args.png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
