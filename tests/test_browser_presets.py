"""The presets menu (web/features/presets.js) in real Chromium: a preset's swatch sets the strip to
its texels.
"""

import pytest

from renderer.ramp.model import Ramp
from tests.editor_page import strip_pixels, strip_texels, wait_settled

pytestmark = pytest.mark.browser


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
