"""Driving the editor page in the browser tests (tests/test_browser_*.py): waiting until it
has settled, reading its stops, strip and preview, and the requests it sent. The ``editor`` and
``session`` fixtures are in tests/fixtures_web.py.
"""

import json
from urllib.parse import urlsplit

import numpy as np

from renderer.ramp.model import Ramp

VIEWPORT = {"width": 1280, "height": 800}
TIMEOUT_MS = 20_000
# a same-origin page that isn't the editor (routed by the ``session`` fixture, fixtures_web.py)
BLANK = "__blank__"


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


def drag(page, selector, dx, dy=0, steps=10, button="left"):
    """Press at the centre of ``selector``, move by (dx, dy) in ``steps`` steps, release."""
    box = page.locator(selector).bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down(button=button)
    for i in range(1, steps + 1):
        page.mouse.move(x + dx * i / steps, y + dy * i / steps)
    page.mouse.up(button=button)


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


def changed_fraction(a, b, levels=8):
    """The share of pixels where two same-sized images differ by more than ``levels``."""
    assert a.shape == b.shape
    return float((np.abs(a.astype(int) - b.astype(int)).max(-1) > levels).mean())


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
