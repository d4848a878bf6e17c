"""The ``blender`` export rendered in real EEVEE (Debian's Blender, headless), lit exactly as
the script's header says (one Sun of strength 1, a black world), against the ramp at N·L, and
the ``blender`` render target (renderer/render/colorband.py) against that EEVEE render.

One Blender process renders an orthographic unit sphere, 128² and one sample a pixel, for
each ramp; N·L of each pixel is worked out analytically (the sphere fills the frame). The
shade-table render is framed the same way (orthographic, zoom = the frame margin, the default
light), so the two images compare pixel by pixel.
"""

import base64
import io
import json
import os
import subprocess

import numpy as np
import pytest
from PIL import Image

from renderer.ramp.model import Ramp, evaluate
from renderer.render import colorband, scene, targets
from renderer.render.params import RenderParams
from tests.blender_run import RAMPS as SHARED_RAMPS
from tests.blender_run import blender_command, export_scripts, named, require_blender

SIZE = 128
LIGHT = RenderParams.from_dict({}).light.direction  # the default light, in view space


def _forty(i: int) -> str:
    red, green = round(255 * i / 39), 0x30 if i % 2 else 0xB0
    return f"#{red:02x}{green:02x}{255 - red:02x}"


# 40 constant stops whose neighbours differ by 128 levels of green
FORTY = [{"position": i / 40, "color": _forty(i)} for i in range(40)]
RAMPS = named(
    "eevee",
    {
        "linear": SHARED_RAMPS["linear"],
        "smooth": SHARED_RAMPS["smooth"],
        "forty": {
            "interpolation": "constant",
            "color_space": "srgb",
            "width": 80,
            "stops": FORTY,
        },
        "bands": SHARED_RAMPS["constant"],
    },
)
# evaluated on Blender's CPU only (the model's BKE_colorband_evaluate), not rendered
CUBIC = {
    "name": "eevee cubic",
    "interpolation": "cubic",
    "color_space": "srgb",
    "width": 32,
    "stops": [
        {"position": 0.05, "color": "#000000"},
        {"position": 0.3, "color": "#ff2000"},
        {"position": 0.55, "color": "#20ff40"},
        {"position": 0.9, "color": "#ffffff"},
    ],
}

# Runs in Blender after the exported scripts. The scene as the header says: one Sun of
# strength 1 (Blender's defaults otherwise: shadows on) along the default light, a black
# world; an orthographic camera whose frame is the unit sphere (its clip range hugging the
# sphere: EEVEE fits the sun's shadow cascades to it, and the default 0.1-100 m range leaves
# them so coarse that the sun's own shadow darkens a crescent of the lit side).
RENDER = r"""
import bpy, json, math, mathutils, sys

out, size, light, names = sys.argv[sys.argv.index("--") + 1:]
size, light = int(size), [float(v) for v in light.split(",")]
scene = bpy.context.scene
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)
bpy.ops.mesh.primitive_uv_sphere_add(segments=128, ring_count=64, radius=1.0)
sphere = bpy.context.active_object
bpy.ops.object.shade_smooth()
camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
camera.data.type = "ORTHO"
camera.data.ortho_scale = 2.0
camera.data.clip_start, camera.data.clip_end = 8.0, 12.0
camera.location = (0.0, 0.0, 10.0)
scene.collection.objects.link(camera)
scene.camera = camera
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
sun.data.energy = 1.0
sun.rotation_mode = "QUATERNION"
sun.rotation_quaternion = mathutils.Vector(light).normalized().to_track_quat("Z", "Y")
scene.collection.objects.link(sun)
world = bpy.data.worlds.new("black")
world.use_nodes = True
background = world.node_tree.nodes["Background"]
background.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
background.inputs["Strength"].default_value = 0.0
scene.world = world
scene.render.resolution_x = scene.render.resolution_y = size
scene.render.resolution_percentage = 100
scene.render.film_transparent = True
scene.eevee.taa_render_samples = 1
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGBA"
result = {"engine": scene.render.engine, "view": scene.view_settings.view_transform,
          "dither": scene.render.dither_intensity, "evaluate": {}, "nodes": {}}
xs = [i / 1000 for i in range(1001)]
for material in bpy.data.materials:
    if "shade_table" not in material:
        continue
    ramp = material.node_tree.nodes["shade-table ramp"]
    result["nodes"][material.name] = ramp.bl_idname
    if ramp.bl_idname == "ShaderNodeValToRGB":
        result["evaluate"][material.name] = [list(ramp.color_ramp.evaluate(x)) for x in xs]
    if material.name in names.split("|"):
        sphere.data.materials.clear()
        sphere.data.materials.append(material)
        scene.render.filepath = f"{out}/{material.name}.png"
        bpy.ops.render.render(write_still=True)
with open(f"{out}/result.json", "w") as f:
    json.dump(result, f)
"""


