"""/docs and /redoc work with no internet: real Chromium opens them against the real server with
every request to anywhere but the loopback interface refused, and sees the API rendered."""

from urllib.parse import urlsplit

import pytest

pytestmark = pytest.mark.browser

LOOPBACK = {"127.0.0.1", "localhost", "::1", "[::1]"}
TIMEOUT_MS = 20_000


@pytest.fixture
def offline_page(chromium):
    """A page that can reach only loopback addresses: ``(page, log)``, where ``log["blocked"]``
    lists every request it refused and ``log["errors"]`` the page's script errors."""
    context = chromium.new_context()
    context.set_default_timeout(TIMEOUT_MS)
    log = {"blocked": [], "errors": [], "loaded": []}

    def only_loopback(route):
        url = route.request.url
        if urlsplit(url).hostname in LOOPBACK:
            route.continue_()
        else:
            log["blocked"].append(url)
            route.abort("internetdisconnected")

    context.route("**/*", only_loopback)
    page = context.new_page()
    page.on("pageerror", lambda e: log["errors"].append(str(e)))
    page.on("console", lambda m: m.type == "error" and log["errors"].append(m.text))
    page.on("response", lambda r: log["loaded"].append((r.status, urlsplit(r.url).path)))
    yield page, log
    context.close()


def _assets_loaded(log, *names):
    for name in names:
        assert (200, f"/docs-assets/{name}") in log["loaded"], (name, log["loaded"])


def test_swagger_ui_renders_offline(offline_page, live_server):
    page, log = offline_page
    page.goto(live_server.url + "docs")
    # Swagger UI built the operation list from /openapi.json: the render operation is in it.
    paths = page.locator(".opblock-summary-path")
    paths.filter(has_text="/api/render").first.wait_for()
    assert "/api/ramps/sample" in paths.all_inner_texts()
    assert page.locator(".info .title").inner_text().startswith("shade-table")
    _assets_loaded(log, "swagger-ui-bundle.js", "swagger-ui.css")
    assert log["blocked"] == [], f"requests left the machine: {log['blocked']}"
    assert log["errors"] == []


def test_redoc_renders_offline(offline_page, live_server):
    page, log = offline_page
    page.goto(live_server.url + "redoc")
    # ReDoc drew its menu and an operation's endpoint from /openapi.json.
    page.locator("h1", has_text="shade-table").wait_for()
    page.get_by_text("/api/render", exact=True).first.wait_for(state="attached")
    _assets_loaded(log, "redoc.standalone.js")
    assert log["blocked"] == [], f"requests left the machine: {log['blocked']}"
    # ReDoc always asks a CDN for its sidebar logo; the page's CSP stops that in the browser,
    # before any request is made, and Chromium says so on the console. Nothing else may fail.
    refused = [
        e
        for e in log["errors"]
        if "cdn.redoc.ly/redoc/logo-mini.svg" in e and "Content Security Policy" in e
    ]
    assert len(refused) <= 1
    assert [e for e in log["errors"] if e not in refused] == []
    assert page.locator("img[alt='redocly logo']").count() == 0


def test_only_the_docs_files_are_served(live_server):
    with live_server.client() as c:
        assert c.get("docs-assets/swagger-ui.css").headers["content-type"].startswith("text/css")
        for name in ["__init__.py", "..%2Fcore.py", "core.py"]:
            assert c.get(f"docs-assets/{name}").status_code == 404, name
