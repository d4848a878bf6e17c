"""renderer/formats/cost.py: an export's bytes and work known from its options alone, and the
budget (ExportLimits) that refuses it naming the setting."""

import pytest

from renderer import formats
from renderer.errors import LimitError
from renderer.formats.cost import ExportLimits, check
from renderer.formats.options import WIDTH

LIMITS = ExportLimits()
MAX_WIDTH = int(WIDTH.hi or 0)


def largest(name: str) -> dict:
    """Every numeric option of a format at the top of its range (the spacing of a tonal art
    map at its bottom: fewer strokes are less work), and the first choice of the others."""
    out: dict = {}
    for spec in formats.FORMATS[name].options.values():
        if spec.kind in ("int", "float"):
            out[spec.name] = spec.lo if spec.name == "spacing" else spec.hi
        elif spec.kind == "choice":
            out[spec.name] = spec.choices[0]
    return formats.resolve(name, out)


@pytest.mark.parametrize("name", list(formats.FORMATS))
def test_every_format_at_its_defaults_is_within_budget(name):
    fmt = formats.FORMATS[name]
    target = {o.name: o.choices[0] for o in fmt.options.values() if o.required}
    cost = formats.estimate(name, formats.resolve(name, target), MAX_WIDTH)
    check(name, cost, LIMITS)
    assert cost.bytes > 0 and cost.work > 0


@pytest.mark.parametrize("name", list(formats.FORMATS))
def test_cost_grows_with_the_options_that_drive_it(name):
    """An option whose spec says it drives the cost does: the largest export costs more than
    the one at the defaults."""
    fmt = formats.FORMATS[name]
    target = {o.name: o.choices[0] for o in fmt.options.values() if o.required}
    small = formats.estimate(name, formats.resolve(name, target), 32)
    big = formats.estimate(name, {**largest(name), **target}, MAX_WIDTH)
    assert big.bytes >= small.bytes and big.work >= small.work
    if any(o.cost for o in fmt.options.values()):
        assert big.work > small.work and big.field in fmt.options


@pytest.mark.parametrize(
    "name,options,ramps,within",
    [
        # issue 19's reproductions: each is 200 within budget, or refused before any work
        ("atlas", {"width": "4096", "row_height": "62"}, 64, True),
        ("matcap", {"size": "4096"}, 1, True),
        ("png16", {"height": "4096", "width": "4096"}, 1, True),
        # the tonal art map's fill (issue 21) takes ~1 s at its largest: within budget now
        ("tam", {"size": "1024", "spacing": "1", "tones": "9"}, 1, True),
        ("tam", {"size": "1024", "spacing": "16", "tones": "9"}, 1, True),
        ("tam", {"size": "512", "spacing": "4"}, 1, True),
    ],
)
def test_reproductions(name, options, ramps, within):
    cost = formats.estimate(name, formats.resolve(name, options), 32, ramps)
    if within:
        check(name, cost, LIMITS)
        assert cost.bytes < 600 * 1024 * 1024
        return
    with pytest.raises(LimitError) as info:
        check(name, cost, LIMITS)
    assert info.value.field == "size" and "(max_export_work)" in info.value.message


def test_the_refusal_names_the_setting_and_the_option():
    cost = formats.estimate("matcap", formats.resolve("matcap", {"size": "4096"}), 32)
    with pytest.raises(LimitError) as info:
        check("matcap", cost, ExportLimits(max_export_bytes=64 * 1024 * 1024))
    assert info.value.field == "size"
    assert "over this server's limit of 64 MiB (max_export_bytes); lower size" in info.value.message
