"""The editor in real Chromium against the real server (``live_server``): ramp editing by mouse
and keyboard, the sampled strip, the server-rendered preview, latest-wins rendering, field
errors, export, import, mesh upload, the library and undo/redo.

One browser for the session and one page for the module; every test starts from a reloaded
editor with empty localStorage. ``SHADE_TABLE_SCREENSHOTS=DIR`` also writes editor*.png there
(``docs/images`` for the README).
"""

import json
import os
import time
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import pytest

from renderer.ramp.model import Ramp

pytestmark = pytest.mark.browser

VIEWPORT = {"width": 1280, "height": 800}
SCREENSHOTS = os.environ.get("SHADE_TABLE_SCREENSHOTS")
TIMEOUT_MS = 20_000
BLANK = "__blank__"  # a same-origin page that isn't the editor (served by the route below)

OBJ_TETRA = """# a small tetrahedron
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
f 1 3 2
f 1 2 4
f 1 4 3
f 2 3 4
"""


@pytest.fixture(scope="module")
def session(chromium, live_server):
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


# ------------------------------------------------------------------ helpers


def wait_settled(page):
    """Until the strip and the preview show the ramp now in the store, and the editor has no
    sample or render in flight or waiting (a throttled trailing request, a resize)."""
    page.wait_for_function(
        """() => {
            if (!window.shadeTable?.settled()) return false;
            const s = window.shadeTable.store.get();
            const v = document.querySelector('#view');
            if (!s || !v.dataset.stops || v.hasAttribute('busy')) return false;
            const stops = JSON.stringify([...s.ramp.stops].sort((a, b) => a.position - b.position)
                                       .map(({position, color}) => ({position, color})));
            const strip = document.querySelector('#strip');
            return v.dataset.stops === stops && v.dataset.mesh === s.view.mesh
                   && strip.dataset.stops === stops;
        }"""
    )


def stops(page):
    return page.eval_on_selector_all(
        "#editor >> .stop",
        "els => els.map(e => [Number(e.getAttribute('aria-valuenow')),"
        "                     e.style.getPropertyValue('--c')])",
    )


def strip_texels(page):
    return page.get_attribute("#strip", "data-texels").split()


def strip_pixels(page):
    """The strip canvas, one RGBA pixel per texel."""
    return page.evaluate(
        """() => {
            const c = document.querySelector('#strip').shadowRoot.querySelector('canvas');
            const d = c.getContext('2d').getImageData(0, 0, c.width, 1).data;
            const out = [];
            for (let i = 0; i < c.width; i++) out.push(Array.from(d.slice(i * 4, i * 4 + 4)));
            return out;
        }"""
    )


def centre_pixel(page):
    return page.evaluate(
        """async () => {
            const img = document.querySelector('#view').image;
            await img.decode();
            const c = document.createElement('canvas');
            c.width = img.naturalWidth; c.height = img.naturalHeight;
            const ctx = c.getContext('2d');
            ctx.drawImage(img, 0, 0);
            return Array.from(ctx.getImageData(c.width >> 1, c.height >> 1, 1, 1).data);
        }"""
    )


def hex_rgb(h):
    return [int(h[i : i + 2], 16) for i in (1, 3, 5)]


def set_hex(page, value, enter=True):
    field = page.locator("#picker >> input.hex")
    field.fill(value)
    if enter:
        field.press("Enter")


def use_sphere_white(page):
    """Sphere, white surface override: the centre pixel is then the ramp at u = N·L."""
    page.locator("#mesh >> select").select_option("sphere")
    page.check("#base-on")  # the override colour defaults to white
    wait_settled(page)


def api_requests(log, path):
    """Requests to exactly /api/{path} (query strings aside)."""
    return [(m, u) for m, u in log["requests"] if urlsplit(u).path == f"/api/{path}"]


def render_bodies(log):
    """The JSON bodies of the POST /api/render requests in the log, oldest first."""
    return [json.loads(b) for u, b in log["posts"] if urlsplit(u).path == "/api/render" and b]


def import_doc(page, tmp_path, doc):
    """Open a ramp document in the editor through the Import button's file field."""
    path = tmp_path / "imported.json"
    path.write_text(json.dumps(doc))
    page.set_input_files("#import-file", str(path))
    page.wait_for_function(
        "name => window.shadeTable.store.get().ramp.name === name", arg=doc["name"]
    )
    wait_settled(page)


def table_hex(doc):
    """The document's shade table as the strip writes it ("#rrggbbaa" per texel)."""
    return [
        "#" + bytes(round(float(v) * 255) for v in t).hex() for t in Ramp.from_dict(doc).sample()
    ]


ACTIVE = """() => { let a = document.activeElement;
    while (a?.shadowRoot?.activeElement) a = a.shadowRoot.activeElement;
    return a ? (a.classList.contains('stop') ? 'stop' : a.className || a.id || a.tagName) : ''; }"""


def tab_until(page, what, shift=False, limit=40, each=lambda: None):
    """Press Tab (Shift+Tab) until the focused element is ``what`` (see ACTIVE), calling
    ``each()`` after every press."""
    for _ in range(limit):
        page.keyboard.press("Shift+Tab" if shift else "Tab")
        each()
        if page.evaluate(ACTIVE) == what:
            return
    raise AssertionError(f"Tab never reached {what!r}")


def selected_position(page):
    return float(page.get_attribute("#editor >> .stop[aria-selected=true]", "aria-valuenow"))


def save_as(page, name):
    """Save the ramp under edit as a new library entry named ``name``: its row and id."""
    page.fill("#ramp-name", name)
    page.press("#ramp-name", "Enter")
    page.click("#save")
    entry = page.locator("#library li", has_text=name)
    entry.wait_for()
    return entry, entry.get_attribute("data-id")


def stored_tokens(page):
    return json.loads(page.evaluate("localStorage.getItem('shade-table.tokens')") or "{}")


def png_pixels(data: bytes):
    """An RGBA PNG strip's first row as [[r, g, b, a], ...]."""
    import io

    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        assert im.format == "PNG"
        rgba = np.asarray(im.convert("RGBA"), dtype=int)
    return rgba[0].tolist()


def saved_texels(page, ramp_id):
    """The saved ramp's table, 8-bit, from the library copy on the server."""
    doc = page.request.get(page.url + f"api/ramps/{ramp_id}").json()["ramp"]
    return [[round(float(v) * 255) for v in t] for t in Ramp.from_dict(doc).sample()]


# ------------------------------------------------------------------ tests


def test_editor_loads_without_errors(editor):
    assert editor.title().endswith("shade-table")
    assert len(stops(editor)) == 2
    assert strip_texels(editor) == ["#66667fff"] * 12 + ["#ffffffff"] * 20
    handles = editor.locator("#editor >> .stop")
    assert handles.first.get_attribute("role") == "slider"
    # one Tab stop for the handles: the selected (last) one
    assert [handles.nth(i).get_attribute("tabindex") for i in range(2)] == ["-1", "0"]
    assert "Stop 1 of 2" in handles.first.get_attribute("aria-label")
    assert editor.get_attribute("#view", "data-seq")


