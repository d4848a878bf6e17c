"""The editor's page layout (web/styles.css) in real Chromium: nothing scrolls sideways from 800 px,
and the README's screenshots, each showing the rendered mesh. ``SHADE_TABLE_SCREENSHOTS=DIR``
writes them there (``docs/images``).
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from tests.editor_page import VIEWPORT, generator, wait_settled

pytestmark = pytest.mark.browser


SCREENSHOTS = os.environ.get("SHADE_TABLE_SCREENSHOTS")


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
