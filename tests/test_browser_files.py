"""Importing ramp files (web/features/files.js) in real Chromium: through the Import button and
as a dropped file."""

import pytest

from tests.editor_page import strip_pixels, wait_settled

pytestmark = pytest.mark.browser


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
