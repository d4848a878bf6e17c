"""The ramp editor (web/components/ramp-editor.js, web/features/ramp-panel.js) in real Chromium:
stops dragged, clicked in, moved and deleted by keyboard, snapped to texels, and the sampled
strip (web/components/texel-strip.js) that follows them, with undo.
"""

import json

import pytest

from tests.editor_page import (
    ACTIVE,
    import_doc,
    selected_position,
    set_hex,
    stops,
    strip_texels,
    tab_until,
    table_hex,
    wait_settled,
)

pytestmark = pytest.mark.browser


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
