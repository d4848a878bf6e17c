"""Mesh uploads (web/features/meshes.js, web/components/mesh-picker.js) in real Chromium: an upload
listed and rendered, a bad one named in words, twins told apart and removed.
"""

import time

import pytest

from tests.editor_page import api_requests, wait_settled

pytestmark = pytest.mark.browser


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


def test_a_bad_upload_names_the_file_in_words_and_keeps_the_mesh(editor, session, corpus):
    _, log, _ = session
    path = corpus / "bad" / "malformed.obj"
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
