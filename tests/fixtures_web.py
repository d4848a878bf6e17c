"""Browser fixtures for the editor tests (test_browser_editor.py, test_web_modules.py).

A pytest plugin (see conftest.py), so one Chromium serves the whole session. Debian's
/usr/bin/chromium is used (no downloaded browser builds); where it is missing the tests skip
locally and fail in CI (``skip_or_fail``).
"""

import functools
import http.server
import os
import threading
from pathlib import Path
from typing import ClassVar

import pytest

from tests.conftest import skip_or_fail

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
