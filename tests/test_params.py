"""The render request's parameters (renderer/render/params.py): the design's defaults, the
shorthands, and every bad field named (no GL)."""

import numpy as np
import pytest

from renderer.errors import LimitError, ShadeTableError
from renderer.render.params import Camera, RenderParams


def test_defaults_match_the_design():
    p = RenderParams.from_dict({})
    assert p.size == (512, 512)
    # The design's example says y-up; "auto" keeps that for glTF/OBJ and turns STL (CAD) z-up.
    assert p.camera == Camera(
        yaw=30, pitch=20, zoom=1.0, fov=35, projection="perspective", up="auto"
    )
    assert p.camera.for_mesh("glb").up == "y"
    assert p.light.direction == (0.5, 0.6, 0.62) and p.light.space == "view"
    assert p.outline.silhouette.width == 2 and p.outline.crease.width == 1
    assert p.outline.crease.angle == 40 and p.outline.material.width == 1
    assert p.outline.boundary is None and p.outline.silhouette.method == "edges"
    assert p.background == "#ffffff"
    assert (p.shading, p.mapping, p.msaa, p.supersample, p.soften) == ("pixel", "clamped", 4, 1, 0)
    assert p.base_color is None and p.specular is None and p.rim is None


def test_design_example_parses_and_round_trips():
    body = {
        "mesh": "torus",
        "format": "png",
        "size": [512, 512],
        "background": "#ffffff",
        "shading": "pixel",
        "mapping": "clamped",
        "light": {"direction": [0.5, 0.6, 0.62], "color": "#ffffff", "space": "view"},
        "camera": {
            "yaw": 30,
            "pitch": 20,
            "zoom": 1.0,
            "fov": 35,
            "projection": "perspective",
            "up": "y",
        },
        "outline": {
            "silhouette": {"width": 2, "color": "#000000"},
            "crease": {"width": 1, "color": "#000000", "angle": 40},
            "material": {"width": 1, "color": "#000000"},
        },
        "base_color": None,
    }
    body = {k: v for k, v in body.items() if k not in ("mesh", "format")}
    p = RenderParams.from_dict(body)
    # Every default but the up axis, which defaults to "auto" (z for STL, y otherwise).
    assert p == RenderParams(camera=Camera(up="y"))
    assert RenderParams.from_dict(p.to_dict()) == p


@pytest.mark.parametrize(
    "body, field",
    [
        ({"camera": {"fov": 0}}, "camera.fov"),
        ({"camera": {"fov": "wide"}}, "camera.fov"),
        ({"camera": {"pitch": 91}}, "camera.pitch"),
        ({"camera": {"projection": "fisheye"}}, "camera.projection"),
        ({"camera": {"up": "x"}}, "camera.up"),
        ({"camera": {"zoom": float("nan")}}, "camera.zoom"),
        ({"camera": {"yaww": 3}}, "camera.yaww"),
        ({"camera": []}, "camera"),
        ({"size": [0, 10]}, "size[0]"),
        ({"size": [10, 10.5]}, "size[1]"),
        ({"size": "big"}, "size"),
        ({"background": "red"}, "background"),
        ({"light": {"direction": [0, 0, 0]}}, "light.direction"),
        ({"light": {"direction": [0, 1]}}, "light.direction[2]"),
        ({"light": {"direction": [0, 1, 1], "azimuth": 3}}, "light.direction"),
        ({"light": {"space": "model"}}, "light.space"),
        ({"light": {"color": "#12"}}, "light.color"),
        ({"outline": {"silhouette": {"width": -1}}}, "outline.silhouette.width"),
        ({"outline": {"silhouette": {"method": "magic"}}}, "outline.silhouette.method"),
        ({"outline": {"crease": {"angle": 200}}}, "outline.crease.angle"),
        ({"outline": {"glow": {}}}, "outline.glow"),
        ({"shading": "flat"}, "shading"),
        ({"mapping": "lambert"}, "mapping"),
        ({"antialias": 3}, "antialias.msaa"),
        ({"antialias": {"supersample": 5}}, "antialias.supersample"),
        ({"soften": -1}, "soften"),
        ({"specular": {"threshold": 2}}, "specular.threshold"),
        ({"rim": {"lit_only": "yes"}}, "rim.lit_only"),
        ({"base_color": 7}, "base_color"),
        ({"sizee": [1, 1]}, "sizee"),
    ],
)
def test_bad_params_name_the_field(body, field):
    with pytest.raises(ShadeTableError) as e:
        RenderParams.from_dict(body)
    assert e.value.field == field


def test_limits():
    with pytest.raises(LimitError) as e:
        RenderParams.from_dict({"size": [4097, 10]})
    assert e.value.field == "size[0]"
    assert RenderParams.from_dict({"size": [4096, 4096]}).size == (4096, 4096)
    with pytest.raises(LimitError):
        RenderParams.from_dict({"size": [4096, 4096], "antialias": {"supersample": 4}})


def test_line_off_forms():
    p = RenderParams.from_dict(
        {"outline": {"silhouette": None, "crease": {"width": 0}, "boundary": True}}
    )
    assert p.outline.silhouette is None and p.outline.crease is None
    assert p.outline.boundary.width == 1 and p.outline.material is not None
    assert RenderParams.from_dict({"outline": None}).outline.silhouette is None


def test_antialias_forms():
    assert RenderParams.from_dict({"antialias": 2}).msaa == 2
    p = RenderParams.from_dict({"antialias": {"supersample": 2}})
    assert (p.msaa, p.supersample) == (4, 2)
    draft = RenderParams.from_dict({"antialias": {"supersample": 2}, "quality": "draft"})
    assert (draft.msaa, draft.supersample) == (1, 1)
    assert RenderParams.from_dict({"antialias": "none"}).msaa == 1
    assert RenderParams.from_dict({"background": "transparent"}).background is None


def test_azimuth_elevation():
    p = RenderParams.from_dict({"light": {"azimuth": 90, "elevation": 0}})
    assert np.allclose(p.light.direction, [1, 0, 0], atol=1e-12)
    p = RenderParams.from_dict({"light": {"elevation": 90}})
    assert np.allclose(p.light.direction, [0, 1, 0], atol=1e-12)


@pytest.mark.parametrize(
    ("up", "fmt", "want"),
    [
        ("auto", "stl", "z"),
        ("auto", "STL", "z"),
        ("auto", "glb", "y"),
        ("auto", "obj", "y"),
        ("auto", "builtin", "y"),
        ("y", "stl", "y"),
        ("z", "obj", "z"),
    ],
)
def test_auto_up_is_z_for_cad_meshes_only(up, fmt, want):
    assert Camera(up=up).for_mesh(fmt).up == want