def test_preset_sets_the_strip_to_its_texels(editor):
    presets = editor.request.get(editor.url + "api/presets").json()["presets"]
    current = strip_texels(editor)
    chosen = None
    for p in presets:
        table = Ramp.from_dict(p["ramp"]).sample()
        want = [[round(float(v) * 255) for v in t] for t in table]
        if len(want) <= 256 and ["#" + bytes(t).hex() for t in want] != current:
            chosen = (p, want)
            break
    assert chosen, "no preset differs from the default ramp"
    preset, want = chosen
    editor.click("#presets summary")
    chip = editor.locator(f"#presets .swatch-btn[data-id='{preset['id']}'] .chip")
    assert "linear-gradient" in chip.evaluate("e => e.style.background")  # a swatch, not a name
    chip.click()
    assert not editor.evaluate("document.querySelector('#presets').open")
    wait_settled(editor)
    got = strip_pixels(editor)
    assert len(got) == len(want)
    assert (
        max(abs(a - b) for g, w in zip(got, want, strict=True) for a, b in zip(g, w, strict=True))
        <= 1
    )
    assert editor.input_value("#ramp-name") == preset["ramp"]["name"]


def test_drag_moves_a_stop_and_the_strip_follows(editor):
    handle = editor.locator("#editor >> .stop").nth(1)
    track = editor.locator("#editor >> .track").bounding_box()
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    dx = track["width"] * 0.25
    editor.mouse.move(x, y)
    editor.mouse.down()
    for i in range(1, 9):
        editor.mouse.move(x + dx * i / 8, y + 3)
    editor.mouse.up()
    ((pos, _),) = [s for s in stops(editor) if s[1] == "#ffffff"]
    assert pos == pytest.approx(0.625, abs=0.01)
    wait_settled(editor)
    dark = sum((i + 0.5) / 32 < pos for i in range(32))
    assert strip_texels(editor) == ["#66667fff"] * dark + ["#ffffffff"] * (32 - dark)
    # one drag is one undo step
    editor.keyboard.press("Control+z")
    assert [p for p, _ in stops(editor)] == [0, 0.375]


def drag(page, selector, dx, dy=0, steps=10, button="left"):
    """Press at the centre of ``selector``, move by (dx, dy) in ``steps`` steps, release."""
    box = page.locator(selector).bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down(button=button)
    for i in range(1, steps + 1):
        page.mouse.move(x + dx * i / steps, y + dy * i / steps)
    page.mouse.up(button=button)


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


def test_dragging_the_preview_orbits_and_the_right_button_moves_the_light(editor, session):
    _, log, _ = session
    drag(editor, "#view", 100)  # 0.45° a pixel: the camera turns 45° to the left
    wait_settled(editor)
    camera = render_bodies(log)[-1]["camera"]
    assert (camera["yaw"], camera["pitch"]) == (30 - 45, 20)
    # The light's angles are kept in whole degrees, each move rounded: 20 px moves are 9°.
    drag(editor, "#view", 40, steps=2, button="right")
    wait_settled(editor)
    body = render_bodies(log)[-1]
    assert body["light"]["azimuth"] == 39 + 18 and body["camera"]["yaw"] == -15
    assert editor.is_disabled("#undo")  # view changes are not undo steps


def preview_image(page):
    """The preview's image as it is shown: the PNG bytes of its data: URL."""
    import base64

    src = page.evaluate("document.querySelector('#view').image.src")
    assert src.startswith("data:image/png;base64,")
    return base64.b64decode(src.split(",", 1)[1])


def rgba(data: bytes):
    import io

    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        return np.asarray(im.convert("RGBA"))


def api_render_png(page, body):
    import base64

    r = page.request.post(
        page.url + "api/render", data=body, headers={"Accept": "application/json"}
    )
    assert r.status == 200, r.text()
    return base64.b64decode(r.json()["image"])


def is_draft_render(request):
    return (
        request.method == "POST"
        and urlsplit(request.url).path == "/api/render"
        and json.loads(request.post_data or "{}").get("quality") == "draft"
    )


@pytest.mark.parametrize("button", ["left", "right"])
def test_a_preview_drag_sends_drafts_and_the_release_a_full_frame(editor, session, button):
    _, log, _ = session
    box = editor.locator("#view").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    editor.mouse.move(x, y)
    editor.mouse.down(button=button)
    with editor.expect_request(is_draft_render):
        editor.mouse.move(x + 20, y + 10)
    # the preview shows a draft while the button is held
    editor.wait_for_function("document.querySelector('#view').dataset.quality === 'draft'")
    for i in range(2, 8):
        editor.mouse.move(x + 20 * i, y + 10)
    editor.mouse.up(button=button)
    wait_settled(editor)
    bodies = render_bodies(log)
    *during, final = bodies
    assert during and all(b.get("quality") == "draft" for b in during), during
    # drafts of the preview's size at half its resolution (the same picture, smaller)
    assert all(b["size"] == final["size"] and b["resolution"] == 0.5 for b in during), during
    assert "quality" not in final and "resolution" not in final
    if button == "left":
        assert final["camera"]["yaw"] != 30  # it orbited
    else:
        assert final["light"]["azimuth"] != 39  # the light moved
    assert editor.get_attribute("#view", "data-quality") == "full"
    # the image left on screen is the full render of where the drag stopped, pixel for pixel
    shown = rgba(preview_image(editor))
    assert np.array_equal(shown, rgba(api_render_png(editor, final)))
    draft = rgba(api_render_png(editor, {**final, "quality": "draft"}))
    assert not np.array_equal(shown, draft)  # (so the comparison can tell them apart)


def changed_fraction(a, b, levels=8):
    """The share of pixels where two same-sized images differ by more than ``levels``."""
    assert a.shape == b.shape
    return float((np.abs(a.astype(int) - b.astype(int)).max(-1) > levels).mean())


def test_a_world_space_light_stays_with_the_mesh_as_the_camera_orbits(editor, session):
    _, log, _ = session
    use_sphere_white(editor)
    # In view space (the default) orbiting a sphere leaves the picture as it was.
    before = rgba(preview_image(editor))
    drag(editor, "#view", 100)
    wait_settled(editor)
    assert render_bodies(log)[-1]["light"]["space"] == "view"
    assert changed_fraction(before, rgba(preview_image(editor))) < 0.01
    # In world space the same orbit moves the terminator across the sphere.
    editor.select_option("#light-space", "world")
    wait_settled(editor)
    body = render_bodies(log)[-1]
    assert body["light"]["space"] == "world" and body["camera"]["yaw"] == 30 - 45
    before = rgba(preview_image(editor))
    drag(editor, "#view", 100)
    wait_settled(editor)
    assert render_bodies(log)[-1]["camera"]["yaw"] == 30 - 90
    moved = changed_fraction(before, rgba(preview_image(editor)))
    assert moved > 0.05, f"only {moved:.1%} of the pixels changed"


def test_the_light_widget_aims_the_light(editor, session):
    _, log, _ = session
    widget = editor.locator("#light-widget")
    assert editor.locator("#light-widget >> .caption").is_visible()
    assert "drag to aim the light" in editor.locator("#light-widget >> .caption").inner_text()
    knob = editor.locator("#light-widget >> .knob").bounding_box()
    ball = editor.locator("#light-widget >> .ball").bounding_box()
    cx, cy = ball["x"] + ball["width"] / 2, ball["y"] + ball["height"] / 2
    editor.mouse.move(knob["x"] + knob["width"] / 2, knob["y"] + knob["height"] / 2)
    editor.mouse.down()
    with editor.expect_request(is_draft_render):
        editor.mouse.move(cx + ball["width"] * 0.3, cy - ball["height"] * 0.1)
    editor.mouse.move(cx + ball["width"], cy)  # past the rim: held on it, light from the right
    editor.mouse.up()
    wait_settled(editor)
    light = render_bodies(log)[-1]["light"]
    assert (light["azimuth"], light["elevation"]) == (90, 0)
    assert "quality" not in render_bodies(log)[-1]
    assert editor.input_value("#light-az") == "90"
    assert "90° azimuth" in widget.get_attribute("title")
    # the keys aim it too, and view changes stay out of the undo history
    widget.focus()
    editor.keyboard.press("ArrowUp")
    wait_settled(editor)
    assert render_bodies(log)[-1]["light"]["elevation"] == 5
    assert editor.is_disabled("#undo")


