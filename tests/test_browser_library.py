"""The library (web/features/library.js, library-row.js) in real Chromium against the real server:
save and update in place, delete with a second press, 403 and 404, texture URLs, share links,
the unsaved mark, search.
"""

import json
import time
from urllib.parse import urlsplit

import pytest

from tests.editor_page import (
    TIMEOUT_MS,
    VIEWPORT,
    api_requests,
    png_pixels,
    save_as,
    saved_texels,
    set_hex,
    stops,
    stored_tokens,
    strip_pixels,
    strip_texels,
    table_hex,
    wait_settled,
)

pytestmark = pytest.mark.browser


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
