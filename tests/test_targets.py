"""The ``target`` render field: the preview as an engine shows the exported bundle, and the
drift figure against the canonical render.

The lookups are checked against the bundle's own files (the three PNG's red channel indexed
at half-Lambert, Unity's 256-wide strip, Godot's baked texels); the renders through real HTTP
(the JSON response's ``target``) and in real GL (the G-buffer is reused: composite only).
"""

import base64
import io
import time

import numpy as np
import pytest
from PIL import Image

from renderer.errors import LimitError
from renderer.formats.bundle import TARGETS, WRITERS, bundle_files
from renderer.mesh import builtins
from renderer.ramp.model import Ramp
from renderer.ramp.presets import PRESETS
from renderer.render import cost, engines, targets
from renderer.render.params import RenderParams

GREY = Ramp.from_dict(
    {
        "name": "grey",
        "width": 32,
        "interpolation": "constant",
        "stops": [{"position": 0, "color": "#555555"}, {"position": 0.5, "color": "#f0f0f0"}],
    }
)
COLOURED = PRESETS["lander-two-tone"]
SPHERE = {
    "mesh": "sphere",
    "size": [200, 200],
    "antialias": "none",
    "outline": False,
    "ramp": {
        "name": "grey",
        "width": 32,
        "interpolation": "constant",
        "stops": [{"position": 0, "color": "#555555"}, {"position": 0.5, "color": "#f0f0f0"}],
    },
}