def test_choosing_halftone_sends_its_style_and_changes_the_preview(editor, session):
    _, log, _ = session
    use_sphere_white(editor)
    cel = rgba(preview_image(editor))
    kinds = editor.eval_on_selector_all("#style-kind option", "os => os.map(o => o.value)")
    assert kinds == ["cel", "halftone", "hatching", "textured", "matcap"]  # from the schema
    editor.select_option("#style-kind", "halftone")
    wait_settled(editor)
    style = render_bodies(log)[-1]["style"]
    # the options and their defaults come from /openapi.json (renderer/render/params.py)
    assert style == {
        "kind": "halftone",
        "cell": 8,
        "angle": 45,
        "ink": "#000000",
        "paper": "#ffffff",
    }
    halftone = rgba(preview_image(editor))
    assert changed_fraction(cel, halftone) > 0.05
    cell = editor.locator("#style-options input[name=cell]")
    assert (cell.get_attribute("min"), cell.get_attribute("max")) == ("2", "256")
    # live: typing a value re-renders, no Enter needed
    cell.fill("16")
    wait_settled(editor)
    assert render_bodies(log)[-1]["style"]["cell"] == 16
    assert changed_fraction(halftone, rgba(preview_image(editor))) > 0.02
    # out of range: said next to the field, nothing sent
    sent = len(render_bodies(log))
    cell.fill("1")
    assert "Cell: 1 is not allowed from 2 to 256" in editor.inner_text("#style-error")
    assert cell.get_attribute("aria-invalid") == "true"
    assert len(render_bodies(log)) == sent
    editor.select_option("#style-kind", "textured")
    wait_settled(editor)
    assert render_bodies(log)[-1]["style"]["kind"] == "textured"
    assert editor.locator("#style-options select[name=pattern] option").count() == 4


def test_the_textured_style_takes_an_image_file(editor, session, tmp_path):
    """The textured style's image (a data URL in the schema, marked format data-url) is a file
    picker: the file goes out as a data URL byte for byte, None puts the pattern back."""
    import base64

    from PIL import Image

    _, log, _ = session
    use_sphere_white(editor)
    editor.select_option("#style-kind", "textured")
    wait_settled(editor)
    before = rgba(preview_image(editor))
    picture = tmp_path / "stripes.png"
    stripes = np.zeros((8, 8), np.uint8)
    stripes[:, ::2] = 255
    Image.fromarray(stripes, "L").save(picture)
    editor.set_input_files("#style-options input[name=image]", str(picture))
    editor.wait_for_function("() => (window.shadeTable.store.get().view.style || {}).image != null")
    wait_settled(editor)
    sent = render_bodies(log)[-1]["style"]["image"]
    assert sent.startswith("data:image/png;base64,")
    assert base64.b64decode(sent.split(",", 1)[1]) == picture.read_bytes()
    # The server took it (the style blends by the ramp's alpha, which this ramp keeps at 1, so
    # the picture itself stays cel: tests/test_styles.py checks where the image shows).
    assert editor.inner_text("#style-error") == ""
    assert rgba(preview_image(editor)).shape == before.shape
    editor.click("#style-options label:has(input[name=image]) button")
    wait_settled(editor)
    assert render_bodies(log)[-1]["style"]["image"] is None


def test_the_matcap_download_equals_the_api_export(editor, session):
    _, log, url = session
    with editor.expect_download() as dl:
        editor.click("#matcap-download")
    data = Path(dl.value.path()).read_bytes()
    assert dl.value.suggested_filename.endswith(".matcap.png")
    ((_, export_url),) = [
        (m, u) for m, u in log["requests"] if urlsplit(u).path == "/api/ramps/export"
    ]
    query = dict(p.split("=") for p in urlsplit(export_url).query.split("&"))
    assert (query["format"], query["size"], query["mapping"]) == ("matcap", "256", "clamped")
    light = [float(x) for x in query["light"].replace("%2C", ",").split(",")]
    az, el = np.radians(39), np.radians(37)  # the default light's whole-degree angles
    want = [np.cos(el) * np.sin(az), np.sin(el), np.cos(el) * np.cos(az)]
    assert light == pytest.approx(want, abs=1e-4)
    # the editor's fresh ramp: Lander's two-tone (its name goes into the PNG's title)
    doc = {
        "name": "Lander two-tone",
        "stops": [{"position": 0, "color": "#66667f"}, {"position": 0.375, "color": "#ffffff"}],
        "interpolation": "constant",
        "color_space": "srgb",
        "width": 32,
    }
    r = editor.request.post(
        url
        + "api/ramps/export?format=matcap&size=256&light="
        + ",".join(str(x) for x in light)
        + "&mapping=clamped",
        data=doc,
    )
    assert r.status == 200
    assert data == r.body()
    assert rgba(data).shape[:2] == (256, 256)


def generator(page, **fields):
    """Set the open generator's fields (ids gen-<name>) to ``fields``."""
    for name, value in fields.items():
        page.locator(f"#gen-{name}").fill(str(value))


def doc_of(stop_list, interpolation="constant"):
    return {
        "name": "g",
        "interpolation": interpolation,
        "color_space": "srgb",
        "width": 32,
        "stops": [{"position": p, "color": c} for p, c in stop_list],
    }


def test_a_three_band_generator_gives_its_stops_and_table(editor):
    editor.click("#generate")
    assert editor.locator("#generator-dialog").is_visible()
    generator(
        editor, bands=3, threshold=0.4, softness=0, highlightSize=0, shadow="#3f3f5f", lit="#ffffff"
    )
    # live: the bar, the table and the preview follow while the dialog is open
    want = [(0, "#3f3f5f"), (0.4, "#9f9faf"), (0.7, "#ffffff")]
    assert stops(editor) == [list(s) for s in want]
    wait_settled(editor)
    assert strip_texels(editor) == table_hex(doc_of(want))
    assert strip_texels(editor) == (["#3f3f5fff"] * 13 + ["#9f9fafff"] * 9 + ["#ffffffff"] * 10)
    # a highlight is one more band at the lit end; softness blends the edges (linear)
    generator(editor, highlightSize=0.1, highlightBrightness=1, lit="#c08040")
    assert [p for p, _ in stops(editor)] == [0, 0.4, 0.65, 0.9]
    assert stops(editor)[-1][1] == "#ffffff"
    generator(editor, softness=0.2)
    assert editor.input_value("#interpolation") == "linear"
    assert len(stops(editor)) == 2 + 2 * 3
    generator(editor, softness=0, highlightSize=0, lit="#ffffff")
    editor.click("#gen-apply")
    assert not editor.locator("#generator-dialog").is_visible()
    wait_settled(editor)
    assert strip_texels(editor) == table_hex(doc_of(want))
    # the whole session in the dialog is one undo step
    editor.keyboard.press("Control+z")
    assert stops(editor) == [[0, "#66667f"], [0.375, "#ffffff"]]
    editor.keyboard.press("Control+Shift+z")
    assert stops(editor) == [list(s) for s in want]
    # Cancel puts the ramp back
    editor.click("#generate")
    generator(editor, bands=5)
    assert len(stops(editor)) == 5
    editor.click("#gen-cancel")
    assert stops(editor) == [list(s) for s in want]


