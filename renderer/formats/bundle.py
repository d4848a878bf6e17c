"""The ``bundle`` format: a zip of what one engine needs to load the ramp as shade-table shows
it, import settings included, so the engine's importer can't blur, mip-map, compress or
re-index it (``target`` = godot, unity, three, blender or gl). Each bundle has a README.md
saying how to load it. docs/FORMATS.md cites the importer documentation every sidecar field
comes from.
"""

import hashlib
import io
import json
import re
import zipfile

from renderer.formats import blender, code, godot, image, raw
from renderer.formats.base import Format, file_stem, strip_controls
from renderer.formats.cost import text_cost
from renderer.formats.options import Option, specs
from renderer.ramp.model import Ramp
from renderer.render.engines import BUNDLE_NAMES, ENGINES, UNITY_MIN_WIDTH

#: the engines a bundle is made for (renderer/render/engines.py); each has a writer in WRITERS
TARGETS = BUNDLE_NAMES
UNITY_HEIGHT = 4
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed, so one ramp always gives the same bytes


def _digest(ramp: Ramp, salt: str) -> str:
    doc = json.dumps(ramp.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.md5(f"{salt}\n{doc}".encode(), usedforsecurity=False).hexdigest()


def zip_files(files: dict[str, bytes]) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in files.items():
            # no NUL or bidirectional override in a member's name, whatever the ramp is called
            info = zipfile.ZipInfo(strip_controls(name), _ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, data)
    return out.getvalue()


def _title(ramp: Ramp) -> str:
    return json.dumps(ramp.name or "untitled", ensure_ascii=False)


# --- godot ---------------------------------------------------------------------------------

# ResourceImporterTexture's options (Godot 4.2+), every one written so that no project default
# or preset can change them. compress/mode 0 = Lossless, detect_3d/compress_to 0 = Disabled.
GODOT_PARAMS = {
    "compress/mode": 0,
    "compress/high_quality": False,
    "compress/lossy_quality": 0.7,
    "compress/hdr_compression": 1,
    "compress/normal_map": 2,  # Disabled: never re-imported as an RGTC normal map
    "compress/channel_pack": 0,
    "mipmaps/generate": False,
    "mipmaps/limit": -1,
    "roughness/mode": 1,  # Disabled
    "roughness/src_normal": "",
    "process/fix_alpha_border": False,  # it would recolour texels whose alpha is 0
    "process/premult_alpha": False,
    "process/normal_map_invert_y": False,
    "process/hdr_as_srgb": False,
    "process/hdr_clamp_exposure": False,
    "process/size_limit": 0,
    "detect_3d/compress_to": 0,
}


def _godot_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    return str(value)


def godot_import(stem: str) -> bytes:
    """``<stem>.png.import``: Godot reads [params] from an existing .import file when it imports
    the PNG, and writes the paths, uid and destination files itself."""
    lines = [
        "[remap]",
        "",
        'importer="texture"',
        'type="CompressedTexture2D"',
        "",
        "[deps]",
        "",
        f'source_file="res://{stem}.png"',
        "",
        "[params]",
        "",
        *(f"{key}={_godot_value(value)}" for key, value in GODOT_PARAMS.items()),
    ]
    return ("\n".join(lines) + "\n").encode()


def godot_shader(ramp: Ramp, stem: str) -> bytes:
    return f"""\
// shade-table: {_title(ramp)}, {ramp.width} texels, for Godot 4. Assign {stem}.png (or
// {stem}.tres) to `ramp`. The table is indexed with u = max(N·L, 0), texel floor(u·W), as
// shade-table's renderer does: nearest filter, clamped at the ends, sRGB decoded.
shader_type spatial;

uniform sampler2D ramp : source_color, filter_nearest, repeat_disable;
uniform vec4 albedo : source_color = vec4(1.0);

void fragment() {{
	ALBEDO = albedo.rgb;
}}

void light() {{
	float u = clamp(dot(NORMAL, LIGHT), 0.0, 1.0);
	vec3 shade = texture(ramp, vec2(u, 0.5)).rgb;
	// LIGHT_COLOR is colour × energy × π (Godot's BRDFs divide by π): energy 1 gives shade × 1.
	DIFFUSE_LIGHT += ALBEDO * shade * LIGHT_COLOR / PI * ATTENUATION;
}}
""".encode()


def _godot(ramp: Ramp, stem: str) -> dict[str, bytes]:
    readme = f"""\
# {ramp.name or stem} for Godot 4

Copy these files into one folder of your project (any folder: Godot rewrites the paths in
`{stem}.png.import` on import and keeps its `[params]`).

- `{stem}.png`: the {ramp.width}×1 strip, texel i = the ramp at u = (i + 0.5)/{ramp.width}.
- `{stem}.png.import`: import as Lossless, no mipmaps, 3D detection off (Godot's default
  would switch a texture it sees in 3D to VRAM compression with mipmaps, which blurs bands).
- `{stem}.tres`: the same ramp as a GradientTexture1D (its offsets moved so Godot's i/(W−1)
  bake lands on these texels).
- `{stem}.gdshader`: a spatial shader that samples `ramp` with `filter_nearest,
  repeat_disable` at u = max(N·L, 0). New ShaderMaterial → Shader = `{stem}.gdshader`,
  Shader Parameters → Ramp = `{stem}.png` (or `{stem}.tres`), Albedo = the surface colour.
  Light with one DirectionalLight3D of energy 1 and no ambient light for shade-table's bands.
"""
    return {
        f"{stem}.png": image.write_png(ramp),
        f"{stem}.png.import": godot_import(stem),
        f"{stem}.tres": godot.write_tres(ramp),
        f"{stem}.gdshader": godot_shader(ramp, stem),
        "README.md": readme.encode(),
    }


# --- unity ---------------------------------------------------------------------------------


def unity_meta(guid: str, width: int) -> bytes:
    """``<stem>.png.meta``: a TextureImporter (Default type) with point filter, clamp, no
    mipmaps, sRGB, no compression and no power-of-two scaling."""
    return f"""\
fileFormatVersion: 2
guid: {guid}
TextureImporter:
  internalIDToNameTable: []
  externalObjects: {{}}
  serializedVersion: 12
  mipmaps:
    mipMapMode: 0
    enableMipMap: 0
    sRGBTexture: 1
    linearTexture: 0
    fadeOut: 0
    borderMipMap: 0
    mipMapsPreserveCoverage: 0
    alphaTestReferenceValue: 0.5
    mipMapFadeDistanceStart: 1
    mipMapFadeDistanceEnd: 3
  bumpmap:
    convertToNormalMap: 0
    externalNormalMap: 0
    heightScale: 0.25
    normalMapFilter: 0
  isReadable: 0
  streamingMipmaps: 0
  streamingMipmapsPriority: 0
  grayScaleToAlpha: 0
  generateCubemap: 6
  cubemapConvolution: 0
  seamlessCubemap: 0
  textureFormat: 1
  maxTextureSize: {max(2048, width)}
  textureSettings:
    serializedVersion: 2
    filterMode: 0
    aniso: 1
    mipBias: 0
    wrapU: 1
    wrapV: 1
    wrapW: 1
  nPOTScale: 0
  lightmap: 0
  compressionQuality: 50
  alphaUsage: 1
  alphaIsTransparency: 0
  textureType: 0
  textureShape: 1
  singleChannelComponent: 0
  maxTextureSizeSet: 0
  compressionQualitySet: 0
  textureFormatSet: 0
  ignorePngGamma: 0
  applyGammaDecoding: 0
  platformSettings:
  - serializedVersion: 3
    buildTarget: DefaultTexturePlatform
    maxTextureSize: {max(2048, width)}
    resizeAlgorithm: 0
    textureFormat: -1
    textureCompression: 0
    compressionQuality: 50
    crunchedCompression: 0
    allowsAlphaSplitting: 0
    overridden: 0
    androidETC2FallbackOverride: 0
    forceMaximumCompressionQuality_BC6H_BC7: 0
  userData:
  assetBundleName:
  assetBundleVariant:
""".encode()


def _unity(ramp: Ramp, stem: str) -> dict[str, bytes]:
    wide = ramp if ramp.width >= UNITY_MIN_WIDTH else ramp.with_width(UNITY_MIN_WIDTH)
    guid = _digest(wide, f"unity:{stem}")
    readme = f"""\
# {ramp.name or stem} for Unity

Copy `{stem}.png` and `{stem}.png.meta` together into `Assets/` (the .meta carries the import
settings: Default texture type, Point filter, Clamp, no mipmaps, sRGB, no compression, no
power-of-two scaling; Unity's defaults would be Bilinear, Repeat, mip-mapped and compressed).

The strip is {wide.width}×{UNITY_HEIGHT}, resampled for half-Lambert indexing: texel i holds
shade-table's ramp at max(2u − 1, 0), u = (i + 0.5)/{wide.width}, because Unity's toon shaders
look the ramp up at d = 0.5·N·L + 0.5 (`tex2D(_Ramp, float2(d, d))`), so they show the bands
shade-table does.

- Built-in render pipeline: the Toon Lit shader from Unity's Toon Shading sample (Standard
  Assets): Material → Shader Toon/Lit → Toon Ramp (`_Ramp`) = `{stem}.png`.
- URP: URP has no toon shader of its own; in a Shader Graph take the main light's direction,
  d = Dot(Normal, Light Direction) × 0.5 + 0.5, and Sample Texture 2D at (d, 0.5) with a Sampler
  State node set to Point and Clamp, then multiply by the base colour.
"""
    return {
        f"{stem}.png": image.write_png(wide, height=UNITY_HEIGHT, mapping="half_lambert"),
        f"{stem}.png.meta": unity_meta(guid, wide.width),
        "README.md": readme.encode(),
    }


# --- three.js ------------------------------------------------------------------------------


def three_module(ramp: Ramp, stem: str) -> bytes:
    return f"""\
// shade-table: {_title(ramp)} for three.js (r152+), as docs/FORMATS.md documents:
// MeshToonMaterial with {stem}.three.png as its gradientMap (SRGBColorSpace, NearestFilter,
// no mipmaps). three.js indexes the map with 0.5·N·L + 0.5 and reads the red channel only;
// the PNG is resampled for that. Generated file.
import * as THREE from 'three';

export const GRADIENT_MAP_URL = new URL('./{stem}.three.png', import.meta.url).href;

/** Set a loaded gradient map up as shade-table's renderer samples its table. */
export function configureGradientMap(texture) {{
  texture.colorSpace = THREE.SRGBColorSpace;  // texels are sRGB: decoded to linear
  texture.minFilter = THREE.NearestFilter;    // hard band edges
  texture.magFilter = THREE.NearestFilter;
  texture.generateMipmaps = false;            // a one-row strip's mipmaps average bands away
  texture.needsUpdate = true;
  return texture;
}}

/** A MeshToonMaterial on ``texture`` (``params`` as MeshToonMaterial takes them). */
export function createToonMaterial(texture, params = {{}}) {{
  return new THREE.MeshToonMaterial({{ color: 0xffffff, ...params,
                                      gradientMap: configureGradientMap(texture) }});
}}

/** Load {stem}.three.png (beside this module) and build the material. */
export async function loadToonMaterial(params = {{}}, url = GRADIENT_MAP_URL) {{
  const texture = await new THREE.TextureLoader().loadAsync(url);
  return createToonMaterial(texture, params);
}}

/** The light shade-table's render matches: one white DirectionalLight of intensity π (three's
 *  Lambert divides by π), no ambient light; ``direction`` points towards the light. */
export function matchingLight(direction = new THREE.Vector3(0, 0, 1)) {{
  const light = new THREE.DirectionalLight(0xffffff, Math.PI);
  light.position.copy(direction).normalize();
  return light;
}}
""".encode()


def _three(ramp: Ramp, stem: str) -> dict[str, bytes]:
    readme = f"""\
# {ramp.name or stem} for three.js

Serve `{stem}.three.js` and `{stem}.three.png` from one folder and import the module (it
imports `three` by name: an import map or a bundler resolves it):

```js
import {{ loadToonMaterial, matchingLight }} from './{stem}.three.js';
const material = await loadToonMaterial({{ color: 0xffffff }});
scene.add(matchingLight());
```

The module sets the texture up as three.js must read it for shade-table's bands
(`SRGBColorSpace`, `NearestFilter` for min and mag, `generateMipmaps = false`). Keep three's
defaults `toneMapping = NoToneMapping` and `outputColorSpace = SRGBColorSpace`, and no ambient
light. three.js reads only the red channel: colour goes in the material's `color`.
"""
    return {
        f"{stem}.three.png": image.write_three(ramp),
        f"{stem}.three.js": three_module(ramp, stem),
        "README.md": readme.encode(),
    }


# --- blender -------------------------------------------------------------------------------


def _blender(ramp: Ramp, stem: str) -> dict[str, bytes]:
    readme = f"""\
# {ramp.name or stem} for Blender (EEVEE)

    blender -b scene.blend --python {stem}.py

(or open `{stem}.py` in the Text Editor and Run Script). It builds the material
{json.dumps(ramp.name or "shade-table ramp")}: Diffuse BSDF → Shader to RGB → RGB to BW →
× π / SUN_STRENGTH → ColorRamp (the ramp's own stops and interpolation; past 32 stops an
image of the table with Closest interpolation) → × base colour → Emission, assigns it to the
selected meshes and sets the scene to EEVEE with the Standard view transform and no dither.
Save the .blend afterwards (`bpy.ops.wm.save_mainfile()`) when running it headless. Shader to
RGB works in EEVEE only.

**Light it with one Sun of strength 1 and a black world**: the ramp then shows at N·L, as in
shade-table. Blender's diffuse BSDF gives albedo · E · cos θ / π, so the script scales the
factor by π / `SUN_STRENGTH` (1); for a Sun of another strength, set `SUN_STRENGTH` in the
script to it. EEVEE fits the sun's shadow maps to the camera's clip range: keep it close
around the subject, or the sun's own shadow can darken bands near the terminator.
"""
    return {f"{stem}.py": blender.write_blender(ramp), "README.md": readme.encode()}


# --- gl ------------------------------------------------------------------------------------


def _symbol(stem: str) -> str:
    symbol = re.sub(r"[^A-Za-z0-9_]+", "_", stem).strip("_")[:60] or "shade_table"
    return symbol if not symbol[0].isdigit() else f"ramp_{symbol}"[:64]


def _gl(ramp: Ramp, stem: str) -> dict[str, bytes]:
    symbol = _symbol(stem)
    readme = f"""\
# {ramp.name or stem} for OpenGL

`{stem}.bin`: {ramp.width} RGBA float32 texels, little-endian, linear light (float textures
have no sRGB decode), exactly as glTexImage1D takes them:

```c
glBindTexture(GL_TEXTURE_1D, tex);
glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
glTexImage1D(GL_TEXTURE_1D, 0, GL_RGBA32F, {ramp.width}, 0, GL_RGBA, GL_FLOAT, data);
```

and sample it with u = max(N·L, 0). `{stem}.h` holds the same texels
(`{symbol}_rgba`, linear) and `{symbol}_color(u)` / `{symbol}_index(u)` for the CPU, the same
lookup as GL_NEAREST with clamp-to-edge: texel min(floor(u·W), W − 1).
"""
    return {
        f"{stem}.bin": raw.write_bin(ramp, encoding="linear"),
        f"{stem}.h": code.write_h(ramp, symbol=symbol, encoding="linear"),
        "README.md": readme.encode(),
    }


#: each engine's bundle writer, by its name in renderer/render/engines.py
WRITERS = {"godot": _godot, "unity": _unity, "three": _three, "blender": _blender, "gl": _gl}
if set(WRITERS) != set(ENGINES):  # an engine without a writer, or a writer for none
    raise ImportError(f"bundle writers {sorted(WRITERS)} do not match the engines {TARGETS}")


def bundle_files(ramp: Ramp, target: str) -> dict[str, bytes]:
    """The bundle's files by name, before zipping."""
    return WRITERS[target](ramp, file_stem(ramp.name))


def write_bundle(ramp: Ramp, target: str) -> bytes:
    return zip_files(bundle_files(ramp, target))


def _extension(values) -> str:
    return f".{values['target']}.zip"


FORMATS = {
    "bundle": Format(
        name="bundle",
        extension=".zip",
        media_type="application/zip",
        description="a zip for one engine (target): the ramp file(s), their import settings "
        "and loading code, and a README saying how to load it",
        write=write_bundle,
        lossy="as the formats inside it: " + ", ".join(e.bundle for e in ENGINES.values()),
        options=specs(Option("target", "choice", "the engine", choices=TARGETS, required=True)),
        # a Unity bundle's strip is at least 256 texels wide and 4 rows
        cost=text_cost(64 * UNITY_HEIGHT),
        extension_for=_extension,
    ),
}
