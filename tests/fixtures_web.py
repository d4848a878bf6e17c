"""Browser fixtures for the editor tests (tests/test_browser_*.py, test_web_modules.py).

A pytest plugin (see conftest.py), so one Chromium serves the whole session. Debian's
/usr/bin/chromium is used (no downloaded browser builds); where it is missing the tests skip
locally and fail in CI (``skip_or_fail``).

``editor``: the editor against the real server (``live_server``), one page for each test module,
every test starting from a reloaded editor with empty localStorage; ``session``: that page, the
log of its errors and requests, and the server's URL. The helpers that drive the page are in
tests/editor_page.py.
"""

import functools
import http.server
import os
import threading
from pathlib import Path
from typing import ClassVar

import pytest

from tests.conftest import skip_or_fail
from tests.editor_page import BLANK, TIMEOUT_MS, VIEWPORT, wait_settled

CHROMIUM = os.environ.get("SHADE_TABLE_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
WEB_ROOT = Path(__file__).resolve().parents[1] / "web"


@pytest.fixture(scope="session")
def chromium():
    """One headless Debian Chromium for the whole session."""
    if not Path(CHROMIUM).exists():
        skip_or_fail(f"Chromium not found at {CHROMIUM} (apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        skip_or_fail("playwright is not installed (pip install -e .[test])")
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    extensions_map: ClassVar[dict] = {
        **http.server.SimpleHTTPRequestHandler.extensions_map,
        ".js": "text/javascript",
    }

    def do_GET(self):
        if self.path.startswith("/__blank__"):
            body = b"<!doctype html><meta charset=utf-8><title>modules</title>"
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)
            return
        super().do_GET()

    def log_message(self, *args):
        pass


@pytest.fixture(scope="session")
def static_web():
    """web/ over plain HTTP on 127.0.0.1 (ES modules can't load from file://): the URL."""
    handler = functools.partial(_QuietHandler, directory=str(WEB_ROOT))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()
    httpd.server_close()


@pytest.fixture(scope="module")
def session(chromium, live_server):
    """One page for the test module: (page, log of its errors and requests, server URL)."""
    context = chromium.new_context(viewport=VIEWPORT, accept_downloads=True)
    context.set_default_timeout(TIMEOUT_MS)
    page = context.new_page()
    blank = "<!doctype html><meta charset=utf-8><link rel=icon href='data:,'><title>blank</title>"
    page.route(
        f"{live_server.url}{BLANK}",
        lambda route: route.fulfill(content_type="text/html", body=blank),
    )
    log = {"errors": [], "requests": [], "posts": []}
    page.on("console", lambda m: m.type == "error" and log["errors"].append(m.text))
    page.on("pageerror", lambda e: log["errors"].append(f"pageerror: {e}"))
    page.on("request", lambda r: log["requests"].append((r.method, r.url)))
    page.on("request", lambda r: r.method == "POST" and log["posts"].append((r.url, r.post_data)))
    yield page, log, live_server.url
    context.close()


@pytest.fixture
def editor(session):
    """The editor, freshly loaded with no stored session, settled: its strip and first preview
    shown and nothing in flight or waiting, so no request from the load lands in the log."""
    page, log, url = session
    # Clear storage from a same-origin page that isn't the editor: an editor left running here
    # could write its session back between the clear and the reload.
    page.goto(url + BLANK)
    page.evaluate("localStorage.clear()")
    log["errors"].clear()
    page.goto(url)
    page.wait_for_selector("html[data-ready]")
    wait_settled(page)
    log["requests"].clear()
    log["posts"].clear()
    yield page
    assert log["errors"] == [], log["errors"]
