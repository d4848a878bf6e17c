"""The ramp generator and the stop tools (web/features/generator.js, web/ramp-generator.js) in real
Chromium: bands, threshold, highlight and softness live in the dialog, reverse, distribute and
duplicate, each one undo step.
"""

import pytest

from tests.editor_page import (
    doc_of,
    generator,
    selected_position,
    stops,
    strip_texels,
    table_hex,
    wait_settled,
)

pytestmark = pytest.mark.browser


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
