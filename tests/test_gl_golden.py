"""Golden images: a handful of scenes compared with tests/golden/*.png.

Tolerance: at most 0.5% of pixels may differ by more than 8 levels in any channel (rasterisers
differ in edge rules and in the last bit of interpolated normals; a real regression changes far
more). Regenerate after an intended change with ``SHADE_TABLE_UPDATE_GOLDEN=1 pytest
tests/test_gl_golden.py`` and look at the pictures before committing them.
"""

import os
from pathlib import Path

import numpy as np
import pytest

from renderer.mesh import builtins
from renderer.ramp.model import Ramp

pytestmark = pytest.mark.gl

GOLDEN = Path(__file__).resolve().parent / "golden"
UPDATE = os.environ.get("SHADE_TABLE_UPDATE_GOLDEN") == "1"
MAX_LEVELS = 8
MAX_SHARE = 0.005


def _doc(*stops, **kw):
    return {"stops": [{"position": p, "color": c} for p, c in stops], **kw}


LANDER = _doc((0.0, "#66667f"), (0.375, "#ffffff"))
BANDS = _doc((0.0, "#2a2140"), (0.2, "#6b4f8a"), (0.5, "#c49bd6"), (0.85, "#fff3ff"))
SMOOTH = _doc(
    (0.0, "#1b2a4a"),
    (0.5, "#7fa7d9"),
    (1.0, "#ffffff"),
    interpolation="smooth",
    color_space="oklab",
    width=64,
)


SCENES = {
    "torus_default": ("torus", LANDER, {}),
    "knot_bands_spec_rim": (
        "knot",
        BANDS,
        {
            "base_color": "#ffd27f",
            "soften": 1.0,
            "specular": {"threshold": 0.97},
            "rim": {"color": "#404080", "width": 0.2},
        },
    ),
    "two_material_lines": (
        "two_material",
        LANDER,
        {
            "camera": {"yaw": -35, "pitch": 30},
            "outline": {
                "material": {"width": 2, "color": "#000000"},
                "crease": {"width": 1.5, "color": "#202020"},
            },
        },
    ),
    "cube_ortho_zup_transparent": (
        "cube",
        BANDS,
        {
            "camera": {"projection": "orthographic", "up": "z", "yaw": 20, "pitch": 30},
            "background": "transparent",
            "light": {"azimuth": 40, "elevation": 50},
        },
    ),
    "sphere_vertex_half_lambert": (
        "sphere",
        SMOOTH,
        {
            "shading": "vertex",
            "mapping": "half_lambert",
            "size": [200, 160],
            "antialias": {"msaa": 1, "supersample": 2},
            "light": {"direction": [1, 1, 0.2], "space": "world"},
        },
    ),
    # The styles of issue 10, each reading the BANDS ramp (same tolerance).
    "style_halftone_torus": ("torus", BANDS, {"style": {"kind": "halftone", "cell": 6}}),
    "style_hatching_knot": ("knot", BANDS, {"style": {"kind": "hatching", "tones": 6}}),
    "style_hatching_uv_sphere": (
        "sphere",
        BANDS,
        {"style": {"kind": "hatching", "space": "texture", "scale": 3, "angle": 0}},
    ),
    "style_textured_torus": (
        "torus",
        _doc((0.0, "#8080a0ff"), (0.0, "#8080a000"), (0.4, "#ffffffff")),
        {"style": {"kind": "textured", "pattern": "crosshatch"}},
    ),
    "style_matcap_torus": ("torus", BANDS, {"style": "matcap"}),
}


def _ramp(r):
    return r if isinstance(r, Ramp) else Ramp.from_dict(r)


@pytest.mark.parametrize("name", sorted(SCENES))
def test_golden(render, name):
    from PIL import Image

    mesh_name, ramp, params = SCENES[name]
    params = {"size": [256, 256]} | params
    res = render(builtins.builtin(mesh_name), _ramp(ramp), **params)
    path = GOLDEN / f"{name}.png"
    if UPDATE:
        GOLDEN.mkdir(exist_ok=True)
        Image.fromarray(res.image, "RGBA").save(path)
        return
    if not path.exists():
        pytest.fail(f"{path.name} is missing: run with SHADE_TABLE_UPDATE_GOLDEN=1 to create it")
    want = np.asarray(Image.open(path).convert("RGBA"))
    assert want.shape == res.image.shape
    diff = np.abs(want.astype(int) - res.image.astype(int)).max(-1)
    share = (diff > MAX_LEVELS).mean()
    if share > MAX_SHARE:
        Image.fromarray(res.image, "RGBA").save(GOLDEN / f"{name}.actual.png")
    assert share <= MAX_SHARE, (
        f"{share:.2%} of pixels differ by more than {MAX_LEVELS} levels "
        f"(actual image saved as {name}.actual.png)"
    )