def test_reverse_distribute_and_duplicate_stops(editor):
    editor.click("#generate")
    generator(
        editor, bands=3, threshold=0.4, softness=0, highlightSize=0, shadow="#3f3f5f", lit="#ffffff"
    )
    editor.click("#gen-apply")
    editor.click("#stops-reverse")  # constant: the bands mirrored
    reversed_ = [(0, "#ffffff"), (0.3, "#9f9faf"), (0.6, "#3f3f5f")]
    assert [(round(p, 6), c) for p, c in stops(editor)] == reversed_
    wait_settled(editor)
    assert strip_texels(editor) == table_hex(doc_of(reversed_))
    editor.click("#stops-distribute")  # equal bands
    assert [p for p, _ in stops(editor)] == pytest.approx([0, 1 / 3, 2 / 3], abs=1e-6)
    # the selected (last) stop copied halfway to its neighbour, and selected
    editor.locator("#editor >> .stop").nth(2).click()
    editor.click("#stop-duplicate")
    assert [(round(p, 4), c) for p, c in stops(editor)] == [
        (0, "#ffffff"),
        (0.3333, "#9f9faf"),
        (0.5, "#3f3f5f"),
        (0.6667, "#3f3f5f"),
    ]
    assert selected_position(editor) == 0.5
    wait_settled(editor)
    doc = doc_of([(0, "#ffffff"), (1 / 3, "#9f9faf"), (0.5, "#3f3f5f"), (2 / 3, "#3f3f5f")])
    assert strip_texels(editor) == table_hex(doc)
    # each tool is one undo step
    editor.keyboard.press("Control+z")
    assert len(stops(editor)) == 3


def test_keyboard_moves_and_deletes_a_stop_with_undo(editor):
    handle = editor.locator("#editor >> .stop").nth(1)
    handle.focus()
    editor.keyboard.press("ArrowRight")
    assert handle.get_attribute("aria-valuenow") == "0.40625"  # one texel at W = 32
    editor.keyboard.press("Shift+ArrowRight")  # ten texels
    assert float(handle.get_attribute("aria-valuenow")) == pytest.approx(0.71875)
    wait_settled(editor)
    assert strip_texels(editor).count("#66667fff") == 23
    editor.keyboard.press("Control+z")
    editor.keyboard.press("Control+z")
    assert handle.get_attribute("aria-valuenow") == "0.375"
    editor.keyboard.press("Control+Shift+z")
    assert handle.get_attribute("aria-valuenow") == "0.40625"
    handle.focus()
    editor.keyboard.press("Delete")
    assert len(stops(editor)) == 1
    wait_settled(editor)
    assert strip_texels(editor) == ["#66667fff"] * 32
    # the remaining stop has focus, and the last stop can't be deleted
    editor.keyboard.press("Backspace")
    assert len(stops(editor)) == 1


def test_keyboard_only_recolour_add_delete_undo_redo(editor, tmp_path):
    grey = {
        "name": "Greys",
        "interpolation": "constant",
        "color_space": "srgb",
        "width": 16,
        "stops": [
            {"position": p, "color": c}
            for p, c in [(0, "#000000"), (0.25, "#444444"), (0.5, "#888888"), (0.75, "#cccccc")]
        ],
    }
    import_doc(editor, tmp_path, grey)
    doc = json.loads(json.dumps(grey))

    def table_is(stops):
        doc["stops"] = [{"position": p, "color": c} for p, c in stops]
        wait_settled(editor)
        assert strip_texels(editor) == table_hex(doc)

    editor.evaluate("document.activeElement?.blur()")
    tab_until(editor, "stop")  # the handles are one Tab stop: the selected (last) one
    assert selected_position(editor) == 0.75
    editor.keyboard.press("[")
    editor.keyboard.press("Alt+ArrowLeft")
    assert selected_position(editor) == 0.25  # stop 2 of 4
    # Tab on to the colour field: the selection stays on stop 2 the whole way
    tab_until(editor, "hex", each=lambda: selected_position(editor) == 0.25 or pytest.fail())
    editor.keyboard.type("#ff0000")
    editor.keyboard.press("Enter")
    table_is([(0, "#000000"), (0.25, "#ff0000"), (0.5, "#888888"), (0.75, "#cccccc")])
    # back to the handles (Shift+Tab lands on stop 2), add one halfway to its neighbour
    tab_until(editor, "stop", shift=True)
    assert selected_position(editor) == 0.25
    editor.keyboard.press("+")
    assert len(stops(editor)) == 5 and selected_position(editor) == 0.375
    table_is(
        [(0, "#000000"), (0.25, "#ff0000"), (0.375, "#ff0000"), (0.5, "#888888"), (0.75, "#cccccc")]
    )
    # Enter reaches the new stop's colour; then delete the grey after it
    editor.keyboard.press("Enter")
    assert editor.evaluate(ACTIVE) == "hex"
    editor.keyboard.type("#00ff00")
    editor.keyboard.press("Enter")
    tab_until(editor, "stop", shift=True)
    editor.keyboard.press("]")
    assert selected_position(editor) == 0.5
    editor.keyboard.press("Delete")
    after_delete = [(0, "#000000"), (0.25, "#ff0000"), (0.375, "#00ff00"), (0.75, "#cccccc")]
    table_is(after_delete)
    # undo brings the grey back, selected and focused; redo deletes it again
    editor.keyboard.press("Control+z")
    assert selected_position(editor) == 0.5 and editor.evaluate(ACTIVE) == "stop"
    table_is(
        [(0, "#000000"), (0.25, "#ff0000"), (0.375, "#00ff00"), (0.5, "#888888"), (0.75, "#cccccc")]
    )
    editor.keyboard.press("Control+Shift+z")
    table_is(after_delete)
    assert len(stops(editor)) == 4


def test_a_held_arrow_is_one_undo_step(editor):
    handle = editor.locator("#editor >> .stop").nth(1)
    handle.focus()
    editor.keyboard.down("ArrowRight")
    for _ in range(4):  # auto-repeat
        handle.dispatch_event("keydown", {"key": "ArrowRight", "repeat": True})
    editor.keyboard.up("ArrowRight")
    assert handle.get_attribute("aria-valuenow") == str(0.375 + 5 / 32)
    editor.keyboard.press("Control+z")
    assert handle.get_attribute("aria-valuenow") == "0.375"
    assert editor.is_disabled("#undo")


def test_a_stop_between_texel_centres_is_named_and_tooltips_give_the_band_start(
    editor, tmp_path, session
):
    _, _, url = session
    doc = {
        "name": "Rim",
        "interpolation": "constant",
        "color_space": "srgb",
        "width": 8,
        "stops": [{"position": 0, "color": "#404040"}, {"position": 0.948, "color": "#ffffff"}],
    }
    import_doc(editor, tmp_path, doc)
    white = editor.locator("#editor >> .stop").nth(1)
    assert "unreached" in white.get_attribute("class")
    assert "no texel at width 8" in white.get_attribute("aria-valuetext")
    warning = editor.inner_text("#stops-warning")
    assert "stop 2 (#ffffff at 0.948)" in warning.lower() and "width 8" in warning
    assert "#ffffffff" not in strip_texels(editor)
    # at width 20 the band starts at texel 19 (centre 0.975), not floor(0.948 × 20) = 18
    editor.fill("#width", "20")
    editor.press("#width", "Enter")
    wait_settled(editor)
    assert editor.inner_text("#stops-warning") == ""
    texels = editor.request.post(url + "api/ramps/sample", data={**doc, "width": 20}).json()
    first_white = next(i for i, t in enumerate(texels["texels"]) if t[:3] == [1, 1, 1])
    assert first_white == 19
    assert white.get_attribute("data-texel") == "19"
    assert "texel 19" in white.get_attribute("aria-valuetext")
    assert "(texel 19)" in white.get_attribute("title")


