"""Notebook 07 served as a page by Voilà and driven in headless Chromium over the DevTools
protocol, for tests/test_explore.py (and the screenshot the docs show).

Why the DevTools protocol and not playwright: playwright drives its own browser builds, which
its installer downloads from outside the package registries (not reachable here); Debian's
Chromium speaks the protocol itself, over a websocket on 127.0.0.1, and websocket-client is one
small pure-Python package.
"""

from __future__ import annotations

import base64
import contextlib
import io
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "notebooks" / "07_explore.ipynb"
TEMPLATES = ROOT / "notebooks" / "jupyter"
"""The Jupyter data folder of the ``offline`` Voilà template (no CDN style sheets)."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(process: subprocess.Popen) -> None:
    """Kill ``process``'s own process group (started with start_new_session) and reap it."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)


def _wait_for_http(url: str, process: subprocess.Popen, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"the server exited with {process.returncode}")
        try:
            with urllib.request.urlopen(url, timeout=5):
                return
        except OSError:
            time.sleep(0.5)
    raise TimeoutError(f"{url} did not answer within {timeout:g} s")


@contextlib.contextmanager
def voila(folder: Path, horizon: float = 1.0) -> Iterator[str]:
    """Voilà serving notebook 07 (copied into ``folder``, where its kernel runs and writes) on
    127.0.0.1 at a free port; yields the page's URL, kills the server at the end."""
    shutil.copy(NOTEBOOK, folder / NOTEBOOK.name)
    port = free_port()
    env = dict(os.environ, HI_DURATION=str(horizon), HI_VIEWER="0", JUPYTER_PATH=str(TEMPLATES))
    process = subprocess.Popen(
        [sys.executable, "-m", "voila", NOTEBOOK.name, "--template=offline", f"--port={port}",
         "--no-browser", "--Voila.ip=127.0.0.1"],
        cwd=folder, env=env, stdout=subprocess.DEVNULL, stderr=open(folder / "voila.log", "w"),
        start_new_session=True)
    try:
        _wait_for_port(port, process, 120.0)    # a GET of the page would run the notebook
        yield f"http://127.0.0.1:{port}/"
    finally:
        _stop(process)


def _wait_for_port(port: int, process: subprocess.Popen, timeout: float) -> None:
    """Wait until the server listens on 127.0.0.1:``port``, without asking it for a page: each
    GET of Voilà's page starts a kernel and runs the notebook, and a probe that gave up on a
    slow one (a loaded machine) left that kernel running beside the browser's."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"the server exited with {process.returncode}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=5):
                return
        except OSError:
            time.sleep(0.5)
    raise TimeoutError(f"nothing listened on 127.0.0.1:{port} within {timeout:g} s")


class Browser:
    """Headless Chromium on a page, driven over its DevTools websocket."""

    def __init__(self, url: str, profile: Path, size: tuple[int, int] = (1400, 1100)) -> None:
        import websocket

        port = free_port()
        self.process = subprocess.Popen(
            ["chromium", "--headless", "--no-sandbox", f"--remote-debugging-port={port}",
             "--remote-debugging-address=127.0.0.1", f"--user-data-dir={profile}",
             f"--window-size={size[0]},{size[1]}", "--hide-scrollbars", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            _wait_for_http(f"http://127.0.0.1:{port}/json/version", self.process, 60.0)
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
                page = next(t for t in json.load(r) if t["type"] == "page")
            self.socket = websocket.create_connection(page["webSocketDebuggerUrl"],
                                                      timeout=60, suppress_origin=True)
            self._id = 0
            self.requests: list[str] = []
            self.call("Network.enable")
            self.call("Page.enable")
            self.call("Page.navigate", url=url)
        except BaseException:
            _stop(self.process)
            raise

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        """Send one command and return its result (events met meanwhile are recorded)."""
        self._id += 1
        self.socket.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            message = json.loads(self.socket.recv())
            if message.get("method") == "Network.requestWillBeSent":
                self.requests.append(message["params"]["request"]["url"])
            elif message.get("method") == "Network.webSocketCreated":
                self.requests.append(message["params"]["url"])
            if message.get("id") == self._id:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        return result.get("result", {}).get("value")

    def wait_for(self, expression: str, timeout: float) -> Any:
        """Poll ``expression`` until it is truthy; returns its value."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(0.5)
        raise TimeoutError(f"{expression} stayed false for {timeout:g} s")

    def screenshot(self) -> bytes:
        """The whole page as PNG."""
        return base64.b64decode(self.call("Page.captureScreenshot", format="png",
                                          captureBeyondViewport=True)["data"])

    def drag(self, x: float, y: float, dx: float) -> None:
        """Press the mouse at (x, y), move it by dx in steps, release it: a slider's drag."""
        self.call("Input.dispatchMouseEvent", type="mousePressed", x=x, y=y, button="left",
                  clickCount=1)
        for k in range(1, 11):
            self.call("Input.dispatchMouseEvent", type="mouseMoved", x=x + dx * k / 10, y=y,
                      button="left")
        self.call("Input.dispatchMouseEvent", type="mouseReleased", x=x + dx, y=y,
                  button="left", clickCount=1)

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.socket.close()
        _stop(self.process)


