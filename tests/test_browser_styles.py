"""The style panel (web/features/styles.js) in real Chromium: options built from the schema,
halftone and textured previews, the matcap download.
"""

from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import pytest

from tests.editor_page import (
    changed_fraction,
    preview_image,
    render_bodies,
    rgba,
    use_sphere_white,
    wait_settled,
)

pytestmark = pytest.mark.browser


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
