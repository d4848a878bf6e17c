"""The export panel and the library's texture-URL menu in real Chromium, against the real
server: both built from GET /api/formats, so every format of the registry is offered and
every option's control follows its spec. The tests loop over the registry.

``SHADE_TABLE_SCREENSHOTS=DIR`` also writes export-panel.png there.
"""

import io
import os
import time
import zipfile
from pathlib import Path

import pytest

from renderer import formats
from renderer.formats.options import WIDTH
from tests.editor_page import save_as, wait_settled
from tests.fixtures_web import TIMEOUT_MS, VIEWPORT

pytestmark = pytest.mark.browser
SCREENSHOTS = os.environ.get("SHADE_TABLE_SCREENSHOTS")


def open_panel(page, fmt: str) -> None:
    page.click("#export")
    page.select_option("#export-format", fmt)


def download(page):
    with page.expect_download() as info:
        page.click("#export-download")
    return info.value.suggested_filename, Path(info.value.path()).read_bytes()


def test_the_panel_offers_every_format(editor):
    editor.click("#export")
    offered = editor.eval_on_selector_all("#export-format option", "os => os.map(o => o.value)")
    assert sorted(offered) == sorted(formats.FORMATS)
    if SCREENSHOTS:
        editor.select_option("#export-format", "tam")
        editor.locator("#export-dialog").screenshot(path=f"{SCREENSHOTS}/export-panel.png")
    editor.click("#export-close")


@pytest.mark.parametrize("name", list(formats.FORMATS))
def test_each_option_control_follows_its_spec(editor, name):
    open_panel(editor, name)
    fmt = formats.FORMATS[name]
    shown = editor.eval_on_selector_all(
        "#export-options [name]",
        "els => els.map(e => [e.name, e.tagName, e.type, e.min, e.max, e.step])",
    )
    assert [s[0] for s in shown] == ["width", *fmt.options]
    for (_, tag, kind, lo, hi, step), spec in zip(
        shown, (WIDTH, *fmt.options.values()), strict=True
    ):
        if spec.kind == "choice":
            assert tag == "SELECT"
            values = editor.eval_on_selector_all(
                f"#export-opt-{spec.name} option", "os => os.map(o => o.value)"
            )
            assert values == list(spec.choices)
        elif spec.kind in ("int", "float") and not spec.nullable:
            assert (tag, kind) == ("INPUT", "number")
            assert (float(lo), float(hi)) == (spec.lo, spec.hi)
            assert step == ("1" if spec.kind == "int" else "any")
        elif spec.kind == "bool":
            assert kind == "checkbox"
        elif spec.kind == "string":
            assert (tag, kind) == ("INPUT", "text")
    editor.click("#export-close")


@pytest.mark.parametrize("name", list(formats.FORMATS))
def test_every_format_downloads_from_the_panel(editor, name):
    fmt = formats.FORMATS[name]
    open_panel(editor, name)
    choice = {}
    for spec in fmt.options.values():
        if spec.required:  # the last choice, not the first, so the choice is what is sent
            editor.select_option(f"#export-opt-{spec.name}", spec.choices[-1])
            choice[spec.name] = spec.choices[-1]
    filename, data = download(editor)
    values = formats.resolve(name, choice)
    assert filename == f"lander-two-tone{fmt.file_extension(values)}"
    assert editor.inner_text("#export-filename") == filename
    doc = editor.evaluate(
        "() => { const r = window.shadeTable.store.get().ramp; return {name: r.name,"
        " stops: r.stops.map(({position, color}) => ({position, color})),"
        " interpolation: r.interpolation, color_space: r.color_space, width: r.width}; }"
    )
    query = "&".join(f"{k}={v}" for k, v in {"format": name, **choice}.items())
    want = editor.request.post(f"{editor.url}api/ramps/export?{query}", data=doc)
    assert want.status == 200 and data == want.body()
    editor.click("#export-close")


def test_options_from_the_panel_reach_the_file(editor):
    open_panel(editor, "tam")
    editor.fill("#export-opt-size", "32")
    editor.select_option("#export-opt-cross_from", "none")
    editor.fill("#export-opt-spacing", "2.5")
    _, data = download(editor)
    index = zipfile.ZipFile(io.BytesIO(data)).read("lander-two-tone.tam.json").decode()
    assert '"size": 32' in index and '"cross_from": null' in index and '"spacing": 2.5' in index
    editor.click("#export-close")


def test_over_budget_is_shown_naming_the_option_and_the_setting(chromium, start_server):
    """Every format is within the default budget at its largest options, so this editor talks
    to a server with a smaller one: a 4096² matcap (~213 MiB declared) is over its 64 MiB."""
    server = start_server(max_export_bytes=64 * 1024 * 1024)
    context = chromium.new_context(viewport=VIEWPORT)
    context.set_default_timeout(TIMEOUT_MS)
    page = context.new_page()
    errors = []
    page.on("console", lambda m: m.type == "error" and errors.append(m.text))
    try:
        page.goto(server.url)
        page.wait_for_selector("html[data-ready]")
        wait_settled(page)
        open_panel(page, "matcap")
        page.fill("#export-opt-size", "4096")
        t0 = time.perf_counter()
        page.click("#export-download")
        page.wait_for_function("() => document.querySelector('#export-error').textContent")
        assert time.perf_counter() - t0 < 2.0
        error = page.inner_text("#export-error")
        assert error.startswith("size: ") and "(max_export_bytes)" in error, error
    finally:
        context.close()
    assert errors == [
        "Failed to load resource: the server responded with a status of 413 "
        "(Request Entity Too Large)"
    ]


def test_the_texture_url_menu_offers_every_format(editor):
    entry, ramp_id = save_as(editor, f"Every format {time.time_ns()}")
    entry.locator(".link").click()
    offered = entry.locator(".share .fmt option").evaluate_all("os => os.map(o => o.value)")
    names = {v.split("?")[0] for v in offered}
    assert names == set(formats.FORMATS)
    targets = formats.FORMATS["bundle"].options["target"].choices
    assert [v for v in offered if v.startswith("bundle")] == [f"bundle?target={t}" for t in targets]
    for value in ("tam", "bundle?target=unity", "matcap"):
        entry.locator(".share .fmt").select_option(value)
        url = entry.locator(".share .url").input_value()
        assert url == f"{editor.url}api/ramps/{ramp_id}/texture.{value}"
        r = editor.request.get(url)
        assert r.status == 200, r.text()
    editor.keyboard.press("Escape")


# --- downloads, options equal to the API byte for byte, copy as curl -------------------------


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
