"""Ramp semantics (docs/DESIGN.md §2) against independently worked values."""

import math

import numpy as np
import pytest

from renderer.errors import LimitError, RampError
from renderer.ramp.color import format_hex, linear_to_oklab, parse_hex, srgb_to_linear
from renderer.ramp.model import Ramp, Stop, evaluate, sample

BLACK, WHITE = (0.0, 0.0, 0.0, 1.0), (1.0, 1.0, 1.0, 1.0)


def ramp(stops, interpolation="constant", color_space="srgb", width=32):
    return Ramp.create(stops, interpolation, color_space, width)


def test_two_tone_reference():
    dark = parse_hex("#66667f")
    r = Ramp.from_dict(
        {
            "stops": [
                {"position": 0.0, "color": "#66667f"},
                {"position": 0.375, "color": "#ffffff"},
            ],
            "width": 32,
        }
    )
    t = sample(r)
    assert t.shape == (32, 4) and t.dtype == np.float32
    assert np.array_equal(t[:12], np.tile(np.float32(dark), (12, 1)))
    assert np.array_equal(t[12:], np.ones((20, 4), np.float32))


def test_texel_centres():
    # The edge at 0.5 of a 4-texel table: centres 0.125, 0.375 | 0.625, 0.875.
    t = sample(ramp([(0, BLACK), (0.5, WHITE)], width=4))
    assert t[:, 0].tolist() == [0, 0, 1, 1]
    # A stop exactly on a texel centre (0.375) includes that texel.
    t = sample(ramp([(0, BLACK), (0.375, WHITE)], width=4))
    assert t[:, 0].tolist() == [0, 1, 1, 1]


def test_linear_srgb_midpoint():
    t = evaluate(ramp([(0, BLACK), (1, WHITE)], "linear"), np.array([0.25, 0.5]))
    assert t[:, 0] == pytest.approx([0.25, 0.5])


def test_linear_light_midpoint():
    # Halfway in linear light is 0.5 linear, sRGB-encoded 1.055 * 0.5 ** (1 / 2.4) - 0.055.
    v = evaluate(ramp([(0, BLACK), (1, WHITE)], "linear", "linear"), np.array([0.5]))[0, 0]
    assert v == pytest.approx(1.055 * 0.5 ** (1 / 2.4) - 0.055, abs=1e-12)
    assert v == pytest.approx(0.735356983, abs=1e-8)


def test_oklab_midpoint_black_white():
    # Oklab L of white is 1 and of black 0; L = 0.5 -> linear 0.5 ** 3 = 0.125 -> sRGB 0.38857.
    assert linear_to_oklab(np.array([1.0, 1.0, 1.0]))[0] == pytest.approx(1.0, abs=1e-6)
    v = evaluate(ramp([(0, BLACK), (1, WHITE)], "linear", "oklab"), np.array([0.5]))[0]
    expected = 1.055 * 0.125 ** (1 / 2.4) - 0.055
    assert expected == pytest.approx(0.388573, abs=1e-6)
    assert v[:3] == pytest.approx([expected] * 3, abs=2e-5)
    assert srgb_to_linear(np.array(v[0])) == pytest.approx(0.125, abs=2e-5)


def test_smooth_midpoint_and_quarter():
    r = ramp([(0, BLACK), (1, WHITE)], "smooth")
    v = evaluate(r, np.array([0.25, 0.5, 0.75]))[:, 0]
    # 3t² − 2t³: 0.15625, 0.5, 0.84375
    assert v == pytest.approx([0.15625, 0.5, 0.84375], abs=1e-12)


def test_smooth_between_neighbours_only():
    r = ramp([(0, BLACK), (0.5, (0.5, 0.5, 0.5, 1)), (1, WHITE)], "smooth")
    v = evaluate(r, np.array([0.125, 0.75]))[:, 0]
    # t = 0.25 in the first span: 0.5 * 0.15625; t = 0.5 in the second: 0.5 + 0.5 * 0.5
    assert v == pytest.approx([0.078125, 0.75], abs=1e-12)


def test_cubic_passes_through_stops_and_matches_catmull_rom():
    stops = [(0, BLACK), (0.25, (0.8, 0.8, 0.8, 1)), (0.5, (0.2, 0.2, 0.2, 1)), (1, WHITE)]
    r = ramp(stops, "cubic")
    at = evaluate(r, np.array([0.0, 0.25, 0.5, 1.0]))[:, 0]
    assert at == pytest.approx([0.0, 0.8, 0.2, 1.0], abs=1e-12)
    # Middle of span 0.25..0.5 (t = 0.5): Catmull-Rom = (-p0 + 9p1 + 9p2 - p3) / 16
    mid = evaluate(r, np.array([0.375]))[0, 0]
    assert mid == pytest.approx((-0.0 + 9 * 0.8 + 9 * 0.2 - 1.0) / 16, abs=1e-12)
    # First span, ends duplicated: p0 = p1 = 0, p2 = 0.8, p3 = 0.2, t = 0.5
    first = evaluate(r, np.array([0.125]))[0, 0]
    assert first == pytest.approx((-0 + 0 + 9 * 0.8 - 0.2) / 16, abs=1e-12)


def test_cubic_clamped():
    stops = [(0, BLACK), (0.4, WHITE), (0.6, WHITE), (1, BLACK)]
    v = evaluate(ramp(stops, "cubic"), np.linspace(0, 1, 101))
    assert v.min() >= 0 and v.max() <= 1
    # Catmull-Rom overshoots between the two whites; the clamp holds it at 1.
    assert v[50, 0] == 1.0


def test_end_colours_outside_stops():
    r = ramp([(0.25, BLACK), (0.75, WHITE)], "linear")
    v = evaluate(r, np.array([0.0, 0.1, 0.9, 1.0]))[:, 0]
    assert v.tolist() == [0.0, 0.0, 1.0, 1.0]


