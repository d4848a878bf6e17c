"""``material_ramps``: a ramp per material, read from a row of a table atlas in the composite,
with material lines between them (the built-in two_material cube: "upper" and "lower").

With a white base colour and white light each surface pixel is its ramp's texel exactly, so
every pixel of a material must be one of its own ramp's texel colours.
"""

import base64
import io

import numpy as np
import pytest
from PIL import Image

from renderer.mesh import builtins
from renderer.ramp.model import Ramp
from renderer.render.params import COMPOSITE_ONLY, RenderParams

REDS = {
    "name": "reds",
    "width": 32,
    "interpolation": "constant",
    "stops": [{"position": 0, "color": "#5a1010"}, {"position": 0.4, "color": "#f08080"}],
}
# another width, so the atlas's rows repeat texels to a common one
GREENS = {
    "name": "greens",
    "width": 48,
    "interpolation": "constant",
    "stops": [
        {"position": 0, "color": "#105a10"},
        {"position": 0.3, "color": "#80c080"},
        {"position": 0.7, "color": "#d0ffd0"},
    ],
}
BLUES = {
    "name": "blues",
    "width": 32,
    "interpolation": "constant",
    "stops": [{"position": 0, "color": "#10105a"}, {"position": 0.5, "color": "#8080f0"}],
}
VIEW = {
    "size": [160, 160],
    "antialias": "none",
    "outline": False,
    "base_color": "#ffffff",
    "light": {"azimuth": 40, "elevation": 35},
}


def texel_colours(doc: dict) -> set[tuple[int, int, int]]:
    table = Ramp.from_dict(doc).sample()
    return {tuple(round(float(c) * 255) for c in t[:3]) for t in table}


def material_masks(render) -> dict[str, np.ndarray]:
    """Which pixels are each material, from the mesh's own colours (upper warm, lower cool)."""
    plain = render(
        builtins.two_material(),
        Ramp.from_dict(BLUES),
        key="mr-cube",
        **{**VIEW, "base_color": None},
    ).image.astype(int)
    on = plain[..., 3] > 0
    bg = (plain[..., :3] == 255).all(axis=2)
    upper = on & ~bg & (plain[..., 0] > plain[..., 2])
    lower = on & ~bg & (plain[..., 2] > plain[..., 0])
    return {"upper": upper, "lower": lower}


def colours(image: np.ndarray, mask: np.ndarray) -> set[tuple[int, int, int]]:
    return {tuple(int(v) for v in c) for c in image[mask][:, :3]}


@pytest.mark.gl
def test_each_material_shows_only_its_own_ramp(render):
    masks = material_masks(render)
    assert masks["upper"].sum() > 1000 and masks["lower"].sum() > 1000
    res = render(
        builtins.two_material(),
        Ramp.from_dict(BLUES),
        key="mr-cube",
        material_ramps={"upper": REDS, "lower": GREENS},
        **VIEW,
    )
    image = res.image
    up, low = colours(image, masks["upper"]), colours(image, masks["lower"])
    assert up <= texel_colours(REDS), up - texel_colours(REDS)
    assert low <= texel_colours(GREENS), low - texel_colours(GREENS)
    # both lit bands show (the light reaches the upper lit colour and two of the greens)
    assert (0xF0, 0x80, 0x80) in up and (0x80, 0xC0, 0x80) in low
    # a material without a ramp of its own takes the render's ramp
    res = render(
        builtins.two_material(),
        Ramp.from_dict(BLUES),
        key="mr-cube",
        material_ramps={"upper": REDS},
        **VIEW,
    )
    assert res.info["gbuffer_hit"]  # the ramps are the composite's: no geometry redrawn
    assert colours(res.image, masks["upper"]) <= texel_colours(REDS)
    assert colours(res.image, masks["lower"]) <= texel_colours(BLUES)


@pytest.mark.gl
def test_material_lines_are_drawn_between_them(render):
    res = render(
        builtins.two_material(),
        Ramp.from_dict(BLUES),
        key="mr-cube",
        material_ramps={"upper": REDS, "lower": GREENS},
        **{
            **VIEW,
            "outline": {
                "silhouette": False,
                "crease": False,
                "material": {"width": 2, "color": "#ff00ff"},
            },
        },
    )
    magenta = (res.image[..., :3] == (255, 0, 255)).all(axis=2)
    assert magenta.sum() > 50  # the ring around the middle


def test_material_ramps_are_composite_only():
    assert COMPOSITE_ONLY["material_ramps"] is True
    a = RenderParams.from_dict({})
    b = RenderParams.from_dict({"material_ramps": {"upper": "lander-oneshad"}})
    assert a.geometry_key() == b.geometry_key()


# --- through the server: presets and saved ramps are resolved like ``ramp`` ---------------


def http_render(render_client, **body):
    return render_client.post(
        "api/render", json={"mesh": "two_material", "ramp": BLUES, **VIEW, **body}
    )


def test_server_resolves_saved_ramps_and_presets(render_client):
    saved = render_client.post("api/ramps", json=REDS)
    assert saved.status_code in (200, 201), saved.text
    rid = saved.json()["id"]
    r = render_client.post(
        "api/render",
        json={
            "mesh": "two_material",
            "ramp": BLUES,
            **VIEW,
            "material_ramps": {"upper": rid, "lower": "lander-oneshad"},
        },
        headers={"Accept": "application/json"},
    )
    assert r.status_code == 200, r.text
    image = np.asarray(Image.open(io.BytesIO(base64.b64decode(r.json()["image"]))).convert("RGB"))
    seen = {tuple(int(v) for v in c) for c in image.reshape(-1, 3)}
    reds, oneshad = texel_colours(REDS), {(0x66, 0x66, 0x66), (0xFF, 0xFF, 0xFF)}
    assert seen & reds and (0x66, 0x66, 0x66) in seen
    assert seen <= reds | oneshad | {(255, 255, 255)}  # and the white background


def test_unknown_material_and_unknown_id_name_the_field(render_client):
    r = http_render(render_client, material_ramps={"middle": REDS})
    assert r.status_code == 422, r.text
    err = r.json()["error"]
    assert err["field"] == "material_ramps.middle"
    assert "no material 'middle'" in err["message"] and "'upper'" in err["message"]
    r = http_render(render_client, material_ramps={"upper": "no-such-ramp"})
    assert r.status_code == 404, r.text
    assert r.json()["error"]["field"] == "material_ramps.upper"
