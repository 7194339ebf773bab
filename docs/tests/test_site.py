"""The built docs site, opened in headless Chromium: the landing page, one guide page
with its build-time figure, and the API reference render.

Chromium is driven through the DevTools protocol over a pipe
(``--remote-debugging-pipe``: JSON messages separated by NUL bytes on file
descriptors 3 and 4), which needs no websocket library and no browser download; the
Makefile installs Chromium from the system's packages when it is missing. Run by
``make docs`` after the build: ``pytest docs/tests`` with ``DOCS_HTML`` pointing at
the built site (default ``docs/_build/html``).
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

SITE = Path(os.environ.get("DOCS_HTML", Path(__file__).resolve().parents[1] / "_build" / "html"))
BROWSER = shutil.which("chromium") or shutil.which("chromium-browser")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

pytestmark = [
    pytest.mark.skipif(not (SITE / "index.html").exists(), reason=f"no built site at {SITE} (run `make docs`)"),
]


class Browser:
    """A minimal DevTools-protocol client over Chromium's debugging pipe."""

    def __init__(self, executable: str) -> None:
        self._profile = tempfile.mkdtemp(prefix="docs-chromium-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()
        # The browser reads commands on fd 3 and writes replies on fd 4: bash puts
        # the pipe ends there and execs it (dash takes single-digit fds only).
        self._process = subprocess.Popen(
            [
                "bash",
                "-c",
                f'exec "$0" "$@" 3<&{to_browser_r} 4>&{from_browser_w}',
                executable,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-dev-shm-usage",
                "--no-first-run",
                "--allow-file-access-from-files",
                f"--user-data-dir={self._profile}",
                "--remote-debugging-pipe",
                "--window-size=1280,900",
                "about:blank",
            ],
            pass_fds=(to_browser_r, from_browser_w),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        self._session: str | None = None

    def _send(self, method: str, params: dict[str, Any] | None = None, session: bool = True) -> int:
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method, "params": params or {}}
        if session and self._session is not None:
            message["sessionId"] = self._session
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        return self._next_id

    def _read(self, timeout: float) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while b"\0" not in self._buffer:
            if time.monotonic() > deadline:
                raise TimeoutError("no reply from Chromium")
            chunk = os.read(self._from_browser, 1 << 16)
            if not chunk:
                raise RuntimeError("Chromium closed its debugging pipe")
            self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)  # type: ignore[no-any-return]

    def call(self, method: str, params: dict[str, Any] | None = None, *, session: bool = True,
             timeout: float = 60.0) -> dict[str, Any]:
        wanted = self._send(method, params, session)
        while True:
            message = self._read(timeout)
            if message.get("id") == wanted:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})  # type: ignore[no-any-return]

    def open_page(self) -> None:
        target = self.call("Target.createTarget", {"url": "about:blank"}, session=False)["targetId"]
        self._session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True},
                                  session=False)["sessionId"]
        self.call("Page.enable")
        self.call("Runtime.enable")

    def goto(self, url: str) -> None:
        self.call("Page.navigate", {"url": url})
        # Wait until the document and its images have loaded.
        for _ in range(600):
            if self.evaluate("document.readyState === 'complete' && "
                             "Array.from(document.images).every(i => i.complete)"):
                return
            time.sleep(0.05)
        raise TimeoutError(f"{url} did not finish loading")

    def evaluate(self, expression: str) -> Any:
        result = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True})
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self) -> bytes:
        return base64.b64decode(self.call("Page.captureScreenshot", {"format": "png"})["data"])

    def close(self) -> None:
        try:
            self.call("Browser.close", session=False, timeout=10)
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self._process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)
        shutil.rmtree(self._profile, ignore_errors=True)


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    if BROWSER is None:
        pytest.fail("chromium is not installed (make docs installs it with apt-get)")
    client = Browser(BROWSER)
    try:
        client.open_page()
        yield client
    finally:
        client.close()


def url(page: str) -> str:
    return (SITE / page).resolve().as_uri()


def test_landing_page_renders(browser: Browser, tmp_path: Path) -> None:
    browser.goto(url("index.html"))
    assert "diffdrive" in browser.evaluate("document.title")
    assert browser.evaluate("document.querySelector('h1').textContent").startswith("diffdrive")
    # The table of contents links every guide, and the rustdoc link resolves.
    links = browser.evaluate("Array.from(document.querySelectorAll('a')).map(a => a.getAttribute('href'))")
    for guide in ("motor", "pwm", "battery", "dynamics", "kinematics", "master-slave", "hand-point", "uav",
                  "inductive-motor", "battery-load"):
        assert f"guide/{guide}.html" in links, guide
    assert "rustdoc/diffdrive/index.html" in links
    assert (SITE / "rustdoc" / "diffdrive" / "index.html").exists()
    shot = browser.screenshot()
    assert shot.startswith(PNG_MAGIC) and len(shot) > 20_000
    (tmp_path / "index.png").write_bytes(shot)


def test_a_guide_page_shows_its_figure(browser: Browser) -> None:
    browser.goto(url("guide/pwm.html"))
    assert "Pulse-width modulation" in browser.evaluate("document.querySelector('h1').textContent")
    images = browser.evaluate(
        "Array.from(document.images).filter(i => i.src.endsWith('.png'))"
        ".map(i => [i.getAttribute('src'), i.naturalWidth, i.naturalHeight])"
    )
    # The build ran the page's code and embedded the figures it drew; the browser
    # decoded them (a missing or broken image has a natural width of 0).
    assert len(images) >= 2, images
    for src, width, height in images:
        assert width > 300 and height > 150, (src, width, height)
    # The code that drew them is on the page.
    assert "compare_pwm" in browser.evaluate("document.body.innerText")


def test_the_api_reference_renders(browser: Browser) -> None:
    browser.goto(url("api.html"))
    ids = set(browser.evaluate("Array.from(document.querySelectorAll('dt[id]')).map(d => d.id)"))
    for needed in ("diffdrive.rollout", "diffdrive.rollout_closed_loop", "diffdrive.DcMotor",
                   "diffdrive.DcMotor.k1", "diffdrive.plot.plot_path"):
        assert needed in ids, needed
    text = browser.evaluate("document.getElementById('diffdrive.rollout').parentElement.textContent")
    # The contract from the docstring, as napoleon's fields (shapes, errors).
    assert "(N, T + 1, nx)" in text and "Raises" in text and "ParameterError" in text
