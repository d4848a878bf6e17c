import re

import numpy as np
import pytest

from renderer.errors import RampError
from renderer.ramp.color import parse_hex
from renderer.ramp.model import Ramp
from renderer.ramp.presets import DESCRIPTIONS, PRESETS, describe, get_preset, lander_table


def test_ids_are_kebab_case_and_described():
    assert {
        "lander-two-tone",
        "lander-default",
        "lander-oneshad",
        "three-band",
        "four-band",
        "highlight",
        "gooch",
        "gouraud",
    } <= set(PRESETS)
    for key, ramp in PRESETS.items():
        assert re.fullmatch(r"[a-z0-9]+(-[a-z0-9]+)*", key)
        assert ramp.name and DESCRIPTIONS[key]
        Ramp.from_dict(ramp.to_dict())  # every preset is a valid document


def test_lander_two_tone():
    t = get_preset("lander-two-tone").sample()
    assert np.array_equal(t[:12], np.tile(np.float32(parse_hex("#66667f")), (12, 1)))
    assert np.all(t[12:] == 1)


def test_lander_default_table():
    t = PRESETS["lander-default"].sample()
    assert t[:, 0].tolist() == np.float32([0.4] * 8 + [0.9] * 21 + [1.0] * 3).tolist()
    assert np.all(t[:, 0] == t[:, 2]) and np.all(t[:, 3] == 1)


def test_lander_oneshad_table():
    t = PRESETS["lander-oneshad"].sample()
    assert t[:, 0].tolist() == np.float32([0.4] * 14 + [1.0] * 18).tolist()


def test_bands():
    r = lander_table(shadow_level=0.4, lit_level=1.0, threshold=0.25, bands=4)
    assert [s.position for s in r.stops] == [0.0, 0.25, 0.5, 0.75]
    assert [s.color[0] for s in r.stops] == pytest.approx([0.4, 0.6, 0.8, 1.0])
    assert r.interpolation == "constant"


def test_highlight_and_colours():
    r = lander_table(
        shadow_color="#ff0000",
        lit_color="#0000ff",
        highlight_level=1.0,
        highlight_threshold=0.9,
        highlight_color="#ffff00",
        bands=3,
    )
    assert [s.position for s in r.stops] == pytest.approx([0, 0.375, 0.6375, 0.9])
    assert r.stops[0].color == pytest.approx((0.4, 0, 0, 1))
    assert r.stops[2].color == pytest.approx((0, 0, 1, 1))
    assert r.stops[-1].color == (1.0, 1.0, 0.0, 1.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"threshold": 0}, "threshold"),
        ({"threshold": 1.5}, "threshold"),
        ({"bands": 1}, "bands"),
        ({"bands": 99}, "bands"),
        ({"shadow_level": -1}, "shadow_level"),
        ({"highlight_level": 1.0, "highlight_threshold": 0.2}, "highlight_threshold"),
        ({"shadow_color": "grey"}, "shadow_color"),
    ],
)
def test_bad_arguments(kwargs, field):
    with pytest.raises(RampError) as info:
        lander_table(**kwargs)
    assert info.value.field == field


def test_gooch_and_gouraud():
    gooch = PRESETS["gooch"]
    assert (gooch.interpolation, gooch.color_space) == ("linear", "oklab")
    t = gooch.sample()
    assert t[0, 2] > t[0, 0] and t[-1, 0] > t[-1, 2]  # cool to warm
    gouraud = PRESETS["gouraud"].sample(encoding="linear")
    # Linear in light: the decoded table is u itself at texel centres.
    assert gouraud[:, 0] == pytest.approx((np.arange(32) + 0.5) / 32, abs=1e-6)


def test_get_preset_unknown_lists_choices():
    with pytest.raises(RampError) as info:
        get_preset("nope")
    assert "'nope'" in info.value.message and "lander-two-tone" in info.value.message


def test_describe():
    items = describe()
    assert [i["id"] for i in items] == list(PRESETS)
    assert set(items[0]) == {"id", "name", "description", "ramp"}
    assert items[0]["ramp"]["version"] == 1
