"""Compare and turntable (web/features/compare.js) in real Chromium: one sheet request shown, an
animation downloaded.
"""

import json
from pathlib import Path
from urllib.parse import urlsplit

import pytest

pytestmark = pytest.mark.browser


def test_compare_sends_one_sheet_request_and_shows_it(editor, session):
    _, log, _ = session
    presets = editor.request.get(editor.url + "api/presets").json()["presets"]
    editor.click("#compare")
    for p in presets[:2]:
        editor.check(f"#compare-dialog .compare-pick input[value='{p['id']}']")
    with editor.expect_response(lambda r: urlsplit(r.url).path == "/api/render/sheet") as resp:
        editor.click("#compare-render")
    assert resp.value.status == 200
    editor.wait_for_function(
        "() => { const i = document.querySelector('#compare-image');"
        " return !i.hidden && i.complete && i.naturalWidth > 0; }"
    )
    sheets = [json.loads(b) for u, b in log["posts"] if urlsplit(u).path == "/api/render/sheet"]
    assert len(sheets) == 1
    (body,) = sheets
    state = editor.evaluate("window.shadeTable.store.get().view")
    assert body["ramps"][1:] == [p["id"] for p in presets[:2]]
    assert body["ramps"][0]["stops"] == [
        {"position": 0, "color": "#66667f"},
        {"position": 0.375, "color": "#ffffff"},
    ]
    assert body["mesh"] == state["mesh"] and body["camera"]["yaw"] == state["camera"]["yaw"]
    # three rows of one 256 px cell (plus labels)
    height = editor.evaluate("document.querySelector('#compare-image').naturalHeight")
    assert height >= 3 * 256
    editor.click("#compare-close")


@pytest.mark.parametrize(("fmt", "magic"), [("webp", b"WEBP"), ("gif", b"GIF8")])
def test_turntable_downloads_an_animation(editor, fmt, magic):
    editor.fill("#ramp-name", "Spin")
    editor.press("#ramp-name", "Enter")
    editor.select_option("#turntable-format", fmt)
    with editor.expect_download(timeout=60_000) as info:
        editor.click("#turntable")
    download = info.value
    assert download.suggested_filename == f"spin.turntable.{fmt}"
    data = Path(download.path()).read_bytes()
    assert magic in data[:12]