def test_duplicate_position_later_wins():
    red, blue = (1.0, 0, 0, 1), (0, 0, 1.0, 1)
    r = ramp([(0, BLACK), (0.5, red), (0.5, blue), (1, WHITE)], "linear")
    at = evaluate(r, np.array([0.5]))[0]
    assert tuple(at) == blue
    before = evaluate(r, np.array([0.49999]))[0]
    assert before[0] == pytest.approx(1.0, abs=1e-4)  # approaching red from the left
    c = ramp([(0, BLACK), (0.5, red), (0.5, blue)])
    assert tuple(evaluate(c, np.array([0.5]))[0]) == blue


def test_unsorted_stops_are_sorted_stably():
    red, blue = (1.0, 0, 0, 1), (0, 0, 1.0, 1)
    r = ramp([(1, WHITE), (0.5, red), (0, BLACK), (0.5, blue)])
    assert [s.position for s in r.stops] == [0, 0.5, 0.5, 1]
    assert r.stops[1].color == red and r.stops[2].color == blue


def test_single_stop_every_mode():
    for interpolation in ("constant", "linear", "smooth", "cubic"):
        t = sample(ramp([(0.3, (0.2, 0.4, 0.6, 0.8))], interpolation))
        assert np.array_equal(t, np.tile(np.float32([0.2, 0.4, 0.6, 0.8]), (32, 1)))


def test_widths_2_and_4096():
    r = ramp([(0, BLACK), (1, WHITE)], "linear")
    assert sample(r, 2)[:, 0].tolist() == [0.25, 0.75]
    t = sample(r, 4096)
    assert t.shape == (4096, 4)
    assert t[0, 0] == np.float32(0.5 / 4096)


def test_half_lambert():
    r = ramp([(0, BLACK), (0.5, WHITE)], width=8)
    # Texel i holds the clamped ramp at max(2u' - 1, 0): u' = 0.0625 ... 0.9375
    t = sample(r, mapping="half_lambert")
    # u = 0, 0, 0, 0, 0.125, 0.375, 0.625, 0.875
    assert t[:, 0].tolist() == [0, 0, 0, 0, 0, 0, 1, 1]


def test_linear_encoding():
    t = sample(ramp([(0, (0.5, 0.5, 0.5, 0.5))]), encoding="linear")
    assert t[0, 0] == pytest.approx(((0.5 + 0.055) / 1.055) ** 2.4, abs=1e-7)
    assert t[0, 3] == 0.5  # alpha is never transformed


def test_document_round_trip():
    doc = {
        "version": 1,
        "name": "x",
        "stops": [{"position": 0.0, "color": "#102030"}, {"position": 0.5, "color": "#ffffff80"}],
        "interpolation": "smooth",
        "color_space": "oklab",
        "width": 64,
    }
    assert Ramp.from_dict(doc).to_dict() == doc
    assert format_hex((1, 1, 1, 1)) == "#ffffff"


@pytest.mark.parametrize(
    ("doc", "error", "field"),
    [
        ({"stops": [{"position": 1.5, "color": "#000000"}]}, RampError, "stops[0].position"),
        ({"stops": [{"position": -0.1, "color": "#000000"}]}, RampError, "stops[0].position"),
        ({"stops": [{"position": math.nan, "color": "#000000"}]}, RampError, "stops[0].position"),
        ({"stops": [{"position": "0", "color": "#000000"}]}, RampError, "stops[0].position"),
        ({"stops": [{"position": 0, "color": "#00000"}]}, RampError, "stops[0].color"),
        ({"stops": [{"position": 0, "color": "red"}]}, RampError, "stops[0].color"),
        ({"stops": [{"position": 0, "color": "#gg0000"}]}, RampError, "stops[0].color"),
        ({"stops": [{"position": 0}]}, RampError, "stops[0].color"),
        ({"stops": []}, RampError, "stops"),
        ({"stops": "no"}, RampError, "stops"),
        (
            {"stops": [{"position": i / 9999, "color": "#000000"} for i in range(10000)]},
            LimitError,
            "stops",
        ),
        ({"stops": [{"position": 0, "color": "#000000"}], "width": 1}, RampError, "width"),
        ({"stops": [{"position": 0, "color": "#000000"}], "width": 10000}, LimitError, "width"),
        ({"stops": [{"position": 0, "color": "#000000"}], "width": math.nan}, RampError, "width"),
        ({"stops": [{"position": 0, "color": "#000000"}], "width": 3.5}, RampError, "width"),
        (
            {"stops": [{"position": 0, "color": "#000000"}], "interpolation": "step"},
            RampError,
            "interpolation",
        ),
        (
            {"stops": [{"position": 0, "color": "#000000"}], "color_space": "hsv"},
            RampError,
            "color_space",
        ),
        ({"stops": [{"position": 0, "color": "#000000"}], "version": 2}, RampError, "version"),
        ({"stops": [{"position": 0, "color": "#000000"}], "bogus": 1}, RampError, "bogus"),
    ],
)
def test_bad_documents(doc, error, field):
    with pytest.raises(error) as info:
        Ramp.from_dict(doc)
    assert info.value.field == field
    assert type(info.value) is error


def test_bad_create_arguments():
    with pytest.raises(RampError) as info:
        Ramp.create([Stop(0, (math.nan, 0, 0, 1))])
    assert info.value.field == "stops[0].color"
    with pytest.raises(RampError):
        Ramp.create([(0.0,)])
    with pytest.raises(RampError) as info:
        sample(ramp([(0, BLACK)]), mapping="lambert")
    assert info.value.field == "mapping"