def drag_stop_to(page, index, u, modifier=None):
    """Drag stop ``index`` (by its centre) to ``u`` of the track's width, ``modifier`` held."""
    box = page.locator("#editor >> .stop").nth(index).bounding_box()
    track = page.locator("#editor >> .track").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    to = track["x"] + track["width"] * u
    if modifier:
        page.keyboard.down(modifier)
    page.mouse.move(x, y)
    page.mouse.down()
    for i in range(1, 9):
        page.mouse.move(x + (to - x) * i / 8, y + 2)
    page.mouse.up()
    if modifier:
        page.keyboard.up(modifier)


def test_snap_to_texels_puts_a_dragged_stop_on_a_texel_edge(editor, tmp_path, session):
    _, _, url = session
    doc = {
        "name": "Snap",
        "interpolation": "constant",
        "color_space": "srgb",
        "width": 8,
        "stops": [{"position": 0, "color": "#202020"}, {"position": 0.75, "color": "#ffffff"}],
    }
    import_doc(editor, tmp_path, doc)
    editor.check("#snap-texels")
    drag_stop_to(editor, 1, 0.33)
    assert stops(editor) == [[0, "#202020"], [0.375, "#ffffff"]]  # 3/8, exactly
    wait_settled(editor)
    snapped = {**doc, "stops": [doc["stops"][0], {"position": 0.375, "color": "#ffffff"}]}
    texels = editor.request.post(url + "api/ramps/sample", data=snapped).json()["texels"]
    assert [t[:3] == [1, 1, 1] for t in texels] == [False] * 3 + [True] * 5
    assert strip_texels(editor) == ["#202020ff"] * 3 + ["#ffffffff"] * 5
    assert editor.get_attribute("#editor >> .stop >> nth=1", "data-texel") == "3"
    # Shift inverts the setting for that drag: the stop goes where the pointer went
    drag_stop_to(editor, 1, 0.58, modifier="Shift")
    free = stops(editor)[1][0]
    assert free == pytest.approx(0.58, abs=0.01) and free * 8 != round(free * 8)
    # the setting is kept with the session
    editor.wait_for_function(
        "() => JSON.parse(localStorage.getItem('shade-table.session'))?.prefs?.snapTexels"
    )
    editor.reload()
    editor.wait_for_selector("html[data-ready]")
    assert editor.is_checked("#snap-texels")
    wait_settled(editor)
    drag_stop_to(editor, 1, 0.9)
    assert stops(editor)[1] == [0.875, "#ffffff"]


def test_click_on_the_bar_adds_a_stop(editor):
    track = editor.locator("#editor >> .track")
    box = track.bounding_box()
    track.click(position={"x": box["width"] * 0.75, "y": box["height"] / 2})
    got = stops(editor)
    assert len(got) == 3
    pos, colour = got[2]
    assert pos == pytest.approx(0.75, abs=0.01)
    assert colour == "#ffffff"  # the ramp's colour where it was added
    selected = editor.locator("#editor >> .stop[aria-selected=true]")
    assert float(selected.get_attribute("aria-valuenow")) == pos
    # the colour picker edits the new stop
    set_hex(editor, "#ff8800")
    wait_settled(editor)
    assert strip_texels(editor)[-1] == "#ff8800ff"
    assert strip_texels(editor)[12] == "#ffffffff"


def test_preview_image_follows_an_edit(editor):
    use_sphere_white(editor)
    before = editor.get_attribute("#view >> img", "src")
    # u at the sphere's centre is L·z ≈ 0.62 for the default light: the stop at 0.375 lights it
    editor.locator("#editor >> .stop").nth(1).click()
    set_hex(editor, "#2080e0")
    wait_settled(editor)
    assert editor.get_attribute("#view >> img", "src") != before
    r, g, b, _ = centre_pixel(editor)
    assert [r, g, b] == pytest.approx([0x20, 0x80, 0xE0], abs=6)
    assert editor.locator("#view >> .timings").inner_text().endswith("ms")


def test_latest_edit_wins_even_when_old_responses_arrive_last(editor):
    use_sphere_white(editor)
    # Hold back the first render's answer until every newer one has landed and the editor has
    # settled, then let it in: the stale answer arrives last, and the preview must still show
    # the newest ramp.
    editor.evaluate(
        """() => {
            const real = window.fetch;
            window.__renders = 0;
            window.__held = false;
            window.__landed = false;
            window.fetch = async (url, init) => {
              if (!String(url).includes('/api/render')) return real(url, init);
              const mine = ++window.__renders;
              const response = await real(url, {...init, signal: undefined});
              if (mine !== 1) return response;
              window.__held = true;
              await new Promise((release) => (window.__release = release));
              const parse = response.json.bind(response);
              // Flagged a task later, once the editor's handling of it (microtasks) is done.
              response.json = async () => {
                const body = await parse();
                setTimeout(() => (window.__landed = true));
                return body;
              };
              return response;
            };
        }"""
    )
    editor.locator("#editor >> .stop").nth(1).click()
    set_hex(editor, "#ff0000", enter=False)
    editor.wait_for_function("window.__held")
    for colour in ["#00ff00", "#0000ff", "#ffff00", "#10c040"]:
        set_hex(editor, colour, enter=False)
    wait_settled(editor)
    assert editor.evaluate("window.__renders") >= 2
    assert editor.evaluate("window.__held && !window.__landed")  # the old answer is still out
    editor.evaluate("window.__release()")
    editor.wait_for_function("window.__landed")
    wait_settled(editor)
    r, g, b, _ = centre_pixel(editor)
    assert [r, g, b] == pytest.approx([0x10, 0xC0, 0x40], abs=6)
    assert "#10c040" in editor.get_attribute("#view", "data-stops")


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


def test_import_shd_sets_the_stops(editor, tmp_path):
    # Lander's default.shd: 0.4 ×8, 0.9 ×21, 1.0 ×3
    path = tmp_path / "default.shd"
    path.write_text("\n".join(["0.4"] * 8 + ["0.9"] * 21 + ["1.0"] * 3) + "\n")
    editor.set_input_files("#import-file", str(path))
    editor.wait_for_function(
        "() => document.querySelectorAll('#editor').length && "
        "document.querySelector('#editor').ramp.stops.length === 3"
    )
    wait_settled(editor)
    greys = [round(0.4 * 255), round(0.9 * 255), 255]
    want = [greys[0]] * 8 + [greys[1]] * 21 + [greys[2]] * 3
    assert [p[0] for p in strip_pixels(editor)] == want
    assert editor.input_value("#width") == "32"
    assert editor.input_value("#ramp-name") == "default"


def test_dropping_a_file_imports_it(editor):
    editor.evaluate(
        """() => {
            const text = Array(16).fill("0.25").concat(Array(16).fill("0.75")).join("\\n");
            const dt = new DataTransfer();
            dt.items.add(new File([text], "halves.shd", {type: "text/plain"}));
            for (const type of ["dragenter", "dragover", "drop"]) {
              window.dispatchEvent(new DragEvent(type, {dataTransfer: dt, bubbles: true,
                                                        cancelable: true}));
            }
        }"""
    )
    editor.wait_for_function("() => document.querySelector('#editor').ramp.name === 'halves'")
    wait_settled(editor)
    want = [round(0.25 * 255)] * 16 + [round(0.75 * 255)] * 16
    assert [p[0] for p in strip_pixels(editor)] == want
    assert editor.locator("#drop").is_hidden()