FIRST_PLOT = "document.querySelector('svg.hi-plot')"
EXPLORED_LINE = ("Array.from(document.querySelectorAll('svg.hi-plot')[0]"
                 ".querySelectorAll('polyline.explored')).map(p => p.getAttribute('points'))"
                 ".join('|')")


def changed_pixels(before: bytes, after: bytes, box: dict[str, float]) -> int:
    """How many pixels of the region ``box`` (CSS px: x, y, width, height) differ between two
    screenshots."""
    import numpy as np
    from PIL import Image

    def region(png: bytes) -> np.ndarray:
        image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)
        x, y = int(box["x"]), int(box["y"])
        return image[y:y + int(box["height"]), x:x + int(box["width"])]

    return int(np.count_nonzero(np.abs(region(before) - region(after)).sum(axis=2) > 30))


MODEL_NOT_FOUND = "Error displaying widget: model not found"
"""What the page shows in place of a panel whose widget state its front end did not get from
the kernel. Seen in .ci/run with the other marked tests loading both cores (both panels of
one page; the kernel had run every cell and was idle, and the page never recovered), never
with the machine otherwise quiet; Voilà's front end is known to fail so intermittently
(voila-dashboards/voila#1483). Loading the page again runs the notebook in a new kernel."""

LOADS = 3
"""Page loads :func:`drive` allows for :data:`MODEL_NOT_FOUND`."""


def _load_panels(browser: Browser, folder: Path) -> int:
    """Wait until the page draws the first panel's plot, loading it again (up to
    :data:`LOADS` loads in all) where it shows :data:`MODEL_NOT_FOUND`; returns the loads."""
    failed = f"document.body && document.body.innerText.includes({json.dumps(MODEL_NOT_FOUND)})"
    for load in range(1, LOADS + 1):
        try:
            drawn = browser.wait_for(f"({FIRST_PLOT} && {EXPLORED_LINE}) || ({failed} && '!')",
                                     600.0)
        except TimeoutError as err:                 # say what the page and the server showed
            page = browser.evaluate("document.body ? document.body.innerText : ''")
            log = (folder / "voila.log").read_text(errors="replace")
            raise TimeoutError(f"{err}; the page shows: {str(page)[-1500:]!r}; "
                               f"voila.log ends: {log[-1500:]!r}") from None
        if drawn != "!":
            return load
        browser.call("Page.reload", ignoreCache=True)
        browser.wait_for(f"!({failed})", 120.0)      # the new load's document, not the old
    raise AssertionError(f"the page showed {MODEL_NOT_FOUND!r} on each of {LOADS} loads")


def drive(folder: Path, screenshot: Path | None = None) -> dict[str, Any]:
    """Serve notebook 07, load it, drag the first slider (the surface's stiffness) 30 px right
    and report what changed: the explored line's points before and after, the pixels changed
    in the plot, the slider's readout before and after, every URL the page requested and the
    page loads it took (:func:`_load_panels`)."""
    with voila(folder) as url:
        browser = Browser(url, Path(tempfile.mkdtemp(dir=folder)))
        try:
            loads = _load_panels(browser, folder)
            box = browser.evaluate(f"JSON.parse(JSON.stringify({FIRST_PLOT}"
                                   ".getBoundingClientRect()))")
            before_points = browser.evaluate(EXPLORED_LINE)
            readout = "document.querySelector('.widget-readout').textContent"
            before_readout = browser.evaluate(readout)
            time.sleep(1.0)
            before = browser.screenshot()
            handle = browser.evaluate("JSON.parse(JSON.stringify(document.querySelector("
                                      "'.noUi-handle').getBoundingClientRect()))")
            browser.drag(handle["x"] + handle["width"] / 2, handle["y"] + handle["height"] / 2,
                         30.0)
            browser.wait_for(f"{EXPLORED_LINE} !== {json.dumps(before_points)}", 300.0)
            time.sleep(1.0)
            after = browser.screenshot()
            if screenshot is not None:
                screenshot.write_bytes(after)
            return {"points": (before_points, browser.evaluate(EXPLORED_LINE)),
                    "readout": (before_readout, browser.evaluate(readout)),
                    "changed_pixels": changed_pixels(before, after, box),
                    "box": box, "requests": list(browser.requests), "url": url,
                    "loads": loads}
        finally:
            browser.close()


if __name__ == "__main__":              # python tests/explore_page.py OUT.png
    with tempfile.TemporaryDirectory() as tmp:
        report = drive(Path(tmp), Path(sys.argv[1]) if len(sys.argv) > 1 else None)
        print(json.dumps({k: v for k, v in report.items() if k != "points"}, indent=1))
