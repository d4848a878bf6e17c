"""The colour picker (web/components/color-picker.js) in real Chromium: dragging its colour area,
the eyedropper, and a bad hex or width said next to the field with nothing sent.
"""

import pytest

from tests.editor_page import (
    TIMEOUT_MS,
    VIEWPORT,
    api_requests,
    doc_of,
    drag,
    selected_position,
    set_hex,
    stops,
    strip_texels,
    wait_settled,
)

pytestmark = pytest.mark.browser


def test_dragging_the_picker_recolours_the_stop_in_one_undo_step(editor):
    # The white stop is selected; dragging the colour area past its top-right corner (the
    # pointer is captured, so the position clamps) gives full saturation and brightness at
    # the hue slider's red.
    box = editor.locator("#picker >> .sv").bounding_box()
    drag(editor, "#picker >> .sv", box["width"], -box["height"])
    assert editor.input_value("#picker >> input.hex") == "#ff0000"
    wait_settled(editor)
    assert strip_texels(editor)[-1] == "#ff0000ff"
    editor.keyboard.press("Control+z")
    assert [c for _, c in stops(editor)] == ["#66667f", "#ffffff"]


# A real screen pick can't be driven headless: the page gets an EyeDropper whose open()
# resolves as Chromium's does after a click on the screen.
EYEDROPPER_STUB = """window.eyedropperOpens = 0;
window.EyeDropper = class {
    open() { window.eyedropperOpens++; return Promise.resolve({ sRGBHex: "#12ab34" }); }
};"""


def fresh_editor(chromium, url, init_script):
    """A new profile's editor with ``init_script`` run before the page's own: (context, page)."""
    context = chromium.new_context(viewport=VIEWPORT)
    context.set_default_timeout(TIMEOUT_MS)
    context.add_init_script(init_script)
    page = context.new_page()
    page.goto(url)
    page.wait_for_selector("html[data-ready]")
    wait_settled(page)
    return context, page


def test_the_eyedropper_sets_the_stops_colour_in_one_undo_step(editor, chromium, session):
    _, _, url = session
    context, page = fresh_editor(chromium, url, EYEDROPPER_STUB)
    try:
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        assert selected_position(page) == 0.375  # the white stop
        page.click("#picker >> button.dropper")
        page.wait_for_function("() => document.querySelector('#picker').value === '#12ab34'")
        assert page.evaluate("window.eyedropperOpens") == 1
        assert stops(page) == [[0, "#66667f"], [0.375, "#12ab34"]]
        assert page.input_value("#picker >> input.hex") == "#12ab34"
        wait_settled(page)
        doc = doc_of([(0, "#66667f"), (0.375, "#12ab34")])
        texels = page.request.post(url + "api/ramps/sample", data=doc).json()["texels"]
        want = ["#" + bytes(round(v * 255) for v in t).hex() for t in texels]
        assert want == ["#66667fff"] * 12 + ["#12ab34ff"] * 20
        assert strip_texels(page) == want
        page.keyboard.press("Control+z")  # one step back to white
        assert stops(page) == [[0, "#66667f"], [0.375, "#ffffff"]]
        assert page.is_disabled("#undo")
        assert errors == []
    finally:
        context.close()
    # where the browser has no EyeDropper there is no button
    context, page = fresh_editor(chromium, url, "delete window.EyeDropper")
    try:
        assert page.evaluate("typeof window.EyeDropper") == "undefined"
        assert page.locator("#picker >> button.dropper").is_hidden()
    finally:
        context.close()


def test_bad_hex_shows_an_error_and_posts_nothing(editor, session):
    _, log, _ = session
    # The editor fixture left it settled with an empty log, so any request from here on is one
    # the bad input made; ``settled()`` also catches one that is only scheduled so far.
    set_hex(editor, "#12zz45")
    error = editor.locator("#picker >> .error")
    assert "#rrggbb" in error.inner_text()
    assert editor.get_attribute("#picker >> input.hex", "aria-invalid") == "true"
    # Settled again (a request the bad input had scheduled would be sent and answered first)
    # with nothing sent.
    wait_settled(editor)
    assert api_requests(log, "ramps/sample") == [] and api_requests(log, "render") == []
    assert [c for _, c in stops(editor)] == ["#66667f", "#ffffff"]
    # a bad width is caught the same way
    editor.fill("#width", "5000")
    editor.press("#width", "Enter")
    assert "2 to 4096" in editor.inner_text("#width-error")
    wait_settled(editor)
    assert api_requests(log, "ramps/sample") == [] and api_requests(log, "render") == []
    # fixing it clears the error, and a good colour does post (the log is watching)
    set_hex(editor, "#123456")
    assert error.inner_text() == ""
    wait_settled(editor)
    assert api_requests(log, "ramps/sample") and api_requests(log, "render")