def test_upload_obj_lists_and_renders_it(editor, tmp_path, session):
    _, log, _ = session
    path = tmp_path / "tetra.obj"
    path.write_text(OBJ_TETRA)
    editor.set_input_files("#mesh >> input[type=file]", str(path))
    select = editor.locator("#mesh >> select")
    # Wait for the selection, not just the option: an API test may have uploaded the same
    # bytes to this server already, so the option can exist before this upload finishes.
    editor.wait_for_function(
        "() => { const s = document.querySelector('#mesh').shadowRoot.querySelector('select');"
        " return s.selectedOptions[0]?.textContent.includes('tetra'); }"
    )
    mesh_id = select.input_value()
    assert "tetra" in select.locator("option:checked").inner_text()
    assert any(m == "POST" for m, _ in api_requests(log, "meshes"))
    wait_settled(editor)
    assert editor.get_attribute("#view", "data-mesh") == mesh_id
    assert editor.locator("#view >> [role=alert]").inner_text() == ""


CORPUS_BAD = Path("/work/shared/corpus/bad")


def test_a_bad_upload_names_the_file_in_words_and_keeps_the_mesh(editor, session):
    _, log, _ = session
    path = CORPUS_BAD / "malformed.obj"
    if not path.exists():
        pytest.fail(f"corpus file missing: {path}")
    editor.set_input_files("#mesh >> input[type=file]", str(path))
    editor.wait_for_function("() => document.querySelector('#mesh-error').textContent")
    message = editor.inner_text("#mesh-error")
    assert "malformed.obj" in message and "still shows torus" in message
    for internal in ("axis", "numpy", "Traceback", "Error("):
        assert internal not in message
    assert editor.locator("#mesh >> select").input_value() == "torus"
    # Chromium logs the refused upload itself; that one is expected
    log["errors"][:] = [e for e in log["errors"] if "status of 422" not in e]


def test_uploads_of_one_name_are_told_apart_and_can_be_removed(editor, tmp_path, session):
    _, log, _ = session
    select = editor.locator("#mesh >> select")
    labels = []
    for i, extra in enumerate(["", "v 1 1 1\nf 2 3 5\n"]):
        path = tmp_path / f"{i}" / "twin.obj"
        path.parent.mkdir()
        path.write_text(OBJ_TETRA + extra + f"# {time.time_ns()}\n")
        editor.set_input_files("#mesh >> input[type=file]", str(path))
        editor.wait_for_function(
            "n => [...document.querySelector('#mesh').shadowRoot.querySelectorAll('option')]"
            ".filter(o => o.textContent.startsWith('twin')).length >= n",
            arg=i + 1,
        )
        wait_settled(editor)
        labels.append(select.locator("option:checked").inner_text())
    assert labels[0] != labels[1]
    assert "4 tris" in labels[0] and "5 tris" in labels[1]
    mesh_id = select.input_value()
    editor.click("#mesh >> .remove")
    editor.wait_for_function(
        "id => !document.querySelector('#mesh').shadowRoot.querySelector(`option[value='${id}']`)",
        arg=mesh_id,
    )
    assert ("DELETE", f"{editor.url}api/meshes/{mesh_id}") in log["requests"]
    assert select.input_value() == "torus"
    assert editor.locator("#mesh >> .remove").is_hidden()  # a built-in can't be removed
    wait_settled(editor)


def test_save_then_reload_keeps_the_library_entry_and_updates_in_place(editor, session):
    _, log, _ = session
    name = f"Library test {time.time_ns()}"
    editor.fill("#ramp-name", name)
    editor.press("#ramp-name", "Enter")
    editor.click("#save")
    entry = editor.locator("#library li", has_text=name)
    entry.wait_for()
    assert [m for m, _ in api_requests(log, "ramps") if m in ("POST", "PUT")] == ["POST"]
    ramp_id = entry.get_attribute("data-id")
    tokens = json.loads(editor.evaluate("localStorage.getItem('shade-table.tokens')"))
    assert tokens.get(ramp_id)

    editor.reload()
    editor.wait_for_selector("html[data-ready]")
    wait_settled(editor)
    entry = editor.locator("#library li", has_text=name)
    entry.wait_for()
    assert entry.get_attribute("aria-current") == "true"
    # a later save is a PUT with the stored edit token
    log["requests"].clear()
    handle = editor.locator("#editor >> .stop").nth(1)
    handle.focus()
    editor.keyboard.press("ArrowRight")
    with editor.expect_response(lambda r: r.request.method == "PUT") as resp:
        editor.keyboard.press("Control+s")
    assert resp.value.status == 200
    assert resp.value.request.headers["x-edit-token"] == tokens[ramp_id]
    saved = editor.request.get(editor.url + f"api/ramps/{ramp_id}").json()
    assert saved["ramp"]["stops"][1]["position"] == 0.40625


def test_delete_needs_a_second_press(editor, session):
    _, log, _ = session
    entry, ramp_id = save_as(editor, f"Keep me {time.time_ns()}")
    delete = entry.locator(".del")
    assert delete.get_attribute("aria-label").startswith("Delete Keep me")
    # one press only arms it; Escape, leaving it, or waiting puts it back
    delete.click()
    assert delete.inner_text() == "Delete?"
    assert delete.get_attribute("aria-label").startswith("Confirm: delete")
    editor.keyboard.press("Escape")
    assert delete.inner_text() == ""
    delete.click()
    editor.keyboard.press("Shift+Tab")  # focus leaves the armed button
    assert delete.inner_text() == ""
    delete.focus()
    editor.keyboard.press("Enter")
    assert delete.inner_text() == "Delete?"
    editor.wait_for_selector(f"#library li[data-id='{ramp_id}'] .del:not(.confirm)", timeout=10_000)
    assert [m for m, _ in log["requests"] if m == "DELETE"] == []
    assert editor.request.get(editor.url + f"api/ramps/{ramp_id}").status == 200
    assert entry.count() == 1 and stored_tokens(editor).get(ramp_id)


def test_delete_by_keyboard_removes_the_entry_and_forgets_its_token(editor):
    name = f"Delete me {time.time_ns()}"
    entry, ramp_id = save_as(editor, name)
    token = stored_tokens(editor)[ramp_id]
    assert editor.evaluate("window.shadeTable.store.get().libraryId") == ramp_id
    delete = entry.locator(".del")
    delete.focus()
    editor.keyboard.press("Enter")
    with editor.expect_response(lambda r: r.request.method == "DELETE") as resp:
        editor.keyboard.press("Enter")
    assert resp.value.status == 204
    assert resp.value.request.headers["x-edit-token"] == token
    entry.wait_for(state="detached")
    assert editor.request.get(editor.url + f"api/ramps/{ramp_id}").status == 404
    assert ramp_id not in stored_tokens(editor)
    assert editor.evaluate("window.shadeTable.store.get().libraryId") is None
    assert editor.inner_text("#library-error") == ""
    # the focus stays in the library (or on Save when it is empty), not lost to <body>
    assert editor.evaluate("document.activeElement.matches('#library .open, #save')")
    editor.reload()
    editor.wait_for_selector("html[data-ready]")
    wait_settled(editor)
    assert editor.locator(f"#library li[data-id='{ramp_id}']").count() == 0
    assert editor.locator("#library li", has_text=name).count() == 0


