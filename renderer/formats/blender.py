"""The ``blender`` format: a Python script that, run in Blender (``blender -b file.blend
--python ramp.py``, or from the Text Editor), builds a material whose Shader to RGB → ColorRamp
holds the ramp's own stops, for EEVEE (Shader to RGB works only there).

How the ramp maps onto Blender's ColorRamp (``BKE_colorband_evaluate``):

- interpolation: constant → CONSTANT (the element at or before the factor, as ours), linear →
  LINEAR, smooth → EASE (3t² − 2t³ between two elements, our smoothstep), cubic → CARDINAL
  (Blender's cardinal spline has tension 0.71 where ours is Catmull-Rom 0.5: close, not equal).
- colour mode RGB: the ColorRamp interpolates the numbers it holds. For an ``srgb`` ramp it
  holds the sRGB-encoded colours (so it interpolates as we do) and an exact sRGB → linear
  decode follows it; for a ``linear`` ramp it holds linear-light colours and nothing follows.
  Blender has no Oklab mode: an ``oklab`` ramp is written as sRGB-encoded points at texel
  centres, kept only where a straight line would change an 8-bit texel.
- Blender's ColorRamp holds at most 32 elements; a ramp that needs more is refused.

The material: white Diffuse BSDF → Shader to RGB → RGB to BW (max(N·L, 0) under one Sun of
strength 1 and a black world) → ColorRamp → × base colour → Emission. The script also sets the
scene to EEVEE with the Standard view transform (Filmic/AgX would tone-map the bands).
"""

import json

import numpy as np

from renderer.formats.base import Format, FormatError, _simplify, file_stem, shortest_float
from renderer.ramp.color import srgb_to_linear
from renderer.ramp.model import Ramp, sample

MAX_ELEMENTS = 32  # Blender's MAXCOLORBAND
INTERPOLATIONS = {"constant": "CONSTANT", "linear": "LINEAR", "smooth": "EASE", "cubic": "CARDINAL"}


def elements(ramp: Ramp) -> tuple[str, str, list[tuple[float, tuple]]]:
    """(Blender interpolation, the elements' encoding "srgb" or "linear", [(position, rgba)])."""
    if ramp.color_space == "oklab" and ramp.interpolation != "constant":
        w = ramp.width
        table = sample(ramp).astype(np.float64)
        centres = (np.arange(w, dtype=np.float64) + 0.5) / w
        keep = _simplify(table, centres, 255.0)
        points = [(float(centres[i]), tuple(float(c) for c in table[i])) for i in keep]
        interpolation, encoding = "LINEAR", "srgb"
    else:
        points = [(s.position, tuple(float(c) for c in s.color)) for s in ramp.stops]
        interpolation = INTERPOLATIONS[ramp.interpolation]
        encoding = "linear" if ramp.color_space == "linear" else "srgb"
        if encoding == "linear":
            points = [
                (p, (*(float(v) for v in srgb_to_linear(np.array(c[:3]))), c[3])) for p, c in points
            ]
    if len(points) > MAX_ELEMENTS:
        raise FormatError(
            f"Blender's ColorRamp holds at most {MAX_ELEMENTS} stops; this ramp "
            f"needs {len(points)}",
            "stops",
        )
    return interpolation, encoding, points


