"""``resolution``: the same picture at a lower resolution (issue 12: the editor's drag frames).

The image is drawn at size × resolution with every size given in output pixels (outline widths,
soften, style cells and periods) scaled with it, so it is what a render at the smaller size with
those sizes scaled by hand gives, byte for byte; scaled back up it shows lines and patterns as
wide as the full frame does."""

import numpy as np
import pytest

from renderer.mesh import builtins
from renderer.ramp.model import Ramp
from renderer.render.params import ParamsError, RenderParams

pytestmark = pytest.mark.gl

BANDS = Ramp.create([(0.0, (0.15, 0.15, 0.3)), (0.45, (0.6, 0.6, 0.75)), (0.8, (1, 1, 1))])


def outline(silhouette: float, material: float) -> dict:
    return {
        "silhouette": {"width": silhouette},
        "material": {"width": material},
        "crease": {"width": material, "angle": 30},
    }


@pytest.mark.parametrize(
    "style, scaled",
    [
        ({"kind": "cel"}, {"kind": "cel"}),
        (
            {"kind": "halftone", "cell": 8, "angle": 30},
            {"kind": "halftone", "cell": 4, "angle": 30},
        ),
        (
            {"kind": "textured", "pattern": "dots", "period": 12},
            {"kind": "textured", "pattern": "dots", "period": 6},
        ),
    ],
)
def test_half_the_resolution_is_the_half_size_render_with_its_sizes_halved(render, style, scaled):
    mesh = builtins.knot()
    common = {"camera": {"yaw": 35, "pitch": 15}, "background": "#3a3d42"}
    # large enough that the silhouette does not widen the framing margin (renderer/render/scene.py
    # frame_margin: it counts a pixel beside the line, which does not scale)
    half = render(
        mesh,
        BANDS,
        size=[480, 320],
        resolution=0.5,
        outline=outline(6, 2),
        soften=2,
        style=style,
        **common,
    )
    by_hand = render(
        mesh, BANDS, size=[240, 160], outline=outline(3, 1), soften=1, style=scaled, **common
    )
    assert half.image.shape == by_hand.image.shape == (160, 240, 4)
    assert np.array_equal(half.image, by_hand.image)


def test_resolution_one_is_the_render_as_before(render):
    mesh = builtins.torus()
    plain = render(mesh, BANDS, size=[96, 96], style={"kind": "halftone", "cell": 5})
    same = render(mesh, BANDS, size=[96, 96], resolution=1.0, style={"kind": "halftone", "cell": 5})
    assert np.array_equal(plain.image, same.image)


def test_a_draft_at_half_the_resolution_is_a_quarter_of_the_pixels(render):
    res = render(builtins.torus(), BANDS, size=[576, 728], quality="draft", resolution=0.5)
    assert res.image.shape[:2] == (364, 288)


@pytest.mark.parametrize("value", [0.1, 0, 1.5, "half", None])
def test_a_resolution_out_of_range_is_refused_naming_it(value):
    with pytest.raises(ParamsError) as info:
        RenderParams.from_dict({"resolution": value})
    assert info.value.field == "resolution"
