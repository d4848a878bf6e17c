"""The ``blender`` export run in real Blender (Debian's package, headless): the ColorRamp it
builds, evaluated at every texel centre, equals /api/ramps/sample within one 8-bit level for
constant, linear and smooth ramps; the node graph decodes sRGB exactly and feeds Emission."""

import json
import math
import subprocess

import numpy as np
import pytest

from renderer.formats.blender import IMAGE, elements, write_blender
from renderer.ramp.color import linear_to_srgb
from renderer.ramp.model import Ramp
from tests.blender_run import RAMPS as SHARED_RAMPS
from tests.blender_run import blender_command, export_scripts, named, require_blender

RAMPS = named("bt", SHARED_RAMPS)

# Runs inside Blender after the exported scripts: each material's ColorRamp at the texel
# centres, and the colour its node graph hands Emission for that ramp output, worked out by
# walking the nodes after the ramp (Separate/Combine Color, Math, Vector Math, RGB).
EVALUATE = r"""
import bpy, json, math, sys

OPS = {"ADD": lambda a, b: a + b, "SUBTRACT": lambda a, b: a - b,
       "MULTIPLY": lambda a, b: a * b, "DIVIDE": lambda a, b: a / b,
       "POWER": lambda a, b: a ** b if a > 0 else 0.0,
       "LESS_THAN": lambda a, b: 1.0 if a < b else 0.0}

def value(socket, ramp_node, shade):
    if not socket.is_linked:
        v = socket.default_value
        return float(v) if isinstance(v, float) else list(v)[:3]
    link = socket.links[0]
    node, out = link.from_node, link.from_socket
    if node == ramp_node:
        return list(shade)[:3]
    ins = [value(s, ramp_node, shade) for s in node.inputs if s.enabled]
    if node.bl_idname == "ShaderNodeSeparateColor":
        return ins[0][list(node.outputs).index(out)]
    if node.bl_idname == "ShaderNodeCombineColor":
        return ins[:3]
    if node.bl_idname == "ShaderNodeMath":
        return OPS[node.operation](ins[0], ins[1])
    if node.bl_idname == "ShaderNodeVectorMath" and node.operation == "MULTIPLY":
        return [a * b for a, b in zip(ins[0], ins[1])]
    if node.bl_idname == "ShaderNodeRGB":
        return list(node.outputs[0].default_value)[:3]
    raise ValueError(f"unexpected node {node.bl_idname}")

result = {"engine": bpy.context.scene.render.engine,
          "view": bpy.context.scene.view_settings.view_transform,
          "cube": [m.name for m in bpy.data.objects["Cube"].data.materials], "ramps": {}}
for material in bpy.data.materials:
    if "shade_table" not in material:
        continue
    nodes = material.node_tree.nodes
    ramp = nodes["shade-table ramp"]
    width = json.loads(material["shade_table"])["width"]
    normalise = ramp.inputs["Fac"].links[0].from_node
    fac = normalise.inputs[0].links[0].from_node
    to_rgb = fac.inputs[0].links[0].from_node
    bsdf = to_rgb.inputs[0].links[0].from_node
    emission = nodes["Emission"]
    surface = nodes["Material Output"].inputs["Surface"].links[0].from_node
    table = [list(ramp.color_ramp.evaluate((i + 0.5) / width)) for i in range(width)]
    result["ramps"][material.name] = {
        "encoding": material["shade_table_encoding"],
        "interpolation": ramp.color_ramp.interpolation,
        "color_mode": ramp.color_ramp.color_mode,
        "chain": [fac.bl_idname, to_rgb.bl_idname, bsdf.bl_idname, surface.bl_idname],
        "normalise": [normalise.bl_idname, normalise.operation, normalise.use_clamp,
                      normalise.inputs[1].default_value],
        "table": table,
        "emission": [value(emission.inputs["Color"], ramp, t) for t in table],
    }
with open(sys.argv[sys.argv.index("--") + 1], "w") as f:
    json.dump(result, f)
"""


