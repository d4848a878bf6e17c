"""renderer/formats/options.py: every writer option of every format is a typed spec, and
``resolve`` is the one place a sent option is checked. The tests loop over the registry."""

import io
import json
import zipfile
from dataclasses import replace

import pytest

from renderer import formats
from renderer.errors import LimitError
from renderer.formats import atlas
from renderer.formats.base import file_stem, strip_controls
from renderer.formats.options import WIDTH, Option, OptionError
from renderer.ramp.presets import PRESETS

KINDS = {"int", "float", "choice", "bool", "string"}
RAMP = PRESETS["lander-two-tone"]
EVERY_OPTION = [
    (name, spec) for name, fmt in formats.FORMATS.items() for spec in (WIDTH, *fmt.options.values())
]


def required(name: str) -> dict:
    """The least a format needs: its first choice of each required option."""
    return {o.name: o.choices[0] for o in formats.FORMATS[name].options.values() if o.required}


def bad_values(spec: Option) -> list[object]:
    """Values of the wrong type or outside the spec, as a query string would send them."""
    if spec.kind in ("int", "float"):
        out: list[object] = ["wide", str(spec.lo - 1), "nan", "1e999"]
        return out + ([] if spec.kind == "float" else ["2.5", "²"])
    if spec.kind == "choice":
        return ["nope", "", spec.choices[0].upper() + "x"]
    if spec.kind == "bool":
        return ["maybe"]
    return ["x" * 201, "</style><script>"] if spec.check else ["x" * 201]


@pytest.mark.parametrize("name,spec", EVERY_OPTION, ids=lambda v: getattr(v, "name", v))
def test_every_option_is_typed_and_its_default_valid(name, spec):
    described = spec.describe()
    assert described["type"] in KINDS and described["description"]
    if spec.kind in ("int", "float"):
        assert described["min"] <= described["max"]
    if spec.kind == "choice":
        assert described["choices"] and (spec.required or spec.default in spec.choices)
    if spec.default is not None:  # a default is a value its own spec takes
        assert spec.parse(spec.default) is not None or spec.nullable
    else:
        assert spec.required or spec.default_text, "no default and not required"


@pytest.mark.parametrize("name,spec", EVERY_OPTION, ids=lambda v: getattr(v, "name", v))
def test_every_bad_value_is_refused_naming_the_option(name, spec):
    for value in bad_values(spec):
        with pytest.raises((OptionError, LimitError)) as info:
            formats.resolve(name, {**required(name), spec.name: value})
        assert info.value.field == spec.name, value
        if spec.kind in ("int", "float"):
            assert f"between {spec.lo:g} and {spec.hi:g}" in info.value.message
        if spec.kind == "choice":
            assert all(c in info.value.message for c in spec.choices)


@pytest.mark.parametrize("name", list(formats.FORMATS))
def test_an_unknown_option_is_refused_naming_it(name):
    with pytest.raises(OptionError) as info:
        formats.resolve(name, {**required(name), "foo": "1"})
    assert info.value.field == "foo"
    assert f"format {name} takes no option 'foo'" in info.value.message


@pytest.mark.parametrize("name", list(formats.FORMATS))
def test_every_format_writes_with_its_defaults(name):
    values = formats.resolve(name, required(name))
    assert set(values) == {"width", *formats.FORMATS[name].options}
    assert len(formats.write_resolved(RAMP, name, values)) > 0


def test_a_required_option_missing_is_named():
    with pytest.raises(OptionError) as info:
        formats.resolve("bundle", {})
    assert info.value.field == "target" and "godot" in info.value.message


def test_values_come_typed():
    values = formats.resolve("tam", {"size": "64", "spacing": "2", "cross_from": "none"})
    assert values["size"] == 64 and values["spacing"] == 2.0 and values["cross_from"] is None
    assert formats.resolve("matcap", {"light": "0, 2, 0"})["light"] == (0.0, 1.0, 0.0)
    assert formats.resolve("bin", {"channels": 3})["channels"] == "3"


def test_over_the_top_of_a_range_is_a_limit():
    """413 as every limit: a deployment could raise it (errors.whole_number's rule)."""
    with pytest.raises(LimitError) as info:
        formats.resolve("png", {"height": "100000"})
    assert info.value.field == "height" and "between 1 and 4096" in info.value.message


@pytest.mark.parametrize(
    "selector",
    [
        "</style><script>alert(1)</script>",
        "@import url(https://evil.example/x.css)",
        "a { color: red }",
        "a}b",
        "a; b",
        ".x /* */",
        "a\\62 c",
        ".x:has(url(x))",
        "[data-x='unclosed]",
        "> a",
        "",
    ],
)
def test_css_selector_refuses_what_is_not_a_selector(selector):
    with pytest.raises(OptionError) as info:
        formats.write(RAMP, "css", selector=selector)
    assert info.value.field == "selector" and "CSS selector" in info.value.message


@pytest.mark.parametrize(
    "selector", [".toon", "#panel > .ramp:hover", 'div.a, span[data-x="y"]', "*", ":root"]
)
def test_css_selector_takes_selectors(selector):
    css = formats.write(RAMP, "css", selector=selector).decode()
    assert f"\n{selector} {{\n" in css


@pytest.mark.parametrize("name", list(formats.FORMATS))
def test_extensions_come_from_the_format(name):
    for ext in formats.FORMATS[name].extensions():
        assert formats.format_for_path(f"toon{ext}") == name
        assert formats.name_from_path(f"Toon{ext}") == "Toon"


def test_atlas_indexes_every_ramp_under_a_unique_name():
    ramps = [replace(RAMP, name=n) for n in ("a-2", "a", "a")]
    index = json.loads(
        zipfile.ZipFile(io.BytesIO(atlas.write_atlas(ramps))).read("atlas.json").decode()
    )
    names = [r["name"] for r in index["ramps"]]
    assert names == ["a-2", "a", "a-3"] and len(index["v"]) == 3
    later = [replace(RAMP, name=n) for n in ("a", "a", "a-2")]
    assert atlas.build(later, None, 1, 1, "clamped").names == ["a", "a-3", "a-2"]


def test_control_and_bidi_characters_leave_file_names():
    assert strip_controls("a\x00b\u202ec\u2066d\u200fe\x1b") == "abcde"
    assert file_stem("evil\u202egpj.exe") == "evilgpj.exe"
    data = formats.write(replace(RAMP, name="ev\x00il\u202egpj"), "tam", size="16")
    assert zipfile.ZipFile(io.BytesIO(data)).namelist()[0] == "evilgpj.tam.png"
