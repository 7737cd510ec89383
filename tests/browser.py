"""A page opened in a real headless browser: Debian's Chromium (/usr/bin/chromium: installed with
apt-get by .ci/run, and by the first page test itself where it is missing and the tests run as
root, so the README's `pytest` needs no step of its own) driven by Playwright's Python package, with a fresh profile and no network
service of its own (no updates, no sync, no QUIC), as a user opens a results folder's index.html.

open_page(path) loads the file and returns what a test asserts on: the console's errors, the
page's uncaught exceptions, dialogs opened (alert() from a name that escaped), every image's
naturalWidth, the body's text and how many canvases Bokeh drew.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


#: The drawn canvases (width > 0) of the page, looked for through every shadow root.
CANVASES = """() => {
    const walk = root => [...root.querySelectorAll('*')].reduce((n, element) =>
        n + (element.tagName === 'CANVAS' && element.width > 0 ? 1 : 0)
          + (element.shadowRoot ? walk(element.shadowRoot) : 0), 0);
    return walk(document);
}"""


@dataclass
class OpenedPage:
    console_errors: list[str] = field(default_factory=list)
    page_errors: list[str] = field(default_factory=list)
    dialogs: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)     # every URL fetched other than the page itself
    image_widths: dict[str, int] = field(default_factory=dict)
    text: str = ""
    bokeh_canvases: int = 0


def ensure_chromium() -> None:
    """Debian's Chromium at CHROMIUM, installed with apt-get when missing (as root); otherwise an
    error that says how to install it (Playwright's own browser download fails on a closed network)."""
    if Path(CHROMIUM).exists():
        return
    if os.geteuid() == 0 and shutil.which("apt-get"):
        quiet = {"stdout": subprocess.DEVNULL, "env": {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}}
        subprocess.run(["apt-get", "update", "-qq"], check=True, **quiet)
        subprocess.run(["apt-get", "install", "-y", "-qq", "chromium"], check=True, **quiet)
    if not Path(CHROMIUM).exists():
        raise RuntimeError(f"the page tests need Debian's Chromium at {CHROMIUM}: apt-get install chromium")


def open_page(path: Path, wait_for_bokeh: int = 0, then=None) -> OpenedPage:
    """Load `path` in headless Chromium; wait_for_bokeh: how many drawn canvases to wait for; then:
    a function given the Playwright page to act on it (choose from a list, say) before the checks."""
    from playwright.sync_api import sync_playwright

    ensure_chromium()
    found = OpenedPage()
    url = Path(path).resolve().as_uri()
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=ARGS)
        try:
            page = context.new_page()
            page.on("console", lambda message: message.type == "error" and found.console_errors.append(message.text))
            page.on("pageerror", lambda error: found.page_errors.append(str(error)))
            page.on("request", lambda request: request.url != url and not request.url.startswith("data:")
                    and found.requests.append(request.url))

            def dialog(opened) -> None:
                found.dialogs.append(opened.message)
                opened.dismiss()

            page.on("dialog", dialog)
            page.goto(url, wait_until="load")
            if wait_for_bokeh:
                # Bokeh draws each plot into canvases inside its elements' shadow roots
                page.wait_for_function(f"n => ({CANVASES})() >= n", arg=wait_for_bokeh, timeout=30000)
                found.bokeh_canvases = page.evaluate(CANVASES)
            if then is not None:
                then(page)
            found.image_widths = page.evaluate(
                "() => Object.fromEntries([...document.images].map((image, i) => "
                "[image.alt || String(i), image.complete ? image.naturalWidth : 0]))")
            found.text = page.inner_text("body")
        finally:
            context.close()
    return found