def test_delete_shows_403_and_404_next_to_the_library(editor, session):
    _, log, _ = session
    _, ramp_id = save_as(editor, f"Refused {time.time_ns()}")
    token = stored_tokens(editor)[ramp_id]
    # a wrong token: 403, the entry stays
    editor.evaluate(
        """([id]) => {
        const t = JSON.parse(localStorage.getItem('shade-table.tokens'));
        t[id] = 'not-the-token';
        localStorage.setItem('shade-table.tokens', JSON.stringify(t));
    }""",
        [ramp_id],
    )
    editor.reload()
    editor.wait_for_selector("html[data-ready]")
    wait_settled(editor)
    delete = editor.locator(f"#library li[data-id='{ramp_id}'] .del")
    delete.click()
    with editor.expect_response(lambda r: r.request.method == "DELETE") as resp:
        delete.click()
    assert resp.value.status == 403
    editor.wait_for_function("() => document.querySelector('#library-error').textContent")
    assert "refused" in editor.inner_text("#library-error")
    assert editor.request.get(editor.url + f"api/ramps/{ramp_id}").status == 200
    assert editor.locator(f"#library li[data-id='{ramp_id}']").count() == 1
    # gone behind its back (deleted elsewhere): 404 says so, and the entry and token go
    r = editor.request.delete(editor.url + f"api/ramps/{ramp_id}", headers={"X-Edit-Token": token})
    assert r.status == 204
    delete.click()
    with editor.expect_response(lambda r: r.request.method == "DELETE") as resp:
        delete.click()
    assert resp.value.status == 404
    editor.locator(f"#library li[data-id='{ramp_id}']").wait_for(state="detached")
    assert "already gone" in editor.inner_text("#library-error")
    assert ramp_id not in stored_tokens(editor)
    # Chromium logs the two refused requests themselves; those two are expected here
    expected = [e for e in log["errors"] if "status of 403" in e or "status of 404" in e]
    assert len(expected) == 2
    log["errors"][:] = [e for e in log["errors"] if e not in expected]


def test_copy_texture_url_gives_the_saved_ramps_texels(editor, session):
    _, _, url = session
    editor.locator("#editor >> .stop").nth(1).click()
    set_hex(editor, "#2080e0")
    wait_settled(editor)
    entry, ramp_id = save_as(editor, f"Copied {time.time_ns()}")
    context = editor.context
    context.grant_permissions(["clipboard-read", "clipboard-write"], origin=url.rstrip("/"))
    try:
        link = entry.locator(".link")
        link.click()
        editor.wait_for_function(
            "() => document.querySelector('#toast').textContent.includes('Copied')"
        )
        copied = editor.evaluate("navigator.clipboard.readText()")
        assert copied == f"{url}api/ramps/{ramp_id}/texture.png"
        assert link.get_attribute("aria-expanded") == "true"
        r = editor.request.get(copied)
        assert r.status == 200 and r.headers["content-type"].startswith("image/png")
        got = png_pixels(r.body())
        want = saved_texels(editor, ramp_id)
        assert got == want
        assert [0x20, 0x80, 0xE0, 255] in got and got == strip_pixels(editor)
        # the export menu's formats are offered too: .tres for Godot
        entry.locator(".share .fmt").select_option("tres")
        entry.locator(".share .copy").click()
        copied = editor.evaluate("navigator.clipboard.readText()")
        assert copied == f"{url}api/ramps/{ramp_id}/texture.tres"
        r = editor.request.get(copied)
        assert r.status == 200 and r.text().startswith("[gd_resource")
        editor.keyboard.press("Escape")
        assert entry.locator(".share").is_hidden()
        assert link.get_attribute("aria-expanded") == "false"
    finally:
        context.clear_permissions()


def test_copy_texture_url_without_a_clipboard_selects_the_field(editor):
    entry, ramp_id = save_as(editor, f"No clipboard {time.time_ns()}")
    editor.evaluate(
        "Object.defineProperty(navigator, 'clipboard', {value: undefined, configurable: true})"
    )
    entry.locator(".link").focus()
    editor.keyboard.press("Enter")
    editor.wait_for_function(
        "() => document.querySelector('#toast').textContent.includes('Ctrl+C')"
    )
    field = editor.evaluate("""() => { const a = document.activeElement;
        return {cls: a.className, value: a.value, readOnly: a.readOnly,
                all: a.selectionStart === 0 && a.selectionEnd === a.value.length}; }""")
    assert field["cls"] == "url" and field["readOnly"] and field["all"]
    assert field["value"] == f"{editor.url}api/ramps/{ramp_id}/texture.png"
    r = editor.request.get(field["value"])
    assert r.status == 200
    assert png_pixels(r.body()) == saved_texels(editor, ramp_id)


def test_share_link_opens_the_ramp_read_only_and_save_a_copy_forks_it(editor, chromium):
    # someone else's ramp: saved over the API, so this browser holds no token for it
    doc = {
        "name": f"Theirs {time.time_ns()}",
        "interpolation": "constant",
        "color_space": "srgb",
        "width": 16,
        "stops": [{"position": 0, "color": "#102030"}, {"position": 0.5, "color": "#c08040"}],
    }
    created = editor.request.post(editor.url + "api/ramps", data=doc).json()
    context = chromium.new_context(viewport=VIEWPORT)  # a fresh profile
    context.set_default_timeout(TIMEOUT_MS)
    try:
        page = context.new_page()
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(editor.url + f"?ramp={created['id']}")
        page.wait_for_selector("html[data-ready]")
        wait_settled(page)
        assert stops(page) == [[0, "#102030"], [0.5, "#c08040"]]
        assert page.input_value("#ramp-name") == doc["name"]
        assert strip_texels(page) == table_hex(doc)
        assert "read-only" in page.inner_text("#shared-banner")
        assert page.evaluate("document.querySelector('#ramp-edit').inert")
        assert "ramp=" not in page.url  # a reload keeps the session, not the link
        # Save on a ramp that isn't ours asks for a copy's name; the original's is refused
        page.click("#save")
        page.locator("#copy-dialog").wait_for()
        page.fill("#copy-name", doc["name"])
        page.click("#copy-ok")
        assert "name of its own" in page.inner_text("#copy-error")
        page.fill("#copy-name", "Mine now")
        with page.expect_response(
            lambda r: r.request.method == "POST" and urlsplit(r.url).path == "/api/ramps"
        ) as resp:
            page.click("#copy-ok")
        copy = resp.value.json()
        assert resp.value.status == 201 and copy["id"] != created["id"]
        assert copy["name"] == "Mine now" and copy["ramp"]["stops"] == created["ramp"]["stops"]
        page.locator("#shared-banner").wait_for(state="hidden")
        assert not page.evaluate("document.querySelector('#ramp-edit').inert")
        assert page.evaluate("window.shadeTable.store.get().libraryId") == copy["id"]
        # the original is untouched
        original = editor.request.get(editor.url + f"api/ramps/{created['id']}").json()
        assert original["name"] == doc["name"]
        assert errors == []
    finally:
        context.close()


def test_library_row_copies_the_share_link(editor):
    entry, ramp_id = save_as(editor, f"Shared {time.time_ns()}")
    entry.locator(".link").click()
    assert entry.locator(".share-link").input_value() == f"{editor.url}?ramp={ramp_id}"