def png_rows(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGBA")).astype(np.float64) / 255.0


def engine_index(u: np.ndarray, half_lambert: bool) -> np.ndarray:
    return 0.5 * u + 0.5 if half_lambert else u


# --- lookups against the bundle's files ------------------------------------------------------


@pytest.mark.parametrize("ramp", [GREY, COLOURED], ids=["grey", "coloured"])
def test_three_lookup_is_the_bundled_png_red_channel_at_half_lambert(ramp):
    files = bundle_files(ramp, "three")
    strip = png_rows(next(v for k, v in files.items() if k.endswith(".three.png")))[0]
    lk = targets.lookup(ramp.sample(), "three", "as_bundled", "clamped")
    assert lk.rows.shape == (1, 32 * targets.FINE, 4)  # no mipmaps
    u = (np.arange(lk.rows.shape[1]) + 0.5) / lk.rows.shape[1]
    texel = np.minimum((engine_index(u, True) * 32).astype(int), 31)
    red = strip[texel, 0]
    # three reads .r alone: every channel of the lookup is the PNG's red
    for channel in range(3):
        assert np.allclose(lk.rows[0, :, channel], red, atol=1e-6)


def test_unity_lookup_is_the_bundled_strip():
    files = bundle_files(COLOURED, "unity")
    strip = png_rows(next(v for k, v in files.items() if k.endswith(".png")))
    assert strip.shape[:2] == (4, 256)
    lk = targets.lookup(COLOURED.sample(), "unity", "as_bundled", "clamped")
    u = (np.arange(lk.rows.shape[1]) + 0.5) / lk.rows.shape[1]
    texel = np.minimum((engine_index(u, True) * 256).astype(int), 255)
    assert np.allclose(lk.rows[0], strip[0, texel], atol=1e-6)


def test_godot_and_gl_as_bundled_are_the_table():
    table = COLOURED.sample().astype(np.float64)
    fine = np.repeat(table, targets.FINE, axis=0)
    gl = targets.lookup(table, "gl", "as_bundled", "clamped")
    assert np.array_equal(gl.rows[0], fine.astype(np.float32))
    godot = targets.lookup(table, "godot", "as_bundled", "clamped")
    assert np.allclose(godot.rows[0], np.round(fine * 255) / 255, atol=1e-6)


def test_engine_default_blurs_and_mipmaps():
    table = GREY.sample()
    lk = targets.lookup(table, "three", "engine_default", "clamped")
    # level 0 magnified, then one row per mip level 32, 16, ... 1 texels
    assert len(lk.rows) == 1 + 6 and lk.mip_linear
    levels = {round(v, 4) for v in lk.rows[0, :, 0]}
    assert len(levels) > 10  # a ramp of two greys now has a gradient between them
    # the one-texel level is the mean of the strip (in linear light)
    assert np.ptp(lk.rows[-1, :, 0]) < 1e-6
    # three's strip is W texels over half-Lambert's index: half a texel per unit u... times W
    assert lk.lod_scale == pytest.approx(0.5 * 32)


def test_a_target_leaves_the_geometry_key_alone():
    """Every engine and importer shares the canonical render's G-buffer key, while a field
    the geometry pass reads does change the key (so the equality says something)."""
    base = RenderParams.from_dict({}).geometry_key()
    keys = {
        RenderParams.from_dict({"target": {"engine": e, "importer": i}}).geometry_key()
        for e in engines.PREVIEW_NAMES
        for i in ("as_bundled", "engine_default")
        if i == "as_bundled" or e in engines.IMPORT_NAMES
    }
    assert keys == {base}
    assert RenderParams.from_dict({"size": 256}).geometry_key() != base
    assert RenderParams.from_dict({"shading": "vertex"}).geometry_key() != base


# --- the engine registry (renderer/render/engines.py) ----------------------------------------


def test_the_schema_the_bundles_and_the_previews_read_one_engine_list():
    schema = RenderParams.model_json_schema()["$defs"]["Target"]["properties"]["engine"]
    previewed = [n for n, e in engines.ENGINES.items() if e.preview is not None]
    assert schema["enum"] == list(engines.PREVIEW_NAMES)
    assert sorted(schema["enum"]) == sorted(previewed) and schema["default"] == "three"
    assert tuple(engines.ENGINES) == TARGETS and set(WRITERS) == set(engines.ENGINES)
    for name, engine in engines.ENGINES.items():
        assert engine.citations and all(c.startswith("https://") for c in engine.citations)
        assert bundle_files(GREY, name), name  # every engine has a bundle
        if engine.preview is None:
            with pytest.raises(ValueError):
                targets.lookup(GREY.sample(), name, "as_bundled", "clamped")
            continue
        if engine.default_import is None:  # Blender: no texture import, the ramp's stops
            assert engine.preview.color_ramp and name not in engines.IMPORT_NAMES
            assert targets.lookup(GREY.sample(), name, "as_bundled", "clamped", GREY).rows.shape
        else:
            lk = targets.lookup(GREY.sample(), name, "engine_default", "clamped")
            assert len(lk.rows) > 1  # every default import mipmaps
        drift = targets.drift(
            np.zeros((4, 4, 4), np.uint8), np.zeros((4, 4, 4), np.uint8), name, "as_bundled"
        )
        assert drift["summary"].startswith(f"{engine.title}, as bundled")


def test_a_preview_over_budget_is_refused_naming_target():
    big = RenderParams.from_dict(
        {"size": 4096, "antialias": 1, "target": {"engine": "unity", "importer": "engine_default"}}
    )
    with pytest.raises(LimitError) as e:
        cost.check(big, cost.RenderLimits())
    assert e.value.field == "target"
    assert "previewing a 4096×4096 render as Unity" in e.value.message
    assert "(max_work_bytes)" in e.value.message
    assert (
        cost.check(big.model_copy(update={"target": None}), cost.RenderLimits()).target_bytes == 0
    )
    # resolution draws fewer pixels: the preview's cost follows what is drawn
    half = big.model_copy(update={"resolution": 0.5})
    assert cost.cost(half).target_bytes == engines.preview_bytes(2048 * 2048)


def test_a_preview_over_budget_is_413_at_once(render_client):
    body = {**SPHERE, "size": 4096, "antialias": 1}
    body["target"] = {"engine": "unity", "importer": "engine_default"}
    t = time.perf_counter()
    r = render_client.post("api/render", json=body)
    assert r.status_code == 413, r.text
    assert r.json()["error"]["field"] == "target"
    assert time.perf_counter() - t < 1.0


# --- renders ---------------------------------------------------------------------------------


def render_json(render_client, **extra) -> dict:
    r = render_client.post(
        "api/render", json={**SPHERE, **extra}, headers={"Accept": "application/json"}
    )
    assert r.status_code == 200, r.text
    return r.json()


def greys_across(body: dict) -> list[int]:
    """The distinct grey levels along the line through the sphere's centre."""
    px = np.asarray(Image.open(io.BytesIO(base64.b64decode(body["image"]))).convert("RGB"))
    row = px[px.shape[0] // 2]
    on_sphere = row[(row != 255).any(axis=1)]
    return sorted({int(v) for v in on_sphere[:, 0]})


def test_three_as_bundled_drifts_at_most_a_pixel(render_client):
    body = render_json(render_client, target={"engine": "three", "importer": "as_bundled"})
    drift = body["target"]
    assert drift["engine"] == "three" and drift["importer"] == "as_bundled"
    assert drift["max_edge_shift_px"] <= 1.0
    assert drift["summary"].startswith(
        "three.js, as bundled (nearest, clamped, no mipmaps): band edges within "
    )
    # a grey ramp loses nothing to the red channel: the same two greys as ours
    assert greys_across(body) == [0x55, 0xF0]
    assert "target" not in render_json(render_client)  # no target: no figure


def test_three_engine_default_shows_the_blur_and_says_so(render_client):
    body = render_json(render_client, target={"engine": "three", "importer": "engine_default"})
    drift = body["target"]
    assert drift["max_edge_shift_px"] > 2.0, drift
    assert drift["differing_share"] > 0.01, drift
    assert "default import (bilinear, mipmaps" in drift["summary"]
    assert f"blurred up to {drift['max_edge_shift_px']:g} px from ours" in drift["summary"]
    # the blur itself: greys between the two bands along the line, where ours has none
    levels = greys_across(body)
    assert levels[0] == 0x55 and levels[-1] == 0xF0
    assert len(levels) >= 6, levels


def test_three_drops_colour(render_client):
    """three.js reads the red channel of a grey strip: a coloured ramp previews grey."""
    body = render_json(render_client, ramp="lander-two-tone", target=True)
    px = np.asarray(Image.open(io.BytesIO(base64.b64decode(body["image"]))).convert("RGB"))
    sphere = px[(px != 255).any(axis=2)]
    assert (sphere[:, 0] == sphere[:, 2]).all()
    assert body["target"]["max_edge_shift_px"] <= 1.0
    assert body["target"]["differing_share"] > 0.1  # the colour is gone, the edges stay


def test_bad_engine_names_the_field(render_client):
    r = render_client.post("api/render", json={**SPHERE, "target": {"engine": "unreal"}})
    assert r.status_code == 422
    assert r.json()["error"]["field"] == "target.engine"
    assert "'three'" in r.json()["error"]["message"]


@pytest.mark.gl
def test_target_reuses_the_gbuffer(render):
    mesh = builtins.sphere()
    params = {"size": [64, 64], "antialias": "none"}
    render(mesh, GREY, key="targets-sphere", **params)
    again = render(mesh, GREY, key="targets-sphere", target={"engine": "godot"}, **params)
    assert again.info["gbuffer_hit"]
    assert again.info["target"]["max_edge_shift_px"] == 0.0
