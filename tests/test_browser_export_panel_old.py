"""The export panel (web/features/export-panel.js) in real Chromium: downloads, options equal to the
API byte for byte, copy as curl.
"""

from pathlib import Path

import pytest

from tests.editor_page import wait_settled

pytestmark = pytest.mark.browser


def export(page, fmt, **opts):
    """Export through the panel: the download's file name and bytes."""
    page.click("#export")
    page.select_option("#export-format", fmt)
    for name, value in opts.items():
        field = page.locator(f"#export-opt-{name}")
        if field.evaluate("e => e.tagName") == "SELECT":
            field.select_option(value)
        else:
            field.fill(value)
    with page.expect_download() as info:
        page.click("#export-download")
    page.click("#export-close")
    download = info.value
    return download.suggested_filename, Path(download.path()).read_bytes()


def test_export_downloads_the_file(editor):
    editor.fill("#ramp-name", "Test Ramp")
    editor.press("#ramp-name", "Enter")
    name, data = export(editor, "shd")
    assert name == "test-ramp.shd"
    lines = data.decode().split()
    assert len(lines) == 32
    assert float(lines[0]) < float(lines[-1])
    # formats that share .png get names of their own
    assert [export(editor, f)[0] for f in ("png", "png16", "three")] == [
        "test-ramp.png",
        "test-ramp.16.png",
        "test-ramp.three.png",
    ]


def test_export_options_equal_the_api_byte_for_byte(editor):
    editor.select_option("#mapping", "half_lambert")  # the preview's lookup
    wait_settled(editor)
    editor.click("#export")
    editor.select_option("#export-format", "png")
    # the mapping starts as the preview's; the panel says what PNG loses
    assert editor.input_value("#export-opt-mapping") == "half_lambert"
    assert "8 bits" in editor.inner_text("#export-loss")
    editor.click("#export-close")
    _, data = export(editor, "png", height="4")
    doc = editor.evaluate(
        "() => { const r = window.shadeTable.store.get().ramp; return {name: r.name,"
        " stops: r.stops.map(({position, color}) => ({position, color})),"
        " interpolation: r.interpolation, color_space: r.color_space, width: r.width}; }"
    )
    want = editor.request.post(
        editor.url + "api/ramps/export?format=png&height=4&mapping=half_lambert", data=doc
    )
    assert want.status == 200 and data == want.body()
    import io

    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        assert im.size == (32, 4)


def test_copy_as_curl(editor, session):
    _, _, url = session
    context = editor.context
    context.grant_permissions(["clipboard-read", "clipboard-write"], origin=url.rstrip("/"))
    try:
        editor.click("#export")
        editor.select_option("#export-format", "png16")
        editor.click("#curl-export")
        editor.wait_for_function(
            "() => document.querySelector('#toast').textContent.includes('curl')"
        )
        command = editor.evaluate("navigator.clipboard.readText()")
        assert command.startswith(f"curl -sS -X POST '{url}api/ramps/export?format=png16")
        assert "-o 'lander-two-tone.16.png'" in command and '"stops"' in command
        editor.click("#curl-render")
        editor.wait_for_function(
            "() => navigator.clipboard.readText().then(t => t.includes('/api/render'))"
        )
        command = editor.evaluate("navigator.clipboard.readText()")
        assert f"'{url}api/render'" in command and '"mesh":"torus"' in command
        editor.click("#export-close")
    finally:
        context.clear_permissions()