def test_new_unsaved_mark_and_save_updates_in_place(editor, session):
    _, log, _ = session
    assert editor.locator("#unsaved").is_visible()  # the default ramp was never saved
    _, ramp_id = save_as(editor, f"Marked {time.time_ns()}")
    editor.locator("#unsaved").wait_for(state="hidden")
    assert not editor.title().startswith("●")
    handle = editor.locator("#editor >> .stop").nth(1)
    handle.focus()
    editor.keyboard.press("ArrowRight")
    assert editor.locator("#unsaved").is_visible() and editor.title().startswith("●")
    log["requests"].clear()
    editor.click("#save")
    editor.locator("#unsaved").wait_for(state="hidden")
    assert [m for m, _ in api_requests(log, f"ramps/{ramp_id}")] == ["PUT"]
    editor.click("#new")
    assert editor.evaluate("window.shadeTable.store.get().libraryId") is None
    assert editor.input_value("#ramp-name") == "" and len(stops(editor)) == 2
    assert editor.locator("#unsaved").is_visible()


def test_library_search_sends_q(editor, session):
    _, log, _ = session
    tag = f"needle{time.time_ns()}"
    save_as(editor, f"Haystack {tag}")
    log["requests"].clear()
    editor.fill("#library-search", tag)
    editor.wait_for_function(
        "n => document.querySelectorAll('#library li[data-id]').length === n", arg=1
    )
    asked = [urlsplit(u).query for _, u in api_requests(log, "ramps")]
    assert f"q={tag}" in asked
    assert tag in editor.inner_text("#library")
    editor.fill("#library-search", tag + "-none")
    editor.wait_for_selector("#library li.empty")
    assert "No saved ramp" in editor.inner_text("#library")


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


def test_camera_up_z_is_sent_and_kept(editor, session):
    _, log, _ = session
    before = editor.get_attribute("#view >> img", "src")
    assert editor.input_value("#cam-up") == "auto"
    editor.select_option("#cam-up", "z")
    wait_settled(editor)
    bodies = render_bodies(log)
    assert bodies and bodies[-1]["camera"]["up"] == "z"
    assert bodies[-1]["mesh"] == "torus"
    assert editor.get_attribute("#view >> img", "src") != before  # the torus stood up
    # a view setting: not an undo step, and kept across a reload
    assert editor.is_disabled("#undo")
    editor.wait_for_function(
        "() => JSON.parse(localStorage.getItem('shade-table.session'))?.view?.camera?.up === 'z'"
    )
    log["posts"].clear()
    editor.reload()
    editor.wait_for_selector("html[data-ready]")
    wait_settled(editor)
    assert editor.input_value("#cam-up") == "z"
    assert render_bodies(log)[-1]["camera"]["up"] == "z"
    editor.select_option("#cam-up", "y")
    wait_settled(editor)
    assert render_bodies(log)[-1]["camera"]["up"] == "y"


def page_overflow(page):
    """How far the page and each panel scroll sideways (0 = not at all)."""
    return page.evaluate(
        """() => [document.scrollingElement.scrollWidth - innerWidth,
                  ...[...document.querySelectorAll('.panel')]
                     .map(p => p.scrollWidth - p.clientWidth)]"""
    )


@pytest.mark.parametrize("width", [800, 1000])
def test_nothing_scrolls_sideways_from_800px(editor, width):
    editor.set_viewport_size({"width": width, "height": 720})
    try:
        wait_settled(editor)
        assert all(x <= 0 for x in page_overflow(editor)), page_overflow(editor)
        # every control of the top bar and the preview is on the page, not off to the right
        for sel in ["#export", "#save", "#view", "#mesh", "#light-az"]:
            box = editor.locator(sel).bounding_box()
            assert box and box["x"] >= 0 and box["x"] + box["width"] <= width, sel
    finally:
        editor.set_viewport_size(VIEWPORT)


def test_screenshots(editor, tmp_path):
    """The README's pictures; they land in SHADE_TABLE_SCREENSHOTS=DIR when set (docs/images).
    Either way the shot must show the rendered knot in the preview, not an empty box."""
    out = Path(SCREENSHOTS) if SCREENSHOTS else tmp_path
    out.mkdir(parents=True, exist_ok=True)
    doc = {
        "name": "Dusk bands",
        "interpolation": "constant",
        "color_space": "srgb",
        "width": 32,
        "stops": [
            {"position": 0, "color": "#2d2a4a"},
            {"position": 0.3, "color": "#7c5a8c"},
            {"position": 0.62, "color": "#f0b58a"},
            {"position": 0.93, "color": "#fff6e8"},
        ],
    }
    path = tmp_path / "dusk-bands.json"
    path.write_text(json.dumps(doc))
    editor.set_input_files("#import-file", str(path))
    editor.wait_for_function("() => document.querySelector('#editor').ramp.stops.length === 4")
    if editor.locator("#mesh >> option[value=knot]").count():
        editor.locator("#mesh >> select").select_option("knot")
    editor.check("#ol-crease")
    wait_settled(editor)
    editor.locator("#editor >> .stop").nth(2).click()
    editor.click("#save")
    editor.locator("#library li", has_text="Dusk bands").wait_for()
    editor.wait_for_selector("#toast:not(.on)", state="attached", timeout=10_000)
    editor.locator("#strip").hover(position={"x": 180, "y": 10})  # the texel readout
    editor.wait_for_function(
        "() => document.querySelector('#strip').shadowRoot.querySelector('.readout')"
        ".textContent.startsWith('texel ')"
    )
    editor.screenshot(path=str(out / "editor.png"))
    _assert_preview_shows_the_ramp(out / "editor.png", editor, doc)
    try:
        for width, height in [(800, 900), (1280, 800), (1600, 900)]:
            editor.set_viewport_size({"width": width, "height": height})
            wait_settled(editor)  # settled() measures the preview, so the resize counts
            shot = out / f"editor-{width}.png"
            editor.screenshot(path=str(shot), full_page=True)
            _assert_preview_shows_the_ramp(shot, editor, doc)
    finally:
        editor.set_viewport_size(VIEWPORT)


def test_screenshots_of_a_style_and_the_generator(editor, tmp_path):
    """docs/images/editor-style.png: the knot in halftone with its options shown;
    editor-generator.png: the generator open over a four-band ramp."""
    out = Path(SCREENSHOTS) if SCREENSHOTS else tmp_path
    out.mkdir(parents=True, exist_ok=True)
    editor.locator("#mesh >> select").select_option("knot")
    editor.select_option("#style-kind", "halftone")
    editor.fill("#style-options input[name=cell]", "6")
    wait_settled(editor)
    editor.locator("#style-options input[name=cell]").blur()
    assert editor.locator("#style-options label").count() == 4  # cell, angle, ink, paper
    editor.screenshot(path=str(out / "editor-style.png"))
    editor.select_option("#style-kind", "cel")
    editor.click("#generate")
    generator(
        editor,
        bands=4,
        threshold=0.35,
        softness=0.15,
        highlightSize=0.08,
        highlightBrightness=0.7,
        shadow="#2d2a4a",
        lit="#f0b58a",
    )
    wait_settled(editor)
    editor.screenshot(path=str(out / "editor-generator.png"))
    editor.click("#gen-apply")


def _assert_preview_shows_the_ramp(png: Path, editor, doc):
    """Most of the preview's object pixels are ramp colours (× a white surface)."""
    from PIL import Image

    box = editor.locator("#view").bounding_box()
    with Image.open(png) as shot:
        view = shot.convert("RGB").crop(
            (
                int(box["x"]),
                int(box["y"]),
                int(box["x"] + box["width"]),
                int(box["y"] + box["height"]),
            )
        )
    colours = [tuple(int(s["color"][i : i + 2], 16) for i in (1, 3, 5)) for s in doc["stops"]]
    pixels = np.asarray(view, dtype=int).reshape(-1, 1, 3)
    near = (np.abs(pixels - np.array(colours)).max(-1) <= 6).any(-1).mean()
    assert near > 0.10, f"only {near:.1%} of the preview's pixels are ramp colours"
