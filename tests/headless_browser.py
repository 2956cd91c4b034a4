"""Open a page in headless Chromium and report what a reader's browser makes of it, over the DevTools protocol
on ``--remote-debugging-pipe`` (JSON messages ending in a NUL byte, read by the browser on file descriptor 3 and
written on 4; no package beyond the browser): console errors, uncaught exceptions and error log entries (a
resource that failed to load), every image as decoded, and a screenshot of the whole page.

Chromium is Debian's ``chromium`` package, installed by ``make test`` (Makefile) when it is missing."""

import base64
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

WINDOW = (1200, 900)
# Each <img> decoded (img.decode() rejects an image the browser cannot decode), its intrinsic size and its box in
# page pixels; the id of the <figure> that holds it.
IMAGES_JS = """Promise.all(Array.from(document.images, img => img.decode().then(() => true, () => false).then(ok => {
  const r = img.getBoundingClientRect();
  return {figure: img.closest('figure') ? img.closest('figure').id : '', decoded: ok, width: img.naturalWidth,
          height: img.naturalHeight, box: [r.left + window.scrollX, r.top + window.scrollY, r.width, r.height]};
})))"""
# Exec chromium with the two pipe ends on descriptors 3 and 4, whatever numbers they have here.
EXEC_ON_FDS_3_4 = "import os, sys; os.dup2(int(sys.argv[1]), 3); os.dup2(int(sys.argv[2]), 4); os.execv(sys.argv[3], sys.argv[3:])"


def chromium():
    """The Chromium executable, or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


@dataclass
class PageLoad:
    title: str
    errors: list  # console errors, uncaught exceptions and error log entries, as text
    images: list  # dicts: figure, decoded, width, height, box (x, y, w, h in page pixels)
    screenshot: np.ndarray  # BGR, the whole page at one page pixel per image pixel


class DevTools:
    """One headless Chromium process and its DevTools pipe."""

    def __init__(self, profile, timeout):
        self.timeout = timeout
        to_browser, self._write = os.pipe()
        self._read, from_browser = os.pipe()
        self.log = open(Path(profile) / "chromium.log", "wb")
        args = [chromium(), "--headless", "--disable-gpu", "--no-sandbox", "--remote-debugging-pipe",
                f"--user-data-dir={profile}", "--no-first-run", "--no-default-browser-check", "--hide-scrollbars",
                "--mute-audio", f"--window-size={WINDOW[0]},{WINDOW[1]}", "about:blank"]  # fmt: skip
        self.process = subprocess.Popen([sys.executable, "-c", EXEC_ON_FDS_3_4, str(to_browser), str(from_browser),
                                         *args], pass_fds=(to_browser, from_browser), stdin=subprocess.DEVNULL,
                                        stdout=self.log, stderr=self.log)  # fmt: skip
        os.close(to_browser)
        os.close(from_browser)
        self._buffer, self._next_id, self.events = b"", 0, []

    def log_tail(self, lines=20):
        self.log.flush()
        return "\n".join(Path(self.log.name).read_text(errors="replace").splitlines()[-lines:])

    def _message(self, deadline):
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._read], [], [], left)[0]:
                raise TimeoutError(f"chromium did not answer within {self.timeout} s; its log:\n{self.log_tail()}")
            chunk = os.read(self._read, 1 << 20)
            if not chunk:
                raise RuntimeError(f"chromium closed its DevTools pipe (exit {self.process.poll()}); its log:\n"
                                   f"{self.log_tail()}")  # fmt: skip
            self._buffer += chunk
        text, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(text)

    def send(self, method, session=None, **params):
        """Send a command and wait for its result; events that arrive meanwhile are kept in ``events``."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        os.write(self._write, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._message(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"DevTools {method}: {reply['error']}")
                return reply["result"]
            self.events.append(reply)

    def wait_for(self, method):
        deadline = time.monotonic() + self.timeout
        while not any(e.get("method") == method for e in self.events):
            self.events.append(self._message(deadline))

    def close(self):
        try:
            self.send("Browser.close")
        except (OSError, RuntimeError, TimeoutError):
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        os.close(self._write)
        os.close(self._read)
        self.log.close()


def _error_texts(events):
    errors = []
    for e in events:
        method, params = e.get("method"), e.get("params", {})
        if method == "Runtime.exceptionThrown":
            details = params["exceptionDetails"]
            errors.append("uncaught: " + details.get("exception", {}).get("description", details.get("text", "")))
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            errors.append("console: " + " ".join(str(a.get("value", a.get("description", ""))) for a in params["args"]))
        elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
            errors.append(f"log ({params['entry'].get('source')}): {params['entry'].get('text')}")
    return errors


def load_page(path, timeout=60.0):
    """Open the file ``path`` in a fresh headless Chromium; returns its PageLoad."""
    url = Path(path).resolve().as_uri()
    with tempfile.TemporaryDirectory(prefix="slamlens-chromium-") as profile:
        tools = DevTools(profile, timeout)
        try:
            target = tools.send("Target.createTarget", url="about:blank")["targetId"]
            session = tools.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
            for domain in ("Page", "Runtime", "Log"):
                tools.send(f"{domain}.enable", session)
            tools.send("Page.navigate", session, url=url)
            tools.wait_for("Page.loadEventFired")
            images = tools.send("Runtime.evaluate", session, expression=IMAGES_JS, awaitPromise=True,
                                returnByValue=True)["result"]["value"]  # fmt: skip
            title = tools.send("Runtime.evaluate", session, expression="document.title",
                               returnByValue=True)["result"]["value"]  # fmt: skip
            size = tools.send("Page.getLayoutMetrics", session)["cssContentSize"]
            clip = {"x": 0, "y": 0, "width": size["width"], "height": size["height"], "scale": 1}
            shot = tools.send("Page.captureScreenshot", session, format="png", clip=clip,
                              captureBeyondViewport=True)["data"]  # fmt: skip
        finally:
            tools.close()
    screenshot = cv2.imdecode(np.frombuffer(base64.b64decode(shot), np.uint8), cv2.IMREAD_COLOR)
    return PageLoad(title=title, errors=_error_texts(tools.events), images=images, screenshot=screenshot)
