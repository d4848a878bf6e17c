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
- Blender's ColorRamp holds at most 32 elements (``MAXCOLORBAND``); a ramp that needs more is
  written as its table instead: an image texture of W×1 pixels (Non-Color, so the numbers stay
  the sRGB-encoded texels and the same decode follows), Closest interpolation and Extend, read
  at (factor, 0.5): texel floor(factor·W), the canonical table exactly (8-bit, as PNG packs it).

The material: white Diffuse BSDF → Shader to RGB → RGB to BW → × π / SUN_STRENGTH →
ColorRamp (or the image) → × base colour → Emission. Blender's diffuse BSDF returns
albedo·E·cosθ/π, so under one Sun of strength S and a black world the Shader to RGB gives
S·max(N·L, 0)/π; the script scales it by π/S (``SUN_STRENGTH``, 1 by default), so the
ColorRamp's factor is max(N·L, 0) under the light its header states: one Sun of strength 1, a
black world. The script also sets the scene to EEVEE with the Standard view transform
(Filmic/AgX would tone-map the bands) and no dither (it would speckle the bands' edges).
renderer/render/colorband.py models what EEVEE then shows (the ``blender`` render target).
"""

import json

import numpy as np

from renderer.formats.base import Format, _simplify, file_stem, shortest_float
from renderer.ramp.color import srgb_to_linear
from renderer.ramp.model import Ramp, sample

MAX_ELEMENTS = 32  # Blender's MAXCOLORBAND
#: the elements are the table's texels, written as an image texture (Closest), not a ColorRamp
IMAGE = "CLOSEST"
INTERPOLATIONS = {"constant": "CONSTANT", "linear": "LINEAR", "smooth": "EASE", "cubic": "CARDINAL"}


def elements(ramp: Ramp) -> tuple[str, str, list[tuple[float, tuple]]]:
    """(Blender interpolation, the elements' encoding "srgb" or "linear", [(position, rgba)]).
    Interpolation ``IMAGE``: more than ``MAX_ELEMENTS`` were needed, and the elements are the
    table's W texels (texel i from i/W) for an image texture with Closest interpolation."""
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
        # Past Blender's limit: the table as an image texture, texel i from i/W (CLOSEST).
        table = sample(ramp).astype(np.float64)
        w = len(table)
        points = [(i / w, tuple(float(c) for c in table[i])) for i in range(w)]
        interpolation, encoding = IMAGE, "srgb"
    return interpolation, encoding, points


_SCRIPT = '''\
# shade-table: {title} as a Blender material (Shader to RGB -> ColorRamp), for EEVEE.
# Run it with your .blend:  blender -b scene.blend --python {stem}.py
# or open it in Blender's Text Editor and press Run Script. It makes (or rebuilds) the
# material {material!r}, assigns it to the selected mesh objects, and sets the scene to EEVEE
# with the Standard view transform and no dither.
# LIGHT IT WITH ONE SUN OF STRENGTH 1 AND A BLACK WORLD (World colour 0, strength 0): the
# factor is normalised for that light, max(N.L, 0) = (Shader to RGB's grey) * pi / SUN_STRENGTH
# (Blender's diffuse BSDF gives albedo * E * cos / pi), so the ramp shows at N.L as in
# shade-table. Lighting with a Sun of another strength? Set SUN_STRENGTH to it below.
# EEVEE fits the sun's shadow maps to the camera's clip range: keep it close around the
# subject, or the sun's own shadow can darken bands near the terminator.
# Generated file; edit the ramp in shade-table, not these numbers.
import math

import bpy

MATERIAL = {material!r}
INTERPOLATION = {interpolation!r}  # Blender ColorRamp interpolation; CLOSEST: an image texture
ENCODING = {encoding!r}  # the elements' colours: "srgb" (decoded after the ramp) or "linear"
ELEMENTS = [  # (position, (r, g, b, a))
{elements}
]
RAMP = {document}
SUN_STRENGTH = 1.0  # the one Sun's strength: the factor is scaled by pi / SUN_STRENGTH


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


def _color_ramp(nodes):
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
    return ramp


def _table_image(nodes, links, name, factor):
    """More stops than a ColorRamp holds (32): the table as a W x 1 image, read at
    (factor, 0.5) with Closest interpolation, so texel floor(factor * W) as shade-table."""
    image = bpy.data.images.get(name) or bpy.data.images.new(name, len(ELEMENTS), 1, alpha=True)
    if tuple(image.size) != (len(ELEMENTS), 1):
        image.scale(len(ELEMENTS), 1)
    image.colorspace_settings.name = "Non-Color"  # the texels' own numbers, decoded below
    image.pixels.foreach_set([c for _, color in ELEMENTS for c in color])
    image.pack()  # kept in the .blend
    texture = nodes.new("ShaderNodeTexImage")
    texture.name = texture.label = "shade-table ramp"
    texture.image = image
    texture.interpolation = "Closest"
    texture.extension = "EXTEND"
    at = nodes.new("ShaderNodeCombineXYZ")
    at.inputs[1].default_value = 0.5
    links.new(factor, at.inputs[0])
    links.new(at.outputs[0], texture.inputs["Vector"])
    return texture


def build_material(name=MATERIAL):
    material = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    to_rgb = nodes.new("ShaderNodeShaderToRGB")
    to_bw = nodes.new("ShaderNodeRGBToBW")
    # Diffuse under a Sun of strength S is S * cos / pi: scaled back to cos = N.L
    normalise = nodes.new("ShaderNodeMath")
    normalise.operation = "MULTIPLY"
    normalise.label = "x pi / SUN_STRENGTH"
    normalise.inputs[1].default_value = math.pi / SUN_STRENGTH
    normalise.use_clamp = True  # the factor in [0, 1], as shade-table's N.L
    if INTERPOLATION == "CLOSEST":
        ramp = _table_image(nodes, links, name, normalise.outputs[0])
    else:
        ramp = _color_ramp(nodes)
        links.new(normalise.outputs[0], ramp.inputs["Fac"])
    base = nodes.new("ShaderNodeRGB")
    base.label = "base colour"
    base.outputs[0].default_value = (1.0, 1.0, 1.0, 1.0)
    tint = nodes.new("ShaderNodeVectorMath")
    tint.operation = "MULTIPLY"
    emission = nodes.new("ShaderNodeEmission")
    output = nodes.new("ShaderNodeOutputMaterial")
    links.new(diffuse.outputs["BSDF"], to_rgb.inputs["Shader"])
    links.new(to_rgb.outputs["Color"], to_bw.inputs["Color"])
    links.new(to_bw.outputs["Val"], normalise.inputs[0])
    shade = ramp.outputs["Color"]
    if ENCODING == "srgb":
        shade = _srgb_decode(nodes, links, shade)
    links.new(shade, tint.inputs[0])
    links.new(base.outputs[0], tint.inputs[1])
    links.new(tint.outputs[0], emission.inputs["Color"])
    links.new(emission.outputs["Emission"], output.inputs["Surface"])
    material["shade_table"] = RAMP
    material["shade_table_encoding"] = ENCODING
    for x, node in enumerate((diffuse, to_rgb, to_bw, normalise, ramp)):
        node.location = (x * 220 - 700, 0)
    return material


def setup_scene(scene):
    engines = scene.render.bl_rna.properties["engine"].enum_items.keys()
    scene.render.engine = "BLENDER_EEVEE_NEXT" if "BLENDER_EEVEE_NEXT" in engines \\
        else "BLENDER_EEVEE"
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.render.dither_intensity = 0.0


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
        "between stops); no Oklab mode (points at texel centres instead); past 32 stops "
        "an image texture of the table (Closest) instead of a ColorRamp; float32 positions "
        "and colours",
    ),
}