@pytest.fixture(scope="module")
def eevee(live_server, tmp_path_factory):
    """The EEVEE renders ({kind: (128, 128, 4) uint8}) and Blender's CPU evaluations."""
    require_blender()
    folder = tmp_path_factory.mktemp("eevee")
    with live_server.client() as client:
        args = export_scripts(client, {**RAMPS, "cubic": CUBIC}, folder)
    (folder / "render.py").write_text(RENDER)
    names = "|".join(r["name"] for r in RAMPS.values())
    light = ",".join(str(v) for v in LIGHT)
    proc = subprocess.run(
        [
            *blender_command(*args, "--python", str(folder / "render.py"), "--"),
            *(str(folder), str(SIZE), light, names),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    out = folder / "result.json"
    assert proc.returncode == 0 and out.exists(), proc.stdout[-3000:] + proc.stderr[-3000:]
    images = {
        kind: np.asarray(Image.open(folder / f"{ramp['name']}.png").convert("RGBA"))
        for kind, ramp in RAMPS.items()
    }
    if os.environ.get("SHADE_TABLE_KEEP_RENDERS"):  # to look at them
        keep = os.environ["SHADE_TABLE_KEEP_RENDERS"]
        os.makedirs(keep, exist_ok=True)
        for kind, image in images.items():
            Image.fromarray(image).save(os.path.join(keep, f"eevee-{kind}.png"))
    return images, json.loads(out.read_text())


def disk(size: int = SIZE, inset_px: float = 0.0):
    """The orthographic unit sphere filling a size² frame: the pixels whose centre lies on it
    (``inset_px`` in from its outline) and max(N·L, 0) at each, analytically."""
    c = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    x, y = np.meshgrid(c, -c)
    r2 = x * x + y * y
    inside = r2 < (1.0 - 2.0 * inset_px / size) ** 2
    z = np.sqrt(np.clip(1.0 - r2, 0.0, 1.0))
    light = np.asarray(LIGHT, dtype=np.float64) / np.linalg.norm(LIGHT)
    ndl = np.clip(x * light[0] + y * light[1] + z * light[2], 0.0, 1.0)
    return inside, ndl


def levels_off(image: np.ndarray, want_srgb: np.ndarray) -> np.ndarray:
    """Per pixel, the largest channel difference in 8-bit levels."""
    want = np.round(np.clip(want_srgb[..., :3], 0.0, 1.0) * 255.0)
    return np.abs(image[..., :3].astype(np.float64) - want).max(axis=-1)


def test_the_scene_is_eevee_standard_no_dither(eevee):
    _, result = eevee
    assert result["engine"] in ("BLENDER_EEVEE", "BLENDER_EEVEE_NEXT")
    assert result["view"] == "Standard" and result["dither"] == 0.0
    # past 32 stops the table image, not a refusal
    assert result["nodes"][RAMPS["forty"]["name"]] == "ShaderNodeTexImage"
    assert result["nodes"][RAMPS["bands"]["name"]] == "ShaderNodeValToRGB"


@pytest.mark.parametrize("kind", list(RAMPS))
def test_eevee_shows_the_ramp_at_n_dot_l(eevee, kind):
    """Lit as the header says, at least 95% of the sphere within 8 levels of the ramp at N·L
    (before the normalisation, when a Sun of strength 1 kept the factor under 1/π, these
    ramps showed 25%, 20% and 20% of the sphere within 8 levels)."""
    images, _ = eevee
    image = images[kind]
    inside, ndl = disk()
    # the sphere is where the analytic disk is (opaque on it, transparent a pixel beyond)
    assert (image[..., 3][inside] == 255).all()
    assert (image[..., 3][~disk(inset_px=-1)[0]] == 0).all()
    want = evaluate(Ramp.from_dict(RAMPS[kind]), ndl.ravel()).reshape(SIZE, SIZE, 4)
    off = levels_off(image, want)[inside]
    share = float((off <= 8).mean())
    print(f"{kind}: {100 * share:.2f}% within 8 levels, 95th percentile {np.percentile(off, 95):g}")
    assert share >= 0.95, f"{kind}: {100 * share:.1f}% of the sphere within 8 levels"


@pytest.mark.parametrize("kind", ["constant", "linear", "ease", "cardinal"])
def test_the_colorband_model_is_blenders_evaluate(eevee, kind):
    """renderer/render/colorband.py's BKE_colorband_evaluate against Blender's own, at 1001
    factors (the exported elements, float32 as Blender holds them)."""
    from renderer.formats.blender import elements

    _, result = eevee
    doc = {"constant": RAMPS["bands"], "linear": RAMPS["linear"], "ease": RAMPS["smooth"]}.get(
        kind, CUBIC
    )
    interpolation, _, points = elements(Ramp.from_dict(doc))
    assert interpolation == kind.upper()
    xs = np.arange(1001) / 1000
    ours = colorband.colorband(
        interpolation, np.array([p for p, _ in points]), np.array([c for _, c in points]), xs
    )
    theirs = np.array(result["evaluate"][doc["name"]])
    assert np.abs(ours - theirs).max() < 1e-5


def shade_table_render(render_client, kind: str, target: dict | None) -> tuple[np.ndarray, dict]:
    params = RenderParams.from_dict({"size": SIZE, "outline": False})
    body = {
        "mesh": "sphere",
        "size": SIZE,
        "antialias": "none",
        "outline": False,
        "ramp": RAMPS[kind],
        # orthographic, head on, zoomed by the frame margin: the sphere fills the frame
        "camera": {
            "yaw": 0,
            "pitch": 0,
            "projection": "orthographic",
            "zoom": scene.frame_margin(params),
        },
    }
    if target is not None:
        body["target"] = target
    r = render_client.post("api/render", json=body, headers={"Accept": "application/json"})
    assert r.status_code == 200, r.text
    got = r.json()
    image = np.asarray(Image.open(io.BytesIO(base64.b64decode(got["image"]))).convert("RGBA"))
    return image, got


def on_white(image: np.ndarray) -> np.ndarray:
    """The sphere, a pixel in from its outline, on white (the outline is the mesh's, not the
    ramp's)."""
    out = np.full_like(image, 255)
    inside, _ = disk(inset_px=1.0)
    out[inside] = image[inside]
    out[..., 3] = 255
    return out


@pytest.mark.parametrize("kind", list(RAMPS))
def test_target_blender_is_the_eevee_render(eevee, render_client, kind):
    """``target: blender`` answers with its drift, and its image holds against EEVEE's: band
    edges within 2 px, and 95% of the pixels within 8 levels (measured: 98-100%; the 40-stop
    ramp's narrow bands lose most, where the mesh's normals cross a band edge)."""
    images, _ = eevee
    preview, body = shade_table_render(render_client, kind, {"engine": "blender"})
    drift = body["target"]
    assert drift["engine"] == "blender" and drift["importer"] == "as_bundled"
    assert drift["summary"].startswith("Blender, as bundled (the script's ColorRamp")
    assert drift["max_edge_shift_px"] >= 0 and 0 <= drift["differing_share"] <= 1
    ours, theirs = on_white(preview), on_white(images[kind])
    if os.environ.get("SHADE_TABLE_KEEP_RENDERS"):
        keep = os.environ["SHADE_TABLE_KEEP_RENDERS"]
        canonical, _ = shade_table_render(render_client, kind, None)
        Image.fromarray(np.concatenate([theirs, ours, on_white(canonical)], axis=1)).save(
            os.path.join(keep, f"eevee-preview-canonical-{kind}.png")
        )
    against = targets.drift(theirs, ours, "blender", "as_bundled")
    inside, _ = disk(inset_px=1.0)
    off = np.abs(ours[..., :3].astype(int) - theirs[..., :3].astype(int)).max(axis=-1)[inside]
    print(
        f"{kind}: drift {drift['summary']!r}; preview vs EEVEE: edges within "
        f"{against['max_edge_shift_px']:g} px, {100 * (off <= 8).mean():.2f}% within 8 levels"
    )
    assert against["max_edge_shift_px"] <= 2.0, against
    assert (off <= 8).mean() >= 0.95


def test_target_blender_drift_shows_the_texel_grid(render_client):
    """A constant ramp's stops off its texel grid: Blender's edges sit at the stops, ours on
    the grid, and the drift figure says how far apart (a few pixels at 128²)."""
    _, body = shade_table_render(render_client, "bands", {"engine": "blender"})
    assert 0.0 < body["target"]["max_edge_shift_px"] <= 4.0, body["target"]
    assert 0.0 < body["target"]["differing_share"] < 0.2, body["target"]


def test_target_blender_has_no_texture_import(render_client):
    r = render_client.post(
        "api/render",
        json={"mesh": "sphere", "target": {"engine": "blender", "importer": "engine_default"}},
    )
    assert r.status_code == 422, r.text
    error = r.json()["error"]
    assert error["field"] == "target.importer"
    assert error["message"] == (
        "Blender's material imports no texture (it evaluates the ramp's own stops): "
        "importer must be as_bundled"
    )