@pytest.fixture(scope="module")
def blender_run(live_server, tmp_path_factory):
    """One Blender process: the three exported scripts, then the evaluation."""
    require_blender()
    folder = tmp_path_factory.mktemp("blender")
    with live_server.client() as client:
        args = export_scripts(client, RAMPS, folder)
        samples = {
            kind: np.array(client.post("api/ramps/sample", json=ramp).json()["texels"])
            for kind, ramp in RAMPS.items()
        }
    (folder / "evaluate.py").write_text(EVALUATE)
    out = folder / "result.json"
    proc = subprocess.run(
        [*blender_command(*args, "--python", str(folder / "evaluate.py"), "--"), str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0 and out.exists(), proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(out.read_text()), samples


@pytest.mark.parametrize("kind", list(RAMPS))
def test_color_ramp_equals_sample_within_one_level(blender_run, kind):
    result, samples = blender_run
    got = result["ramps"][RAMPS[kind]["name"]]
    assert (
        got["interpolation"] == {"constant": "CONSTANT", "linear": "LINEAR", "smooth": "EASE"}[kind]
    )
    assert got["color_mode"] == "RGB"
    table = np.array(got["table"])
    want = samples[kind]
    assert table.shape == want.shape
    if got["encoding"] == "linear":
        table[:, :3] = linear_to_srgb(table[:, :3])
    levels = np.abs(np.round(table * 255) - np.round(want * 255))
    assert levels.max() <= 1, f"texel {np.unravel_index(levels.argmax(), levels.shape)}"
    # What Emission gets: the shade in linear light, as our renderer multiplies it.
    emitted = linear_to_srgb(np.array(got["emission"]))
    assert np.abs(np.round(emitted * 255) - np.round(want[:, :3] * 255)).max() <= 1


def test_material_graph_and_scene(blender_run):
    result, _ = blender_run
    assert result["engine"] in ("BLENDER_EEVEE", "BLENDER_EEVEE_NEXT")
    assert result["view"] == "Standard"
    for ramp in result["ramps"].values():
        assert ramp["chain"] == [
            "ShaderNodeRGBToBW",
            "ShaderNodeShaderToRGB",
            "ShaderNodeBsdfDiffuse",
            "ShaderNodeEmission",
        ]
    assert result["cube"] == [RAMPS["smooth"]["name"]], "the selected cube, last script wins"
    # the factor scaled by pi / SUN_STRENGTH (1): a Sun of strength 1 gives N.L
    for ramp in result["ramps"].values():
        kind, op, clamped, by = ramp["normalise"]
        assert (kind, op, clamped) == ("ShaderNodeMath", "MULTIPLY", True)
        assert by == pytest.approx(math.pi, rel=1e-6)


def test_the_header_states_the_light_it_is_normalised_for():
    script = write_blender(Ramp.from_dict(RAMPS["linear"])).decode()
    assert "# LIGHT IT WITH ONE SUN OF STRENGTH 1 AND A BLACK WORLD" in script
    assert "SUN_STRENGTH = 1.0" in script


def test_past_32_stops_the_table_is_an_image_not_a_refusal():
    stops = [
        {"position": i / 40, "color": f"#{6 * i:02x}{6 * i:02x}{6 * i:02x}"} for i in range(40)
    ]
    ramp = Ramp.from_dict({"interpolation": "constant", "width": 80, "stops": stops})
    interpolation, encoding, points = elements(ramp)
    assert (interpolation, encoding) == (IMAGE, "srgb")
    table = ramp.sample()
    assert [p for p, _ in points] == [i / 80 for i in range(80)]
    assert np.array_equal(np.array([c for _, c in points], dtype=np.float32), table)
    script = write_blender(ramp).decode()
    assert "INTERPOLATION = 'CLOSEST'" in script
