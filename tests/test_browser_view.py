"""The preview (web/components/render-view.js, light-widget.js, web/features/preview.js,
view-controls.js) in real Chromium against the real server: orbiting and aiming the light by
mouse, drafts during a drag and the full frame after it, latest-wins rendering, the up axis.
"""

import numpy as np
import pytest

from tests.editor_page import (
    api_render_png,
    centre_pixel,
    changed_fraction,
    drag,
    is_draft_render,
    preview_image,
    render_bodies,
    rgba,
    set_hex,
    use_sphere_white,
    wait_settled,
)

pytestmark = pytest.mark.browser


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