_SCRIPT = '''\
# shade-table: {title} as a Blender material (Shader to RGB -> ColorRamp), for EEVEE.
# Run it with your .blend:  blender -b scene.blend --python {stem}.py
# or open it in Blender's Text Editor and press Run Script. It makes (or rebuilds) the
# material {material!r}, assigns it to the selected mesh objects, and sets the scene to EEVEE
# with the Standard view transform. Light it with one Sun (strength 1) and a black world for
# the bands shade-table shows; the ColorRamp's factor is max(N.L, 0).
# Generated file; edit the ramp in shade-table, not these numbers.
import bpy

MATERIAL = {material!r}
INTERPOLATION = {interpolation!r}  # Blender ColorRamp interpolation
ENCODING = {encoding!r}  # the elements' colours: "srgb" (decoded after the ramp) or "linear"
ELEMENTS = [  # (position, (r, g, b, a))
{elements}
]
RAMP = {document}


def _srgb_decode(nodes, links, color_socket):
    """An exact sRGB -> linear decode, channel by channel (x <= 0.04045: x / 12.92, else
    ((x + 0.055) / 1.055) ** 2.4)."""
    split = nodes.new("ShaderNodeSeparateColor")
    join = nodes.new("ShaderNodeCombineColor")
    links.new(color_socket, split.inputs[0])

    def math(op, a, b):
        node = nodes.new("ShaderNodeMath")
        node.operation = op
        for socket, value in zip(node.inputs, (a, b)):
            if isinstance(value, float):
                socket.default_value = value
            else:
                links.new(value, socket)
        return node.outputs[0]

    for k in range(3):
        c = split.outputs[k]
        low = math("DIVIDE", c, 12.92)
        high = math("POWER", math("DIVIDE", math("ADD", c, 0.055), 1.055), 2.4)
        is_low = math("LESS_THAN", c, 0.040450001)
        # high + is_low * (low - high)
        links.new(math("ADD", high, math("MULTIPLY", is_low, math("SUBTRACT", low, high))),
                  join.inputs[k])
    return join.outputs[0]


def build_material(name=MATERIAL):
    material = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    to_rgb = nodes.new("ShaderNodeShaderToRGB")
    to_bw = nodes.new("ShaderNodeRGBToBW")
    ramp = nodes.new("ShaderNodeValToRGB")
    ramp.name = ramp.label = "shade-table ramp"
    band = ramp.color_ramp
    band.color_mode = "RGB"
    band.interpolation = INTERPOLATION
    while len(band.elements) > 1:
        band.elements.remove(band.elements[-1])
    first = band.elements[0]
    first.position, first.color = ELEMENTS[0][0], ELEMENTS[0][1]
    for position, color in ELEMENTS[1:]:
        band.elements.new(position).color = color
    base = nodes.new("ShaderNodeRGB")
    base.label = "base colour"
    base.outputs[0].default_value = (1.0, 1.0, 1.0, 1.0)
    tint = nodes.new("ShaderNodeVectorMath")
    tint.operation = "MULTIPLY"
    emission = nodes.new("ShaderNodeEmission")
    output = nodes.new("ShaderNodeOutputMaterial")
    links.new(diffuse.outputs["BSDF"], to_rgb.inputs["Shader"])
    links.new(to_rgb.outputs["Color"], to_bw.inputs["Color"])
    links.new(to_bw.outputs["Val"], ramp.inputs["Fac"])
    shade = ramp.outputs["Color"]
    if ENCODING == "srgb":
        shade = _srgb_decode(nodes, links, shade)
    links.new(shade, tint.inputs[0])
    links.new(base.outputs[0], tint.inputs[1])
    links.new(tint.outputs[0], emission.inputs["Color"])
    links.new(emission.outputs["Emission"], output.inputs["Surface"])
    material["shade_table"] = RAMP
    material["shade_table_encoding"] = ENCODING
    for x, node in enumerate((diffuse, to_rgb, to_bw, ramp)):
        node.location = (x * 220 - 700, 0)
    return material


def setup_scene(scene):
    engines = scene.render.bl_rna.properties["engine"].enum_items.keys()
    scene.render.engine = "BLENDER_EEVEE_NEXT" if "BLENDER_EEVEE_NEXT" in engines \\
        else "BLENDER_EEVEE"
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"


if __name__ == "__main__":
    material = build_material()
    setup_scene(bpy.context.scene)
    for obj in bpy.context.selected_objects:
        if obj.type == "MESH":
            if obj.data.materials:
                obj.data.materials[0] = material
            else:
                obj.data.materials.append(material)
'''


def write_blender(ramp: Ramp) -> bytes:
    interpolation, encoding, points = elements(ramp)
    name = ramp.name or "shade-table ramp"
    rows = ",\n".join(
        f"    ({shortest_float(p)}, ({', '.join(shortest_float(c) for c in color)}))"
        for p, color in points
    )
    document = json.dumps(json.dumps(ramp.to_dict(), separators=(",", ":")))
    return _SCRIPT.format(
        title=json.dumps(name),
        stem=file_stem(ramp.name),
        material=name,
        interpolation=interpolation,
        encoding=encoding,
        elements=rows,
        document=document,
    ).encode("utf-8")


FORMATS = {
    "blender": Format(
        name="blender",
        extension=".py",
        media_type="text/x-python",
        description="a Blender Python script (blender -b --python) that builds a material "
        "with Shader to RGB → ColorRamp holding the ramp's stops and "
        "interpolation (constant, linear, ease for smooth, cardinal for cubic), "
        "for EEVEE",
        write=write_blender,
        lossy="Blender's cardinal spline is not our Catmull-Rom (cubic ramps differ slightly "
        "between stops); no Oklab mode (points at texel centres instead); at most 32 "
        "stops; float32 positions and colours",
    ),
}
